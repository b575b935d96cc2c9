#!/bin/sh
# The wall under mpirun on loopback: a 2x2 wall on 5 ranks (rank 0 the
# server), then the same with rank 2 killed at frame 1 (SIGKILL from itself,
# COMPDISP_WALL_TEST_KILL): the server reports it within the timeout and keeps
# the frame before it; without recovery mpirun ends the job itself - no hang
# either way; and -np 3 for four tiles is refused. Skips (77) where mpirun
# is absent.
set -u
BIN=$1
SRC=$2
if ! command -v mpirun >/dev/null 2>&1; then
  echo "mpirun not found (apt-get install openmpi-bin libopenmpi-dev): skipped"
  exit 77
fi
DIR=$(mktemp -d)
trap 'rm -rf "$DIR"' EXIT
python3 - "$SRC/examples/wall/monitors_2x2.json" "$DIR/m.json" <<'PY'
import json, sys
j = json.loads("".join(l for l in open(sys.argv[1]) if not l.lstrip().startswith("//")))
j["grid"]["tile_width"], j["grid"]["tile_height"] = 96, 60
j["camera_path"]["frames"] = 3
j["network"] = {"timeout_s": 8}  # generous: the sanitizer build runs this too
json.dump(j, open(sys.argv[2], "w"))
PY
test -s "$DIR/m.json" || { echo "cannot write the description"; exit 1; }
MPI="mpirun --allow-run-as-root --oversubscribe --mca orte_enable_recovery 1 -np 5"
# LeakSanitizer's exit-time check stops threads with ptrace; OpenMPI's progress threads and llvmpipe's make
# it crash (see tests/cli/cli_util.h, run_cli_gl): leaks stay checked in-process by wall_tests.
export ASAN_OPTIONS="${ASAN_OPTIONS:-}:detect_leaks=0"
timeout 240 $MPI "$BIN" -q wall -d "$DIR/m.json" -o "$DIR/ok" > "$DIR/ok.log" 2>&1
rc=$?
if [ $rc -ne 0 ]; then echo "mpirun run failed ($rc):"; cat "$DIR/ok.log"; exit 1; fi
grep -q '"transport": "mpi"' "$DIR/ok/signals/session.json" || { echo "not run over MPI"; cat "$DIR/ok/signals/session.json"; exit 1; }
test -f "$DIR/ok/signals/frame_002/tile_c1_r1.png" || { echo "missing tile image"; exit 1; }
test -f "$DIR/ok/perceived/wall_frame_002.png" || { echo "missing stitched wall"; exit 1; }
echo "2x2 wall on 5 ranks: ok"

# With recovery enabled mpirun lets the job go on when a rank dies, so the server detects it; mpirun
# then drops the ranks' exit codes (it returns 0), so the fault is checked by its message and output.
start=$(date +%s)
timeout 120 $MPI -x COMPDISP_WALL_TEST_KILL=2:1 "$BIN" -q wall -d "$DIR/m.json" -o "$DIR/killed" > "$DIR/killed.log" 2>&1
rc=$?
took=$(( $(date +%s) - start ))
cat "$DIR/killed.log"
if [ $rc -eq 124 ]; then echo "a killed rank: the run hung"; exit 1; fi
grep -q "compdisp: error: .*rank 2 (tile at column 1, row 0) did not report ready for frame 1 within 8 s" "$DIR/killed.log" ||
  { echo "no message naming the rank, tile and frame"; exit 1; }
test -f "$DIR/killed/signals/frame_000/tile_c0_r0.png" || { echo "the frame before the fault was not kept"; exit 1; }
test ! -e "$DIR/killed/signals/frame_001" || { echo "the frame of the fault was written"; exit 1; }
grep -q '"fault"' "$DIR/killed/report.json" || { echo "no fault in report.json"; exit 1; }
echo "killed rank detected by the server in ${took} s, frame 0 kept: ok"

# Without recovery mpirun itself ends the job at once with its own message: non-zero, no hang.
timeout 120 mpirun --allow-run-as-root --oversubscribe -np 5 -x COMPDISP_WALL_TEST_KILL=2:1 "$BIN" -q wall \
  -d "$DIR/m.json" -o "$DIR/killed2" > "$DIR/killed2.log" 2>&1
rc=$?
if [ $rc -eq 0 ] || [ $rc -eq 124 ]; then cat "$DIR/killed2.log"; echo "without recovery: exit $rc"; exit 1; fi
grep -q "rank 2" "$DIR/killed2.log" || { cat "$DIR/killed2.log"; echo "mpirun did not name the rank"; exit 1; }
echo "without recovery: mpirun stopped the job (exit $rc): ok"

# Too few ranks for the tiles: one message from rank 0, exit 2, no output, the other ranks released.
timeout 60 mpirun --allow-run-as-root --oversubscribe -np 3 "$BIN" -q wall -d "$DIR/m.json" -o "$DIR/few" > "$DIR/few.log" 2>&1
rc=$?
grep -q "/tiles: more tiles than ranks; allowed: at most 2 tiles for mpirun -np 3" "$DIR/few.log" || { cat "$DIR/few.log"; echo "no message"; exit 1; }
if [ $rc -eq 0 ] || [ $rc -eq 124 ] || [ -e "$DIR/few" ]; then cat "$DIR/few.log"; echo "-np 3: exit $rc"; exit 1; fi
echo "more tiles than ranks under mpirun: refused (exit $rc): ok"
