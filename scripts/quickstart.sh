#!/usr/bin/env bash
# Installs what is missing (scripts/setup.sh), builds marcher, and renders
# the default scene to seed.png.
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/setup.sh
cargo run --release -- render --width 1280 --height 720 --time 1 -o seed.png --force
