#!/usr/bin/env bash
# Video I/O and process start (docs/performance.md, "Video and Python"):
#   - process start: `compdisp list` 20 times (FFmpeg is a module loaded on
#     first use, so a command that touches no video must not pay for it);
#   - decode: a 1920x1080 10-bit HEVC PQ clip of N frames (written by ffmpeg)
#     read frame by frame through `compdisp video decode` (decode + swscale to
#     16-bit RGB + PNG write) and through `compdisp tonemap --eval none`;
#   - encode: those frames' codes back to FFV1 (`compdisp video encode`).
# bench/video_io.sh [build] [frames]
set -euo pipefail
build=${1:-build}
frames=${2:-24}
C="$build/apps/compdisp/compdisp"
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
echo "machine: $(nproc) cores, load $(cut -d' ' -f1-3 /proc/loadavg)"
if ldd "$C" | grep -q libavcodec; then echo "compdisp links FFmpeg directly (it should not)"; fi
t0=$(date +%s.%N)
for _ in $(seq 20); do "$C" list >/dev/null; done
t1=$(date +%s.%N)
echo "process start (compdisp list): $(echo "($t1 - $t0) / 20" | bc -l | cut -c1-6) s"
ffmpeg -nostdin -v error -y -f lavfi -i testsrc2=size=1920x1080:rate=24 -frames:v "$frames" -pix_fmt yuv420p10le \
  -c:v libx265 -x265-params log-level=error -preset ultrafast -color_primaries bt2020 -color_trc smpte2084 \
  -colorspace bt2020nc "$work/clip.mkv"
t0=$(date +%s.%N); "$C" -q video decode "$work/clip.mkv" -o "$work/frames"; t1=$(date +%s.%N)
echo "video decode 1080p 10-bit HEVC -> 16-bit PNG: $(echo "$frames / ($t1 - $t0)" | bc -l | cut -c1-6) frames/s"
t0=$(date +%s.%N); "$C" -q tonemap "$work/clip.mkv" --eval none -o "$work/tm"; t1=$(date +%s.%N)
echo "tonemap --eval none on the clip: $(echo "$frames / ($t1 - $t0)" | bc -l | cut -c1-6) frames/s"
t0=$(date +%s.%N); "$C" -q video encode "$work/frames" -o "$work/codes.mkv"; t1=$(date +%s.%N)
echo "video encode 16-bit PNG -> FFV1 (10-bit codes): $(echo "$frames / ($t1 - $t0)" | bc -l | cut -c1-6) frames/s"
