#!/usr/bin/env bash
# Installs the Debian packages marcher needs to build and to run headless on
# lavapipe (Mesa's CPU Vulkan driver). Safe to run again: it installs only
# what is missing. Needs root or sudo.
#
#   scripts/setup.sh            what building, rendering and `cargo test` need
#   scripts/setup.sh --video    also ffmpeg, for `render -o clip.mp4 / .webm`
#   scripts/setup.sh --farm     also Slurm and munge, for scripts/farm-test.sh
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
  # the sweep's report.html is tested in a real browser, headless
  chromium
)

for option in "$@"; do
  case "$option" in
    --video) packages+=(ffmpeg) ;;
    # A one-node Slurm cluster (scripts/farm-test.sh); python3 reads the
    # Kubernetes manifest there.
    --farm) packages+=(slurmctld slurmd slurm-client munge python3) ;;
    *)
      echo "setup: unknown option $option (there are --video and --farm)" >&2
      exit 2
      ;;
  esac
done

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
