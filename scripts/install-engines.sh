#!/usr/bin/env bash
# Installs the two cross-check engines, LIGGGHTS 3.8.0 and YADE 2023.02a, from Debian
# packages (apt-get update && apt-get install -y liggghts yade) and prints their versions.
set -euo pipefail
SUDO=""
[ "$(id -u)" = 0 ] || SUDO="sudo"
if ! command -v liggghts >/dev/null || ! command -v yade >/dev/null; then
  $SUDO apt-get update
  DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y liggghts yade
fi
echo "liggghts: $(dpkg-query -W -f='${Version}' liggghts), $(liggghts -h 2>&1 | grep -m1 'LIGGGHTS (Version' || echo 'version line not found')"
echo "yade:     $(dpkg-query -W -f='${Version}' yade), $(yade --version 2>&1 | grep -m1 'Yade version' || echo 'version line not found')"
