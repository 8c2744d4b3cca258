#!/bin/sh
# Installs the two cross-check engines (Debian packages) and prints their versions.
set -eu
apt-get update
apt-get install -y liggghts yade
echo "liggghts: $(liggghts -h 2>&1 | grep -m1 'LIGGGHTS (Version' || echo 'version line not found')"
echo "yade:     $(yade --version 2>&1 | grep -m1 'Yade version' || echo 'version line not found')"
