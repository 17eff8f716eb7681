#!/usr/bin/env bash
# Installs what vseg needs to build and test on Debian 12 (run as root, or with sudo on PATH).
set -euo pipefail
pkgs=(g++ cmake make doctest-dev libeigen3-dev zlib1g-dev libomp-dev)
missing=()
for p in "${pkgs[@]}"; do dpkg -s "$p" >/dev/null 2>&1 || missing+=("$p"); done
if [ ${#missing[@]} -gt 0 ]; then
  SUDO=""; [ "$(id -u)" -ne 0 ] && SUDO=sudo
  $SUDO apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq "${missing[@]}"
fi
