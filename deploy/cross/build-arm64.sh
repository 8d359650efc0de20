#!/usr/bin/env bash
# Cross-builds coop for Debian 12 arm64 (Raspberry Pi 4) and tests it under qemu-user (docs/deploy.md):
#   deploy/cross/build-arm64.sh [OUTDIR]      (default build-arm64; as root, or with sudo for apt-get)
# 1. installs the cross toolchain, qemu-user-static and mmdebstrap (Debian's packages);
# 2. makes OUTDIR/sysroot from Debian's arm64 packages with mmdebstrap (kept while the package list is the same;
#    host multiarch refuses Ipopt, yaml-cpp and SUNDIALS for arm64, a separate sysroot does not);
# 3. builds the packaged programs and the unit tests in OUTDIR/build with deploy/cross/aarch64-linux-gnu.cmake;
# 4. packages OUTDIR/coop_<version>_arm64.deb;
# 5. runs the unit tests (ctest -L unit) through qemu-aarch64, in a network namespace of their own.
# qemu is 9-34x slower than native depending on the code: its timings say nothing about a Pi.
set -euo pipefail
cd "$(dirname "$0")/../.."
src=$(pwd)
out=$(mkdir -p "${1:-build-arm64}" && cd "${1:-build-arm64}" && pwd)
say() { printf '[build-arm64 %s] %s\n' "$(date +%T)" "$*"; }

sudo_cmd=()
[ "$(id -u)" -eq 0 ] || sudo_cmd=(sudo)
tools=(crossbuild-essential-arm64 qemu-user-static mmdebstrap)
missing=()
for p in "${tools[@]}"; do dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p"); done
if [ ${#missing[@]} -gt 0 ]; then
  say "installing ${missing[*]}"
  DEBIAN_FRONTEND=noninteractive "${sudo_cmd[@]}" apt-get install -y -q --no-install-recommends "${missing[@]}" > "$out/apt.log" 2>&1 \
    || { tail -20 "$out/apt.log"; exit 1; }
fi

# the sysroot: the arm64 -dev packages of every dependency, unpacked (no maintainer script runs: the BLAS and
# LAPACK alternatives are made by hand)
packages=libc6-dev,libstdc++-12-dev,cyclonedds-dev,coinor-libipopt-dev,libsundials-dev,libspdlog-dev,libyaml-cpp-dev,libgtest-dev,libgmock-dev,libopenblas0-serial,libeigen3-dev,libcli11-dev,nlohmann-json3-dev
sysroot=$out/sysroot
if [ "$(cat "$sysroot/.packages" 2>/dev/null || true)" != "$packages" ]; then
  "${sudo_cmd[@]}" rm -rf "$sysroot"
  sources=/etc/apt/sources.list.d/debian.sources
  mirror=$(awk '/^URIs:/ {print $2; exit}' $sources 2>/dev/null || true)
  security=$(awk '/^URIs:/ {u=$2} END {print u}' $sources 2>/dev/null || true)
  mirror=${mirror:-http://deb.debian.org/debian}
  [ "$security" != "$mirror" ] || security=http://deb.debian.org/debian-security
  say "sysroot: mmdebstrap arm64 from $mirror"
  "${sudo_cmd[@]}" mmdebstrap --variant=extract --arch=arm64 --mode=root --aptopt='APT::Install-Recommends "false"' \
    --include="$packages" bookworm "$sysroot" "deb $mirror bookworm main" "deb $mirror bookworm-updates main" \
    "deb $security bookworm-security main" > "$out/mmdebstrap.log" 2>&1 || { tail -20 "$out/mmdebstrap.log"; exit 1; }
  lib=$sysroot/usr/lib/aarch64-linux-gnu
  for l in libblas.so.3 libblas.so liblapack.so.3 liblapack.so; do
    "${sudo_cmd[@]}" ln -sf "openblas-serial/${l%.so*}.so.3" "$lib/$l"
  done
  "${sudo_cmd[@]}" ln -sf openblas-serial/libopenblas.so.0 "$lib/libopenblas.so.0"
  # qemu -L looks up every path in the sysroot first: its device nodes (/dev/ptmx, /dev/null) would shadow the
  # host's, and opening them fails (openpty: ENODEV)
  "${sudo_cmd[@]}" find "$sysroot/dev" -mindepth 1 -delete
  echo "$packages" | "${sudo_cmd[@]}" tee "$sysroot/.packages" > /dev/null
fi
say "sysroot: $sysroot ($(du -sh "$sysroot" | cut -f1))"

say "configure and build (the packaged programs and the unit tests)"
# the package's install step must not build `all` (CMAKE_SKIP_INSTALL_ALL_DEPENDENCY): the tests of other
# labels never run here, and building them was a fifth of the cross-build
cmake -S "$src" -B "$out/build" -DCMAKE_TOOLCHAIN_FILE="$src/deploy/cross/aarch64-linux-gnu.cmake" -DCOOP_ARM64_SYSROOT="$sysroot" \
  -DCMAKE_BUILD_TYPE=Release -DCOOP_BUILD_BENCH=OFF -DCOOP_DEPLOY_TESTS=OFF -DCMAKE_SKIP_INSTALL_ALL_DEPENDENCY=ON \
  > "$out/configure.log" 2>&1 || { tail -30 "$out/configure.log"; exit 1; }
cmake --build "$out/build" -j"$(nproc)" --target coop_programs unit_tests > "$out/build.log" 2>&1 \
  || { grep -E "error|Error" "$out/build.log" | head -30; exit 1; }
file "$out/build/bin/coop-agent" | grep -q "ARM aarch64" || { echo "build-arm64: coop-agent is not an arm64 program" >&2; exit 1; }

say "package"
(cd "$out/build" && cpack > "$out/cpack.log" 2>&1) || { tail -20 "$out/cpack.log"; exit 1; }
deb=$(ls "$out/build"/coop_*_arm64.deb)
cp "$deb" "$out/"
say "package: $out/$(basename "$deb")"
dpkg-deb -f "$deb" Architecture Depends | sed 's/^/    /'

say "unit tests under qemu-aarch64 (ctest -L unit, no network)"
unshare -n sh -c "ip link set lo up && ctest --test-dir '$out/build' -L unit --output-on-failure -j$(nproc)" > "$out/ctest.log" 2>&1 \
  || { grep -E "tests passed|Failed|FAILED|\*\*\*" "$out/ctest.log" | head -30; exit 1; }
grep -E "tests passed" "$out/ctest.log"
say "done"
