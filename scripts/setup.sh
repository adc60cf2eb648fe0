#!/usr/bin/env bash
# Installs the Debian packages marcher needs to build and to run headless on
# lavapipe (Mesa's CPU Vulkan driver). Safe to run again: it installs only
# what is missing. Needs root or sudo.
set -euo pipefail

packages=(
  # build: shaderc and the glslang / SPIRV-Tools archives it links against
  libshaderc-dev glslang-dev spirv-tools pkg-config g++
  # run: the Vulkan loader, lavapipe, and the validation layers for tests
  libvulkan1 mesa-vulkan-drivers vulkan-validationlayers vulkan-tools
  # the viewer: the X client libraries winit loads, and for its tests Xvfb
  # and xdotool (which types keys and drags the mouse in it)
  libx11-6 libx11-xcb1 libxcb1 libxcursor1 libxrandr2 libxi6 libxkbcommon0 libxkbcommon-x11-0
  xvfb xdotool
)

missing=()
for p in "${packages[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
    missing+=("$p")
  fi
done

if [ ${#missing[@]} -eq 0 ]; then
  echo "setup: all packages present"
  exit 0
fi

sudo=""
if [ "$(id -u)" -ne 0 ]; then
  sudo="sudo"
fi
echo "setup: installing ${missing[*]}"
$sudo apt-get update -q
DEBIAN_FRONTEND=noninteractive $sudo apt-get install -y -q --no-install-recommends "${missing[@]}"
