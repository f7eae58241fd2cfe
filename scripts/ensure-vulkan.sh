#!/usr/bin/env bash
# Installs Mesa's software Vulkan driver (lavapipe) when no Vulkan driver is present.
# Debian package: mesa-vulkan-drivers. Needs root (or sudo) only when it installs.
set -euo pipefail
shopt -s nullglob
icds=(/usr/share/vulkan/icd.d/*.json /etc/vulkan/icd.d/*.json)
if [ ${#icds[@]} -gt 0 ]; then
  exit 0
fi
echo "no Vulkan driver found: installing mesa-vulkan-drivers (lavapipe)" >&2
SUDO=""
if [ "$(id -u)" != 0 ]; then SUDO="sudo"; fi
$SUDO apt-get update -qq
DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq mesa-vulkan-drivers >/dev/null
