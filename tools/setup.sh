#!/usr/bin/env bash
# Installs the Debian 12 packages slicecast builds and tests with; does nothing when all are present.
set -euo pipefail
packages=(
  build-essential cmake ninja-build pkg-config
  mesa-vulkan-drivers libvulkan-dev vulkan-validationlayers glslang-tools spirv-tools
  libglm-dev libopenimageio-dev libopenexr-dev openimageio-tools
  nlohmann-json3-dev zlib1g-dev libgtest-dev libdcmtk-dev
  pybind11-dev python3-dev python3-numpy python3-pytest
  python3 python3-matplotlib
  clang-14 libclang-rt-14-dev
  libopenmpi-dev openmpi-bin procps
  libnlopt-dev
)
missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
[ ${#missing[@]} -eq 0 ] && exit 0
echo "setup: installing ${missing[*]}"
sudo_cmd=()
[ "$(id -u)" -ne 0 ] && sudo_cmd=(sudo)
export DEBIAN_FRONTEND=noninteractive
"${sudo_cmd[@]}" apt-get update -qq
"${sudo_cmd[@]}" apt-get install -y -qq --no-install-recommends "${missing[@]}"
