#!/usr/bin/env bash
# Display-adaptive tone mapping: compdisp against pfstmo_mantiuk08 (pfstools,
# Debian package pfstmo) in the same run, on the same 1920x1080 HDR frame
# (the built-in scene, 10^-2 .. 10^4 cd/m², written as float EXR) and the same
# display model (pfstmo's predefined displays, compdisp's presets of the same
# values). Reports both times and the PU21 difference between the results.
#
# Times: pfstmo_mantiuk08 prints its own timings; its compute time is the sum
# of "Conditional density", "Computing a tone-curve" and "Apply tone-curve"
# (reading and writing the pfs stream excluded). compdisp's is the tonemap()
# call (analysis, tone curve, mapping, inverse EOTF and quantization, the
# displayed appearance). Rounds alternate the two; the best round counts.
# Results: pfstmo writes display pixel values; both are turned into displayed
# luminance by the same display model and compared with PU21-PSNR / PU21-SSIM.
#
# Usage: bench/compare_pfstmo.sh [BUILD_DIR] [PRESET...]   (default: build lcd)
set -euo pipefail
build=${1:-build}
shift || true
presets=("$@")
[ ${#presets[@]} -gt 0 ] || presets=(lcd)
bench="$build/bench/bench_tonemap"
[ -x "$bench" ] || { echo "build first: make build" >&2; exit 1; }
for tool in pfsinexr pfsoutexr pfstmo_mantiuk08; do
  command -v "$tool" >/dev/null || { echo "needs $tool: scripts/install-deps --bench" >&2; exit 1; }
done
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
rounds=${ROUNDS:-3}

"$bench" --write-content="$work/scene.exr" --size=1920x1080

min() { awk -v a="$1" -v b="$2" 'BEGIN { print (a < b) ? a : b }'; }
printf 'pfstmo_mantiuk08 %s, compdisp %s threads, %s rounds, 1920x1080 RGB float\n' \
  "$(dpkg-query -W -f='${Version}' pfstmo 2>/dev/null || echo '?')" "${OMP_NUM_THREADS:-$(nproc)}" "$rounds"
for preset in "${presets[@]}"; do
  pfs_best=1e9 pfs_wall_best=1e9 ours_best=1e9
  for _ in $(seq "$rounds"); do
    t0=$(date +%s.%N)
    # A short relative name: pfstmo_mantiuk08 2.2.0 overflows its 31-byte frame-name
    # buffer for input paths of 28 to 30 characters.
    (cd "$work" && pfsinexr scene.exr | pfstmo_mantiuk08 -d "pd=$preset" 2>pfstmo.log | pfsoutexr pfstmo.exr 2>/dev/null)
    t1=$(date +%s.%N)
    compute=$(tr '\r' '\n' <"$work/pfstmo.log" |
      awk '/Activity (Conditional density|Computing a tone-cuve|Computing a tone-curve|Apply tone-curve) took/ { s += $(NF-1) } END { print s * 1000 }')
    pfs_best=$(min "$pfs_best" "$compute")
    pfs_wall_best=$(min "$pfs_wall_best" "$(awk -v a="$t0" -v b="$t1" 'BEGIN { print (b - a) * 1000 }')")
    ours=$("$bench" --time="$work/scene.exr" --preset="$preset" --repeat=3)
    ours_best=$(min "$ours_best" "$ours")
  done
  "$bench" --pfstmo-diff="$work/pfstmo.exr" --scene="$work/scene.exr" --preset="$preset" >"$work/diff.txt"
  value() { awk -v k="$1" '$1 == k { print $2 }' "$work/diff.txt"; }
  printf '%-10s pfstmo_mantiuk08 %7.1f ms (compute; %.0f ms with pfs I/O)   compdisp %6.1f ms   speed-up %.1fx\n' \
    "$preset" "$pfs_best" "$pfs_wall_best" "$ours_best" "$(awk -v a="$pfs_best" -v b="$ours_best" 'BEGIN { print a / b }')"
  printf '%-10s compdisp vs pfstmo: PU21-PSNR %s dB, PU21-SSIM %s; against the scene: PU21-PSNR %s (compdisp) / %s (pfstmo) dB, contrast distortion %s / %s JND\n' \
    "$preset" "$(value pu21_psnr_ours_vs_pfstmo)" "$(value pu21_ssim_ours_vs_pfstmo)" "$(value pu21_psnr_scene_vs_ours)" \
    "$(value pu21_psnr_scene_vs_pfstmo)" "$(value contrast_distortion_ours)" "$(value contrast_distortion_pfstmo)"
done
