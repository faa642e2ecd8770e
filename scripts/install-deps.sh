#!/usr/bin/env bash
# Installs every Debian 12 package that keel's build, tests and demo need.
# Idempotent: when everything is already present it only checks and exits (no apt-get).
set -euo pipefail

PACKAGES=(
  build-essential cmake pkg-config git ninja-build ccache
  libeigen3-dev
  liblapack-dev liblapacke-dev libblas-dev
  libopenblas-dev libopenblas0-pthread  # the BLAS/LAPACK keel runs on (cmake/blas.cmake)
  coinor-libipopt-dev
  libnlopt-cxx-dev
  libceres-dev
  libsuitesparse-dev
  libspectra-dev
  libboost-dev
  libgmp-dev
  libcli11-dev
  nlohmann-json3-dev
  libgtest-dev libgmock-dev
  libbenchmark-dev
  libslicot-dev libslicot0 libgfortran5
  gnuplot-nox
  python3 python3-dev pybind11-dev python3-numpy python3-pytest python3-matplotlib
  libopenmpi-dev openmpi-bin
  clang libclang-rt-14-dev
)

missing=()
for p in "${PACKAGES[@]}"; do
  status=$(dpkg-query -W -f='${db:Status-Status}' "$p" 2>/dev/null || true)
  if [ "$status" != "installed" ]; then
    missing+=("$p")
  fi
done

if [ ${#missing[@]} -eq 0 ]; then
  echo "install-deps: all ${#PACKAGES[@]} packages present"
  exit 0
fi

echo "install-deps: installing ${missing[*]}"
SUDO=""
if [ "$(id -u)" -ne 0 ]; then SUDO="sudo"; fi
export DEBIAN_FRONTEND=noninteractive
$SUDO apt-get update -qq
$SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}"
echo "install-deps: done"
