#!/usr/bin/env bash
# Installs hydtune's build and test dependencies from Debian 12's packages (idempotent).
# chromium: the report tests open each HTML report in headless Chromium (report_browser.*).
set -euo pipefail
PKGS=(cmake g++ make libeigen3-dev libnlopt-cxx-dev libnlopt-dev libceres-dev libsundials-dev
      libcli11-dev nlohmann-json3-dev libgtest-dev libbenchmark-dev gnuplot-nox
      clang libclang-rt-14-dev chromium ccache
      pkg-config pybind11-dev python3-dev python3-numpy python3-matplotlib)
missing=()
for p in "${PKGS[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -eq 0 ]; then
  echo "install-deps: all ${#PKGS[@]} packages present"
  exit 0
fi
SUDO=""
[ "$(id -u)" -eq 0 ] || SUDO="sudo"
echo "install-deps: installing ${missing[*]}"
$SUDO apt-get update -q
DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -q --no-install-recommends "${missing[@]}"
