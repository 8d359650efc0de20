#!/usr/bin/env bash
# Installs every Debian 12 package coop needs to build, test and run. Idempotent; fails loudly.
# Usage (as root, or with sudo available): deploy/setup.sh
set -euo pipefail

packages=(
  build-essential cmake pkg-config git
  cyclonedds-dev cyclonedds-tools          # DDS C API + idlc
  libeigen3-dev                            # linear algebra
  coinor-libipopt-dev                      # Ipopt 3.11 with MUMPS
  libsundials-dev                          # CVODE for the simulator
  libspdlog-dev                            # logging
  libyaml-cpp-dev                          # scenario files
  libcli11-dev                             # command line
  nlohmann-json3-dev                       # summary.json
  libopenblas0-serial                      # BLAS for MUMPS (reference BLAS: dgemm was a fifth of a long-horizon solve)
  libgtest-dev libgmock-dev libbenchmark-dev   # tests and benchmarks
  iproute2                                 # network namespaces for multi-host tests
  podman runc debootstrap                  # the deployment tests: a Debian root booted with systemd in a container
  podman-compose iptables aardvark-dns     # the compose deployment (netavark sets up even internal networks with
                                           # iptables; aardvark-dns resolves the services by name)
  openssl python3                          # DDS Security's PKI (deploy/security/make-pki.sh) and its tests
  clang-14 libclang-rt-14-dev              # the libFuzzer targets (tests/fuzz/run.sh, not in ctest)
  libfastrtps-dev fastddsgen               # the interop tests: a Fast DDS 2.9 peer (tests/interop, docs/interop.md)
)

sudo_cmd=()
if [ "$(id -u)" -ne 0 ]; then
  command -v sudo >/dev/null || { echo "setup.sh: need root or sudo to install packages" >&2; exit 1; }
  sudo_cmd=(sudo)
fi

missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done

if [ "${#missing[@]}" -eq 0 ]; then
  echo "setup.sh: all ${#packages[@]} packages already installed"
  exit 0
fi

echo "setup.sh: installing ${missing[*]}"
export DEBIAN_FRONTEND=noninteractive
"${sudo_cmd[@]}" apt-get update -q
"${sudo_cmd[@]}" apt-get install -y -q --no-install-recommends "${missing[@]}"

for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" \
    || { echo "setup.sh: package $p did not install" >&2; exit 1; }
done
echo "setup.sh: done"
