#!/usr/bin/env bash
# The production path (docs/performance.md, "Production path"): whole-process
# `compdisp tonemap SEQ --eval none` on a sequence of FRAMES EXR frames
# against the kernel alone, and whole process against whole process for one
# 1080p EXR against the pfstmo_mantiuk08 pipeline.
#
#   kernel      bench_tonemap --time: the best of 5 tonemap() calls on frame 0
#               (display-adaptive operator, pfstmo's "lcd" display), as frames/s
#   streamed    wall time of `compdisp -q tonemap SEQ -o OUT --eval none -f`
#               (process start to exit: reading, generating, writing every
#               frame, the manifest and the report), as frames/s
#   one frame   wall time of `compdisp -q tonemap one.exr --eval none -o OUT -f`
#               against `pfsin one.exr | pfstmo_mantiuk08 -d pd=lcd | pfsout out.png`
#               (best of ROUNDS, alternating)
#
# Frames are the built-in HDR scene (bench_tonemap --write-content), frame 0
# written once and copied. Needs pfstools and pfstmo: scripts/install-deps --bench.
#
# Usage: bench/bench_production.sh [BUILD_DIR]   (env FRAMES=24 ROUNDS=3 SIZES="1920x1080 3840x2160")
set -euo pipefail
build=${1:-build}
compdisp="$build/apps/compdisp/compdisp"
bench="$build/bench/bench_tonemap"
for exe in "$compdisp" "$bench"; do
  [ -x "$exe" ] || { echo "build first: cmake --build $build --target compdisp bench_tonemap" >&2; exit 1; }
done
for tool in pfsin pfsout pfstmo_mantiuk08 python3; do
  command -v "$tool" >/dev/null || { echo "needs $tool: scripts/install-deps --bench" >&2; exit 1; }
done
compdisp=$(realpath "$compdisp")
bench=$(realpath "$bench")
frames=${FRAMES:-24}
rounds=${ROUNDS:-3}
sizes=${SIZES:-"1920x1080 3840x2160"}
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT

now() { date +%s.%N; }
calc() { awk "BEGIN { print $1 }"; }
min() { awk -v a="$1" -v b="$2" 'BEGIN { print (a < b) ? a : b }'; }
stage() {  # per-frame ms of one stage from report.json's sequence section
  python3 -c 'import json,sys; d=json.load(open(sys.argv[1]))["sections"][0]["data"]; print("%.1f" % (d["timing_ms"][sys.argv[2]] / max(d["generated"], 1)))' "$1" "$2"
}

printf 'compdisp production path: %s threads (nproc %s), %s frames per sequence, load %s\n' \
  "${OMP_NUM_THREADS:-$(nproc)}" "$(nproc)" "$frames" "$(cut -d' ' -f1-3 /proc/loadavg)"
for size in $sizes; do
  seq="$work/seq_$size"
  mkdir -p "$seq"
  "$bench" --write-content="$seq/frame_0000.exr" --size="$size"
  for i in $(seq 1 $((frames - 1))); do cp "$seq/frame_0000.exr" "$seq/$(printf 'frame_%04d.exr' "$i")"; done
  kernel_ms=$("$bench" --time="$seq/frame_0000.exr" --preset=lcd --repeat=5)
  best=1e9
  for _ in $(seq "$rounds"); do
    t0=$(now)
    "$compdisp" -q tonemap "$seq" -o "$work/out_$size" --eval none -f
    t1=$(now)
    best=$(min "$best" "$(calc "$t1 - $t0")")
  done
  kernel_fps=$(calc "1000 / $kernel_ms")
  whole_fps=$(calc "$frames / $best")
  rep="$work/out_$size/report.json"
  printf '%-9s kernel %6.1f ms = %5.2f frames/s   whole process %5.2f frames/s (%.2f s for %s frames)   ratio %.0f%% (target >= 80%%)\n' \
    "$size" "$kernel_ms" "$kernel_fps" "$whole_fps" "$best" "$frames" "$(calc "100 * $whole_fps / $kernel_fps")"
  printf '%-9s   per frame in the last run: read %s ms, generate %s ms, write %s ms (read and write overlap generate)\n' \
    "$size" "$(stage "$rep" read)" "$(stage "$rep" generate)" "$(stage "$rep" write)"
done

# One 1080p frame, whole process against whole process.
one="$work/one.exr"
"$bench" --write-content="$one" --size=1920x1080
ours=1e9 theirs=1e9
for _ in $(seq "$rounds"); do
  t0=$(now)
  "$compdisp" -q tonemap "$one" -o "$work/one_out" --eval none -f
  t1=$(now)
  ours=$(min "$ours" "$(calc "($t1 - $t0) * 1000")")
  # A short relative name: pfstmo_mantiuk08 2.2.0 overflows a 31-byte frame-name buffer on longer paths.
  t0=$(now)
  (cd "$work" && pfsin one.exr | pfstmo_mantiuk08 -d pd=lcd 2>/dev/null | pfsout pfs_out.png)
  t1=$(now)
  theirs=$(min "$theirs" "$(calc "($t1 - $t0) * 1000")")
done
printf 'one 1920x1080 EXR, whole process: compdisp %.0f ms   pfsin | pfstmo_mantiuk08 -d pd=lcd | pfsout %.0f ms   speed-up %.1fx (target >= 5x)\n' \
  "$ours" "$theirs" "$(calc "$theirs / $ours")"
