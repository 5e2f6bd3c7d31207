#!/bin/bash
# Two or more powdersim binaries alternated on the thesis's FT4 scene with the blade in
# the bed: each round runs every binary once for 0.05 s (25 000 steps at the thesis's
# dt) from the same carved bed and prints its particle-steps/s (summary.json). Wall
# time on a shared VM drifts, so compare binaries by the ratio within rounds.
#
#   scripts/ab_scene.sh CARVED START ROUNDS THREADS MODEL BINARY...
#
# CARVED and START are `scene.carved_bed` and `scene.blade_start_m` of
# `powdersim bench --scene ft4 --json`; MODEL is `ct` (constant torque) or `epsd`.
set -euo pipefail
[ $# -ge 6 ] || { sed -n 2,11p "$0"; exit 2; }
carved=$(realpath "$1"); start=$2; rounds=$3; threads=$4; model=$5; shift 5
case "$model" in
  epsd) rolling='{"Epsd":{}}' ;;
  ct) rolling='"ConstantTorque"' ;;
  *) echo "MODEL must be epsd or ct, not '$model'"; exit 2 ;;
esac
bins=(); for b in "$@"; do bins+=("$(realpath "$b")"); done
cd "$(dirname "$0")/.."
for r in $(seq 1 "$rounds"); do
  for b in "${bins[@]}"; do
    out=$(mktemp -d)
    if "$b" run scenarios/ft4_bfe_5977.ron --out "$out/run" --quiet --threads "$threads" \
      --set "particles={\"Restart\":\"$carved\"}" --set "walls.2.motion.Ft4Helix.start_height=$start" \
      --set walls.2.after_fill=false --set time.duration=0.05 --set output.restart_interval=null \
      --set "physics.rolling_model=$rolling" > "$out/stdout" 2> "$out/stderr"; then
      rate=$(python3 -c "import json,sys; print('%.3e' % json.load(open(sys.argv[1]))['particle_steps_per_second'])" "$out/run/summary.json")
    else
      rate="failed: $(tail -1 "$out/stderr")"
    fi
    echo "round $r, $threads thread(s), $model, $b: $rate"
    rm -rf "$out"
  done
done
