#!/usr/bin/env bash
# Every type of idl/coop.idl is @final, and idlc compiles it so: Cyclone 0.10 writes an @appendable or
# @mutable type in XCDR2 only, which Fast DDS 2.x (and ROS 2 on it) cannot read, and the failure is silent
# (Fast DDS reports a match, no sample arrives: docs/interop.md). This check can fail: it also runs itself on
# a copy with one struct made @appendable, and must refuse it.
#   idl_final_check.sh IDLC IDL_FILE
set -euo pipefail
idlc=${1:?usage: idl_final_check.sh IDLC IDL_FILE}
idl=${2:?usage: idl_final_check.sh IDLC IDL_FILE}
work=$(mktemp -d /tmp/coop-idl-check-XXXXXX)
trap 'rm -rf "$work"' EXIT

# problems of one IDL file, one per line (none: final throughout)
problems() {
  local file=$1 out=$work/gen-$RANDOM
  grep -nE '@(appendable|mutable|optional|extensibility)' "$file" | sed 's/^/not final: line /' || true
  grep -nE '^\s*struct\s' "$file" | sed 's/^/a struct without @final: line /' || true
  mkdir -p "$out"
  (cd "$out" && "$idlc" -Wno-implicit-extensibility "$file") || { echo "idlc failed on $file"; return; }
  grep -lE 'DDS_OP_(DLC|PLC)' "$out"/*.c | sed 's/^/idlc made a delimited or parameter-list (XCDR2-only) type: /' || true
}

found=$(problems "$(cd "$(dirname "$idl")" && pwd)/$(basename "$idl")")
if [ -n "$found" ]; then
  echo "$found"
  echo "FAILED: $idl has types that Fast DDS 2.x cannot read"
  exit 1
fi
sed '0,/@final struct/s//@appendable struct/' "$idl" > "$work/appendable.idl"
[ -n "$(problems "$work/appendable.idl")" ] || { echo "FAILED: the check passed an @appendable type: it does not work"; exit 1; }
echo "every struct of $idl is @final (and the check refuses an @appendable one)"
