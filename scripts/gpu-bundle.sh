#!/usr/bin/env bash
# Puts into one folder what a bare Linux machine with a GPU and its driver
# needs to check marcher there (no Rust, no network, no Vulkan loader): the
# release binary, the Vulkan loader and validation layers as Debian packages
# (unpacked by the check into the folder, never into /), the scenes and the
# goldens, and scripts/gpu-check.sh, which does the rest (DEVELOPERS.md).
#
#   scripts/gpu-bundle.sh [FOLDER]     (default: target/gpu-bundle)
#
# Needs what scripts/setup.sh installs and the Debian archive (for the
# packages); the folder stays under 64 MiB, the most a device call carries.
set -euo pipefail
cd "$(dirname "$0")/.."
out=${1:-target/gpu-bundle}
cargo build --release --quiet
rm -rf "$out"
mkdir -p "$out/debs" "$out/scenes" "$out/golden"
cp target/release/marcher "$out/marcher"
strip "$out/marcher" 2>/dev/null || true
cp -r scenes/. "$out/scenes/"
cp tests/golden/*.png "$out/golden/"
cp scripts/gpu-check.sh "$out/gpu-check.sh"
(cd "$out/debs" && apt-get download -q libvulkan1 vulkan-validationlayers >/dev/null)
# The binary needs nothing past glibc, libstdc++ and the loader it opens
# itself: said if that changes.
missing=$(ldd "$out/marcher" | grep "not found" || true)
if [ -n "$missing" ]; then
  echo "gpu-bundle: the binary needs libraries this machine lacks: $missing" >&2
  exit 1
fi
size=$(du -sb "$out" | cut -f1)
if [ "$size" -gt $((64 << 20)) ]; then
  echo "gpu-bundle: $out is $((size >> 20)) MiB, more than the 64 a device call carries" >&2
  exit 1
fi
echo "gpu-bundle: $out ($((size >> 20)) MiB): $(ls "$out" | tr '\n' ' ')"
