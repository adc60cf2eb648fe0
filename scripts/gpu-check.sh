#!/usr/bin/env bash
# marcher's check on a GPU machine, run from the folder scripts/gpu-bundle.sh
# made: the devices; every golden scene rendered with validation on, against
# its golden within the portable tolerance (the differences saved as FLIP
# heatmaps); `bench` at 1920x1080 and 3840x2160 with the tiles sorted and
# not; `profile` over four workgroups; the seed's sweep at 1280x720; `check`
# on the hard cases. Results in OUT (first argument, or $OUT, or ./out):
# results.json (each step: name, exit code, seconds, its output file) and
# summary.md, and each step's output beside them.
#
#   ./gpu-check.sh [OUT]           the whole check (about 5 minutes on a GPU)
#   ./gpu-check.sh --quick [OUT]   small sizes, for a CPU driver (lavapipe)
#
# Exit 0 when every step passed, 1 otherwise.
set -uo pipefail
here=$(cd "$(dirname "$0")" && pwd)
quick=0
if [ "${1:-}" = "--quick" ]; then
  quick=1
  shift
fi
out=${1:-${OUT:-$here/out}}
mkdir -p "$out/render" "$out/diff" "$out/steps"
out=$(cd "$out" && pwd)

# The loader and layers from the bundle, unpacked beside it (not into /),
# used where the machine has no loader of its own; the layers always.
sys="$here/sys"
if [ ! -d "$sys" ]; then
  mkdir -p "$sys"
  for f in "$here"/debs/*.deb; do dpkg -x "$f" "$sys"; done
fi
lib="$sys/usr/lib/x86_64-linux-gnu"
if ! ldconfig -p 2>/dev/null | grep -q 'libvulkan\.so\.1'; then
  export LD_LIBRARY_PATH="$lib${LD_LIBRARY_PATH:+:$LD_LIBRARY_PATH}"
else
  # The layer's own library is found through the path too.
  export LD_LIBRARY_PATH="${LD_LIBRARY_PATH:+$LD_LIBRARY_PATH:}$lib"
fi
export VK_LAYER_PATH="$sys/usr/share/vulkan/explicit_layer.d"
nvidia=/usr/local/nvidia/share/vulkan/icd.d/nvidia_icd.json
if [ -z "${VK_DRIVER_FILES:-}" ] && [ -f "$nvidia" ]; then
  export VK_DRIVER_FILES=$nvidia
fi
export PATH="/usr/bin:/bin:${PATH:-}"
m="$here/marcher"
cd "$here"

if [ "$quick" = 1 ]; then
  hd=(320 180) uhd=(480 270) hd720=(160 90) frames=2 rounds=2
else
  hd=(1920 1080) uhd=(3840 2160) hd720=(1280 720) frames=5 rounds=4
fi

steps=()
failed=0
# step NAME COMMAND...: runs it, its stdout and stderr to steps/NAME.txt.
step() {
  local name=$1
  shift
  local start=$SECONDS
  "$@" >"$out/steps/$name.txt" 2>&1
  local rc=$?
  local secs=$((SECONDS - start))
  [ $rc -eq 0 ] || failed=$((failed + 1))
  steps+=("{\"name\": \"$name\", \"rc\": $rc, \"seconds\": $secs, \"output\": \"steps/$name.txt\"}")
  printf '%-40s %s (%d s)\n' "$name" "$([ $rc -eq 0 ] && echo pass || echo "FAIL ($rc)")" "$secs"
}

step devices "$m" devices

# Each golden: its scene rendered with validation on, then compared. A
# validation error fails the render's step (marcher says how many).
golden_render() {
  local scene=$1 w=$2 h=$3 t=$4 png=$5
  MARCHER_VALIDATION=1 "$m" render "$scene" --width "$w" --height "$h" --time "$t" -o "$png" --force || return $?
}
for g in golden/*.png; do
  base=$(basename "$g" .png)
  size=${base%_t*}
  t=${base##*_t}
  name=${size%_*}
  wh=${size##*_}
  w=${wh%x*}
  h=${wh#*x}
  case "$name" in
    hard_warn_*) scene="scenes/hard/warn/${name#hard_warn_}.ron" ;;
    hard_*) scene="scenes/hard/${name#hard_}.ron" ;;
    *) scene="scenes/$name.ron" ;;
  esac
  step "render-$base" golden_render "$scene" "$w" "$h" "$t" "$out/render/$base.png"
  if grep -q "Vulkan validation error\|validation requested but" "$out/steps/render-$base.txt"; then
    failed=$((failed + 1))
    echo "  validation errors (or no validation layer) in render-$base"
  fi
  step "golden-$base" "$m" diff "$out/render/$base.png" "$g" --heatmap "$out/diff/$base.png" --force
done

for sorted in 1 0; do
  step "bench-${hd[0]}x${hd[1]}-sorted$sorted" env MARCHER_SORT_TILES=$sorted \
    "$m" bench --width "${hd[0]}" --height "${hd[1]}" --frames $frames --rounds $rounds
  step "bench-${uhd[0]}x${uhd[1]}-sorted$sorted" env MARCHER_SORT_TILES=$sorted \
    "$m" bench scenes/seed.ron --width "${uhd[0]}" --height "${uhd[1]}" --frames $frames --rounds $rounds
done
step "profile-workgroups" "$m" profile --width "${hd[0]}" --height "${hd[1]}" --frames $((frames * 4)) \
  --workgroup 8x8,16x8,32x4,16x16
step "profile-seed-4k" "$m" profile --width "${uhd[0]}" --height "${uhd[1]}" --frames $((frames * 4))
step "sweep-seed" "$m" sweep --width "${hd720[0]}" --height "${hd720[1]}" --out "$out/sweep" --force
for s in scenes/hard/*.ron; do
  step "check-$(basename "$s" .ron)" "$m" check "$s"
done

{
  echo "{"
  echo "  \"device\": $(head -c 2000 "$out/steps/devices.txt" | python3 -c 'import json,sys; print(json.dumps(sys.stdin.read()))' 2>/dev/null || echo '""'),"
  echo "  \"quick\": $quick,"
  echo "  \"failed\": $failed,"
  echo "  \"steps\": ["
  for i in "${!steps[@]}"; do
    sep=","
    [ "$i" -eq $((${#steps[@]} - 1)) ] && sep=""
    echo "    ${steps[$i]}$sep"
  done
  echo "  ]"
  echo "}"
} >"$out/results.json"

{
  echo "# marcher on $(grep -m1 -v '^$' "$out/steps/devices.txt" 2>/dev/null || echo 'this machine')"
  echo
  echo "$( [ "$failed" -eq 0 ] && echo "Every step passed." || echo "$failed step(s) failed." ) $( [ "$quick" = 1 ] && echo "(quick sizes)" )"
  echo
  echo "| step | result | seconds |"
  echo "|---|---|---|"
  for s in "${steps[@]}"; do
    n=$(echo "$s" | sed 's/.*"name": "\([^"]*\)".*/\1/')
    rc=$(echo "$s" | sed 's/.*"rc": \([0-9]*\).*/\1/')
    secs=$(echo "$s" | sed 's/.*"seconds": \([0-9]*\).*/\1/')
    echo "| $n | $([ "$rc" = 0 ] && echo pass || echo "FAIL ($rc)") | $secs |"
  done
  echo
  for f in "$out"/steps/bench-*.txt "$out"/steps/profile-*.txt; do
    echo "## $(basename "$f" .txt)"
    echo
    echo '```'
    cat "$f"
    echo '```'
    echo
  done
} >"$out/summary.md"

echo "gpu-check: $failed failed; $out/summary.md, $out/results.json"
[ "$failed" -eq 0 ]
