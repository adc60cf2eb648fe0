#!/usr/bin/env bash
# What each of the seed scene's effects costs: `marcher profile` of the seed
# scene with and without each effect, interleaved round by round so that the
# machine's drift touches every variant alike; prints the median over rounds
# of each variant's median frame time, and its ratio to the full scene's.
# Usage: scripts/bench-effects.sh [WIDTH HEIGHT ROUNDS]   (needs python3)
set -euo pipefail
cd "$(dirname "$0")/.."
w=${1:-640}; h=${2:-360}; rounds=${3:-5}
cargo build --release -q
bin=target/release/marcher
variants=("" "Shadows" "Glow" "Attenuation")
out=$(mktemp -d)
for r in $(seq "$rounds"); do
  for v in "${variants[@]}"; do
    args=(profile --width "$w" --height "$h" --frames 10 --warmup 2 --json)
    [ -n "$v" ] && args+=(--without "$v")
    MARCHER_VALIDATION=0 "$bin" "${args[@]}" > "$out/${v:-all}.$r.json"
  done
done
python3 - "$out" "$rounds" "${variants[@]}" <<'PY'
import json, statistics, sys
out, rounds, variants = sys.argv[1], int(sys.argv[2]), sys.argv[3:] or [""]
variants = [""] + [v for v in variants if v]
res = {}
for v in variants:
    runs = [json.load(open(f"{out}/{v or 'all'}.{r}.json")) for r in range(1, rounds + 1)]
    total = statistics.median(run["total_ms"]["median"] for run in runs)
    passes = {}
    for run in runs:
        for p in run["passes"]:
            passes.setdefault(p["name"], []).append(p["ms"]["median"])
    res[v] = (total, {k: statistics.median(x) for k, x in passes.items()}, runs[0])
base = res[""][0]
dev = res[""][2]["device"]
print(f"seed scene at {res[''][2]['width']}x{res[''][2]['height']} on {dev}, median of {rounds} rounds")
print("| variant | passes (median ms) | frame ms | vs the full scene |")
print("|---|---|---:|---:|")
for v in variants:
    total, passes, _ = res[v]
    name = "all effects" if not v else f"without {v}"
    ps = ", ".join(f"{k} {x:.1f}" for k, x in passes.items())
    print(f"| {name} | {ps} | {total:.1f} | {total / base:.2f} |")
PY
rm -rf "$out"
