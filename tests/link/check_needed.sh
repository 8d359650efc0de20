#!/usr/bin/env bash
# check_needed.sh BINARY [--forbid REGEX] [--require REGEX]: the binary's dynamic dependencies (ELF NEEDED)
# match none of the --forbid alternatives and each of the --require alternatives (extended regexes, a|b|c).
set -euo pipefail
bin=$1; shift
forbid=""; require=""
while [ $# -gt 0 ]; do
  case $1 in
    --forbid) forbid=$2; shift 2 ;;
    --require) require=$2; shift 2 ;;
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
exit $status
