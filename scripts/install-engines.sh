#!/usr/bin/env bash
# Installs LIGGGHTS 3.8.0 and YADE 2023.02a from Debian packages and prints their versions.
set -euo pipefail
SUDO=""
[ "$(id -u)" = 0 ] || SUDO="sudo"
if ! command -v liggghts >/dev/null || ! command -v yade >/dev/null; then
  $SUDO apt-get update
  DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y liggghts yade
fi
echo "liggghts: $(dpkg-query -W -f='${Version}' liggghts) ($(command -v liggghts))"
echo "yade:     $(dpkg-query -W -f='${Version}' yade) ($(command -v yade))"
