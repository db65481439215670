#!/usr/bin/env bash
# Builds the local stand-in for docker.io/library/debian:bookworm-slim when it is missing.
#
# This machine has no Docker Hub, so the base image is made from Debian's own archive with
# debootstrap (minbase variant) and imported into podman under the official name, which keeps
# deploy/Dockerfile standard. Like the official slim image it excludes documentation, man pages
# and locales from dpkg, and ships no apt lists. Skipped when the image already exists.
#
# Usage: deploy/base-image.sh [--force]
# Env:   APSIS_BASE_IMAGE (default docker.io/library/debian:bookworm-slim)
#        APSIS_DEBIAN_MIRROR (default: first Debian URI in /etc/apt/sources.list*)
set -euo pipefail

image="${APSIS_BASE_IMAGE:-docker.io/library/debian:bookworm-slim}"
force=0
if [[ "${1:-}" == "--force" ]]; then force=1; fi

if [[ $force -eq 0 ]] && podman image exists "$image"; then
  echo "base-image: $image exists, skipping debootstrap"
  exit 0
fi

mirror="${APSIS_DEBIAN_MIRROR:-}"
if [[ -z "$mirror" ]]; then
  # deb822 "URIs:" lines first, then one-line "deb URI suite" entries; the main archive only.
  mirror="$(cat /etc/apt/sources.list /etc/apt/sources.list.d/*.list /etc/apt/sources.list.d/*.sources \
    2>/dev/null | grep -E '^(URIs:|deb )' | grep -oE 'https?://[^ ]+/debian/?( |$)' | tr -d ' ' |
    sed -n 1p || true)"
fi
: "${mirror:?no Debian mirror found in /etc/apt/sources.list*; set APSIS_DEBIAN_MIRROR}"

rootfs="$(mktemp -d /var/tmp/apsis-rootfs.XXXXXX)"
trap 'rm -rf "$rootfs"' EXIT

echo "base-image: debootstrap --variant=minbase bookworm from $mirror"
start=$SECONDS
debootstrap --variant=minbase bookworm "$rootfs" "$mirror" >"$rootfs.log" 2>&1 || {
  tail -n 30 "$rootfs.log" >&2
  rm -f "$rootfs.log"
  exit 1
}
rm -f "$rootfs.log"

# What the official slim image does: keep docs, man pages and locales out of every later install.
cat >"$rootfs/etc/dpkg/dpkg.cfg.d/docker" <<'CFG'
path-exclude /usr/share/doc/*
path-include /usr/share/doc/*/copyright
path-exclude /usr/share/man/*
path-exclude /usr/share/info/*
path-exclude /usr/share/locale/*
path-include /usr/share/locale/locale.alias
path-exclude /usr/share/lintian/*
CFG
cat >"$rootfs/etc/apt/apt.conf.d/docker-clean" <<'CFG'
DPkg::Post-Invoke { "rm -f /var/cache/apt/archives/*.deb /var/cache/apt/archives/partial/*.deb /var/cache/apt/*.bin || true"; };
APT::Update::Post-Invoke { "rm -f /var/cache/apt/archives/*.deb /var/cache/apt/archives/partial/*.deb /var/cache/apt/*.bin || true"; };
Dir::Cache::pkgcache "";
Dir::Cache::srcpkgcache "";
CFG
echo 'Acquire::Languages "none";' >"$rootfs/etc/apt/apt.conf.d/docker-no-languages"
find "$rootfs/usr/share/doc" -mindepth 1 -not -name copyright -not -type d -delete 2>/dev/null || true
find "$rootfs/usr/share/doc" -mindepth 1 -type d -empty -delete 2>/dev/null || true
rm -rf "$rootfs"/usr/share/man/* "$rootfs"/usr/share/info/* "$rootfs"/usr/share/lintian/* \
  "$rootfs"/var/cache/apt/* "$rootfs"/var/lib/apt/lists/* "$rootfs"/var/log/*.log \
  "$rootfs"/var/cache/debconf/*-old
find "$rootfs/usr/share/locale" -mindepth 1 -maxdepth 1 -not -name locale.alias -exec rm -rf {} + 2>/dev/null || true
# The image uses the same archive as the host.
printf 'Types: deb\nURIs: %s\nSuites: bookworm bookworm-updates\nComponents: main\nSigned-By: /usr/share/keyrings/debian-archive-keyring.gpg\n' \
  "$mirror" >"$rootfs/etc/apt/sources.list.d/debian.sources"
rm -f "$rootfs/etc/apt/sources.list"

tar -C "$rootfs" --numeric-owner -c . |
  podman import --change 'CMD ["bash"]' - "$image" >/dev/null
echo "base-image: imported $image in $((SECONDS - start)) s ($(podman image inspect --format '{{.Size}}' "$image") bytes)"
