#!/usr/bin/env bash
# check_needed.sh BINARY [--forbid REGEX] [--require REGEX] [--forbid-symbols REGEX]: the binary's dynamic
# dependencies (ELF NEEDED) match none of the --forbid alternatives and each of the --require alternatives
# (extended regexes, a|b|c); its demangled symbols (what static libraries brought in) none of --forbid-symbols.
set -euo pipefail
bin=$1; shift
forbid=""; require=""; forbid_symbols=""
while [ $# -gt 0 ]; do
  case $1 in
    --forbid) forbid=$2; shift 2 ;;
    --require) require=$2; shift 2 ;;
    --forbid-symbols) forbid_symbols=$2; shift 2 ;;
    *) echo "check_needed.sh: unknown argument $1" >&2; exit 2 ;;
  esac
done
needed=$(readelf -d "$bin" | sed -n 's/.*(NEEDED).*\[\(.*\)\]/\1/p')
[ -n "$needed" ] || { echo "$bin: no NEEDED entries read (readelf failed?)" >&2; exit 1; }
echo "$bin needs:"; echo "$needed" | sed 's/^/  /'
status=0
if [ -n "$forbid" ]; then
  bad=$(echo "$needed" | grep -E "$forbid" || true)
  if [ -n "$bad" ]; then echo "FAIL: links what it must not ($forbid): $bad"; status=1; fi
fi
if [ -n "$require" ]; then
  IFS='|' read -ra wanted <<< "$require"
  for w in "${wanted[@]}"; do
    echo "$needed" | grep -qE "$w" || { echo "FAIL: does not link $w"; status=1; }
  done
fi
if [ -n "$forbid_symbols" ]; then
  symbols=$(nm -C "$bin" 2>/dev/null || true)
  [ -n "$symbols" ] || { echo "$bin: no symbols read (nm failed or stripped?)" >&2; exit 1; }
  bad=$(echo "$symbols" | grep -E "$forbid_symbols" | head -3 || true)
  if [ -n "$bad" ]; then echo "FAIL: holds code it must not ($forbid_symbols): $bad"; status=1; fi
fi
exit $status
