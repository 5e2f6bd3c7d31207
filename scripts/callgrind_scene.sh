#!/bin/bash
# Instructions per particle-step of the thesis's FT4 scene with the blade in the bed,
# counted by valgrind's callgrind (repeatable, unlike wall time on a shared machine).
#
#   scripts/callgrind_scene.sh BINARY [BED] [STEPS] [MODEL]
#
# BED is a settled bed (a run's fill.restart.json; default: the bench's own cached fill).
# `BINARY bench --scene ft4 --epsd` carves the blade 15 mm into it (cached in
# $TMPDIR/powdersim-bench), then a fixed number of steps (default 1500) of
# `BINARY run scenarios/ft4_bfe_5977.ron` from that carved bed (MODEL `epsd`, the
# default, or `ct` for the scene's constant torque; one thread, outputs off but the
# restart file at the end) runs under callgrind. The count is of the whole
# program, start-up included; run two binaries on the same bed to compare them.
set -euo pipefail
bin=$(realpath "$1"); bed=${2:-}; steps=${3:-1500}; model=${4:-epsd}
case "$model" in
  epsd) rolling='{"Epsd":{}}' ;;
  ct) rolling='"ConstantTorque"' ;;
  *) echo "MODEL must be epsd or ct, not '$model'"; exit 2 ;;
esac
cd "$(dirname "$0")/.."
command -v valgrind >/dev/null || { echo "valgrind is missing (apt-get install valgrind)"; exit 1; }
args=(bench --scene ft4 --epsd --threads 1 --seconds 1 --json)
[ -n "$bed" ] && args+=(--bed "$bed")
json=$("$bin" "${args[@]}")
read -r carved start < <(python3 -c "import json,sys; s=json.loads(sys.argv[1])['scene']; print(s['carved_bed'], s['blade_start_m'])" "$json")
out=$(mktemp -d); cg=$out/callgrind.out
duration=$(python3 -c "print($steps * 2e-6)")
valgrind --tool=callgrind --callgrind-out-file="$cg" "$bin" run scenarios/ft4_bfe_5977.ron --out "$out/run" --quiet \
  --threads 1 --set "particles={\"Restart\":\"$carved\"}" --set "walls.2.motion.Ft4Helix.start_height=$start" \
  --set walls.2.after_fill=false --set "time.duration=$duration" --set output.vtk=null \
  --set "physics.rolling_model=$rolling" > "$out/valgrind.log" 2>&1
total=$(callgrind_annotate "$cg" 2>/dev/null | grep 'PROGRAM TOTALS' | awk '{print $1}' | tr -d ,)
# the step schedule alone (inclusive): without start-up and rayon's idle spinning
schedule=$(callgrind_annotate --inclusive=yes "$cg" 2>/dev/null | grep 'Schedule::run \[' | head -1 | awk '{print $1}' | tr -d , || true)
echo "step schedule: ${schedule:-?} instructions"
python3 - "$total" "$out/run/summary.json" <<'PY'
import json, sys
total = int(sys.argv[1]); s = json.load(open(sys.argv[2]))
n, steps = s["particles_final"], s["steps"]
print(f"{total} instructions, {steps} steps of {n} particles: {total / steps / n:.1f} per particle-step")
PY
echo "callgrind data: $cg"
