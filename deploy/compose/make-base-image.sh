#!/usr/bin/env bash
# The base image of the compose deployment, from a debootstrap'ed Debian 12 root (no registry is reachable from
# the lab's machines, nor from CI): `deploy/compose/make-base-image.sh [IMAGE]` (default localhost/coop-debian12).
# Root; podman (or docker: COOP_ENGINE=docker) and debootstrap. Does nothing when the image exists.
set -euo pipefail
image=${1:-localhost/coop-debian12}
engine=${COOP_ENGINE:-podman}
if $engine image inspect "$image" > /dev/null 2>&1; then
  echo "make-base-image: $image exists"
  exit 0
fi
mirror=$(awk '/^URIs:/ {print $2; exit}' /etc/apt/sources.list.d/debian.sources 2>/dev/null || true)
mirror=${mirror:-http://deb.debian.org/debian}
root=$(mktemp -d /tmp/coop-base-XXXXXX)
trap 'rm -rf "$root"' EXIT
echo "make-base-image: debootstrap bookworm (minbase) from $mirror"
debootstrap --variant=minbase bookworm "$root" "$mirror" > "$root.log" 2>&1 || { tail -20 "$root.log"; exit 1; }
[ -f /etc/apt/sources.list.d/debian.sources ] && cp /etc/apt/sources.list.d/debian.sources "$root/etc/apt/sources.list.d/"
rm -rf "$root"/var/cache/apt/archives/*.deb "$root"/var/lib/apt/lists/*
tar -C "$root" -c . | $engine import - "$image" > /dev/null
rm -f "$root.log"
echo "make-base-image: $image"
