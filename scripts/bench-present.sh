#!/usr/bin/env bash
# Blit or direct: how the viewer's frames reach the window. Runs
# `marcher view --report` on the seed scene with --present blit and
# --present direct, interleaved round by round (so that the machine's drift
# touches both alike), vsync off, panel hidden, time paused; prints the
# median over rounds of each path's median frame interval and render time,
# and direct's ratio to blit.
# Runs under the current DISPLAY, or starts Xvfb when there is none.
# Usage: scripts/bench-present.sh [WIDTH HEIGHT FRAMES ROUNDS]   (needs python3)
set -euo pipefail
cd "$(dirname "$0")/.."
w=${1:-640}; h=${2:-360}; frames=${3:-200}; rounds=${4:-5}
cargo build --release -q
bin=$PWD/target/release/marcher
if [ -z "${DISPLAY:-}" ] && [ -z "${WAYLAND_DISPLAY:-}" ]; then
  export DISPLAY=:97
  Xvfb "$DISPLAY" -screen 0 "$((w + 64))x$((h + 64))x24" -noreset >/dev/null 2>&1 &
  xvfb=$!
  trap 'kill $xvfb' EXIT
  sleep 1
fi
out=$(mktemp -d)
for r in $(seq "$rounds"); do
  for p in blit direct; do
    MARCHER_VALIDATION=0 "$bin" view --windowed "${w}x${h}" --frames "$frames" --vsync off \
      --no-panel --paused --time 1 --present "$p" --report > "$out/$p.$r.txt"
  done
done
python3 - "$out" "$rounds" "$w" "$h" "$frames" <<'PY'
import re, statistics, sys
out, rounds, w, h, frames = sys.argv[1], int(sys.argv[2]), *sys.argv[3:]
res = {}
for p in ("blit", "direct"):
    runs = []
    for r in range(1, rounds + 1):
        text = open(f"{out}/{p}.{r}.txt").read()
        m = re.search(r"presented by (\w+): median frame ([\d.]+) ms, render ([\d.]+) ms", text)
        if not m or m.group(1) != p:
            sys.exit(f"--present {p} did not report as such:\n{text}")
        blit = re.search(r"blit ([\d.]+) ms", text)
        runs.append((float(m.group(2)), float(m.group(3)), float(blit.group(1)) if blit else None))
    frame = statistics.median(x[0] for x in runs)
    render = statistics.median(x[1] for x in runs)
    blits = [x[2] for x in runs if x[2] is not None]
    res[p] = (frame, render, statistics.median(blits) if blits else None)
print(f"seed scene, {w}x{h} window, {frames} frames, median of {rounds} rounds")
print("| path | frame interval ms | render ms (wall) | blit ms (GPU) | frame vs blit |")
print("|---|---:|---:|---:|---:|")
base = res["blit"][0]
for p, (frame, render, blit) in res.items():
    b = f"{blit:.3f}" if blit is not None else "none"
    print(f"| {p} | {frame:.2f} | {render:.2f} | {b} | {frame / base:.3f} |")
PY
