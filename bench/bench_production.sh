#!/usr/bin/env bash
# The production path (docs/performance.md, "Production path"): whole-process
# `compdisp FAMILY SEQ --eval none` on a sequence of FRAMES frames against the
# family's kernel alone, for tonemap, hdr and bitdepth, and one 1080p EXR
# whole process against the pfstmo_mantiuk08 pipeline.
#
#   kernel      bench_generate: the best of 5 generate calls on frame 0, through
#               the family contract (the call run_sequence makes per frame)
#   streamed    wall time of `compdisp -q FAMILY SEQ -o OUT --eval none -f`
#               (process start to exit: reading, generating, writing every
#               frame, the manifest and the report), as frames/s; with the
#               per-frame stage times of report.json (read and write run on
#               their own threads, overlapping generate)
#   one frame   wall time of `compdisp -q tonemap one.exr --eval none -o OUT -f`
#               against `pfsin one.exr | pfstmo_mantiuk08 -d pd=lcd | pfsout out.png`
#               (best of ROUNDS, alternating)
#
# Content: the built-in HDR scene (bench_tonemap --write-content), frame 0
# written once and copied, as
#   float32   32-bit float ZIP EXR (what bench_tonemap writes; the slowest to decode)
#   half      16-bit half ZIP EXR (Blender's default EXR output)
#   png16     16-bit PNG, display-referred (bitdepth's content: 10-bit codes)
# tonemap: its default display; hdr: examples/hdr/sim2_hdr47.json at the size;
# bitdepth: examples/bitdepth/panel8_240hz.json (4 sub-frames per frame).
# Needs oiiotool, pfstools and pfstmo: scripts/install-deps --bench.
#
# Usage: bench/bench_production.sh [BUILD_DIR]
#   env FRAMES=12 ROUNDS=2 SIZES="1920x1080 3840x2160" FAMILIES="tonemap hdr bitdepth"
set -euo pipefail
build=${1:-build}
compdisp="$build/apps/compdisp/compdisp"
writer="$build/bench/bench_tonemap"
kernel="$build/bench/bench_generate"
for exe in "$compdisp" "$writer" "$kernel"; do
  [ -x "$exe" ] || { echo "build first: cmake --build $build --target compdisp bench_tonemap bench_generate" >&2; exit 1; }
done
for tool in oiiotool pfsin pfsout pfstmo_mantiuk08 python3; do
  command -v "$tool" >/dev/null || { echo "needs $tool: scripts/install-deps --bench" >&2; exit 1; }
done
compdisp=$(realpath "$compdisp")
writer=$(realpath "$writer")
kernel=$(realpath "$kernel")
examples=$(realpath "$(dirname "$0")/../examples")
frames=${FRAMES:-12}
rounds=${ROUNDS:-2}
sizes=${SIZES:-"1920x1080 3840x2160"}
families=${FAMILIES:-"tonemap hdr bitdepth"}
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT

now() { date +%s.%N; }
calc() { awk "BEGIN { print $1 }"; }
min() { awk -v a="$1" -v b="$2" 'BEGIN { print (a < b) ? a : b }'; }
stage() {  # per-frame ms of one stage from report.json's sequence section
  python3 -c 'import json,sys; d=json.load(open(sys.argv[1]))["sections"][0]["data"]; print("%.1f" % (d["timing_ms"][sys.argv[2]] / max(d["generated"], 1)))' "$1" "$2"
}

# The sequence of one content format: FRAMES copies of frame 0.
make_sequence() {  # size format -> prints the folder
  local size=$1 format=$2 dir="$work/seq_${1}_$2" f0
  mkdir -p "$dir"
  local scene="$work/scene_$size.exr"
  [ -f "$scene" ] || "$writer" --write-content="$scene" --size="$size"
  case $format in
    float32) f0="$dir/frame_0000.exr"; cp "$scene" "$f0" ;;
    half) f0="$dir/frame_0000.exr"; oiiotool "$scene" -d half --compression zip -o "$f0" ;;
    png16) f0="$dir/frame_0000.png"; oiiotool "$scene" --mulc 0.004 --clamp:min=0:max=1 -d uint16 -o "$f0" ;;
  esac
  local ext=${f0##*.}
  for i in $(seq 1 $((frames - 1))); do cp "$f0" "$dir/$(printf 'frame_%04d' "$i").$ext"; done
  echo "$dir"
}

printf 'compdisp production path: %s threads (nproc %s), %s frames per sequence, load %s\n' \
  "${OMP_NUM_THREADS:-$(nproc)}" "$(nproc)" "$frames" "$(cut -d' ' -f1-3 /proc/loadavg)"
printf '%-8s %-9s %-7s %9s %9s %9s %6s   per frame: read / generate / write ms\n' \
  family size input "kernel ms" "kernel/s" "whole/s" ratio
for family in $families; do
  for size in $sizes; do
    w=${size%x*} h=${size#*x}
    case $family in
      tonemap) display=default; set=(); formats="float32 half" ;;
      hdr) display="$examples/hdr/sim2_hdr47.json"; set=(--set "/lcd/width=$w" --set "/lcd/height=$h"); formats="float32 half" ;;
      bitdepth) display="$examples/bitdepth/panel8_240hz.json"; set=(); formats=png16 ;;
    esac
    dflag=()
    [ "$display" = default ] || dflag=(-d "$display")
    for format in $formats; do
      seq=$(make_sequence "$size" "$format")
      first=$(ls "$seq" | head -1)
      kernel_ms=$("$kernel" "$family" "$display" "$seq/$first" "${set[@]}" --repeat=5)
      best=1e9
      out="$work/out_${family}_${size}_$format"
      for _ in $(seq "$rounds"); do
        t0=$(now)
        "$compdisp" -q "$family" "$seq" "${dflag[@]}" "${set[@]}" -o "$out" --eval none -f
        t1=$(now)
        best=$(min "$best" "$(calc "$t1 - $t0")")
      done
      kernel_fps=$(calc "1000 / $kernel_ms")
      whole_fps=$(calc "$frames / $best")
      rep="$out/report.json"
      printf '%-8s %-9s %-7s %9.1f %9.2f %9.2f %5.0f%%   %s / %s / %s\n' "$family" "$size" "$format" \
        "$kernel_ms" "$kernel_fps" "$whole_fps" "$(calc "100 * $whole_fps / $kernel_fps")" \
        "$(stage "$rep" read)" "$(stage "$rep" generate)" "$(stage "$rep" write)"
      rm -rf "$out"
    done
    rm -rf "$work"/seq_"${size}"_*
  done
done

# One 1080p frame, whole process against whole process; and the process start
# alone (compdisp --version), which a one-frame run pays in full.
one="$work/one.exr"
"$writer" --write-content="$one" --size=1920x1080
ours=1e9 theirs=1e9 start=1e9
for _ in $(seq "$rounds"); do
  t0=$(now)
  "$compdisp" --version >/dev/null
  t1=$(now)
  start=$(min "$start" "$(calc "($t1 - $t0) * 1000")")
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
printf 'one 1920x1080 EXR, whole process: compdisp %.0f ms (of which process start %.0f ms)   pfsin | pfstmo_mantiuk08 -d pd=lcd | pfsout %.0f ms   speed-up %.1fx (target >= 5x)\n' \
  "$ours" "$start" "$theirs" "$(calc "$theirs / $ours")"
