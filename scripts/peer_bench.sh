#!/usr/bin/env bash
# peer_bench.sh — powdersim against LIGGGHTS on the same settled bed, in the same run.
#
# Both codes step the very bed `powdersim bench` uses (6000 spheres, r 0.7–0.9 mm,
# 2500 kg/m³, in a 25 mm cylinder) with the same contact law (linear spring–dashpot,
# kn = kt = 1e5 N/m, e = 0.3, μ = 0.75, rolling resistance μr = 0.2), dt = 2e-6 s and
# the same neighbour skin; the runs alternate, round after round, so that whatever else
# the machine is doing slows both alike. Printed: particle-steps/s of each, and the
# ratio powdersim/LIGGGHTS, per rolling model and core count.
#
# Usage: scripts/peer_bench.sh [--out DIR] [--rounds N] [--seconds S] [--cores "1 2"]
#                              [--variants "cdt epsd"] [--steps N] [--types N]
#   --out DIR      work files (default out/peer_bench)
#   --rounds N     interleaved rounds (default 3); each figure is the fastest round's
#   --seconds S    wall seconds per run, both codes (default 15)
#   --cores LIST   powdersim threads = LIGGGHTS MPI processes (default "1 2")
#   --variants L   rolling models (default "cdt epsd"):
#                    cdt    powdersim --rolling          / LIGGGHTS rolling_friction cdt
#                    epsd   powdersim --rolling --epsd   / LIGGGHTS rolling_friction epsd
#                    epsd2  powdersim --rolling --epsd   / LIGGGHTS rolling_friction epsd2
#                  (epsd is Ai et al.'s model C, as powdersim's; epsd2 is LIGGGHTS's
#                  variant with kr = kt R*² and no rolling dashpot — not the same physics.
#                  At dt = 2e-6 s LIGGGHTS's epsd and epsd2 can go unstable on this bed;
#                  the second table says whether its bed stayed settled)
#   --steps N      LIGGGHTS's timed steps (default: from a short calibration run, so that
#                  a run lasts about --seconds)
#   --types N      radius bins = LIGGGHTS atom types for the per-pair damping (default 8)
# Environment: POWDERSIM (default target/release/powdersim, built if missing),
#              LIGGGHTS (default: liggghts on PATH, installed from Debian if missing),
#              MPIRUN (default mpirun), MPIRUN_OPTS (default
#              "--bind-to none --mca mpi_yield_when_idle 1").
# Not part of CI.
set -eu -o pipefail

die() { echo "peer_bench: $*" >&2; exit 1; }
say() { echo "peer_bench: $*" >&2; }

HERE="$(cd "$(dirname "$0")" && pwd)"
ROOT="$(cd "$HERE/.." && pwd)"
PEER="$HERE/peer"

OUT="out/peer_bench"
ROUNDS=3
SECONDS_PER_RUN=15
CORES="1 2"
VARIANTS="cdt epsd"
STEPS=""
TYPES=8
while [ $# -gt 0 ]; do
    case "$1" in
        --out) OUT="$2"; shift 2 ;;
        --rounds) ROUNDS="$2"; shift 2 ;;
        --seconds) SECONDS_PER_RUN="$2"; shift 2 ;;
        --cores) CORES="$2"; shift 2 ;;
        --variants) VARIANTS="$2"; shift 2 ;;
        --steps) STEPS="$2"; shift 2 ;;
        --types) TYPES="$2"; shift 2 ;;
        -h|--help) sed -n '2,/^set -eu/p' "$0" | sed '$d; s/^# \{0,1\}//'; exit 0 ;;
        *) die "unknown argument '$1' (see --help)" ;;
    esac
done
for v in $VARIANTS; do
    case "$v" in cdt|epsd|epsd2) ;; *) die "unknown variant '$v' (cdt, epsd, epsd2)" ;; esac
done
case "$ROUNDS" in ''|*[!0-9]*) die "--rounds wants a whole number" ;; esac
command -v python3 >/dev/null || die "python3 is needed (standard library only)"

# Paths given relative to where the script was started; the default binary is the
# repository's own release build.
OUT="$(realpath -m "$OUT")"
if [ -n "${POWDERSIM:-}" ]; then
    POWDERSIM="$(realpath -m "$POWDERSIM")"
    [ -x "$POWDERSIM" ] || die "POWDERSIM=$POWDERSIM is not an executable file"
else
    POWDERSIM="$ROOT/target/release/powdersim"
    if [ ! -x "$POWDERSIM" ]; then
        say "no $POWDERSIM: building it (cargo build --release)"
        (cd "$ROOT" && cargo build --release) || die "cargo build --release failed"
    fi
fi
MPIRUN="${MPIRUN:-mpirun}"

# --- 1. LIGGGHTS: Debian's package if it is not there --------------------------------
find_liggghts() {
    if [ -n "${LIGGGHTS:-}" ]; then
        echo "$LIGGGHTS"
    elif command -v liggghts >/dev/null; then
        command -v liggghts
    elif dpkg -s liggghts >/dev/null 2>&1; then
        # installed but not as bin/liggghts: take the package's executable in a bin folder
        dpkg -L liggghts | grep -E '/bin/[^/]+$' | head -n1
    fi
}
LIGGGHTS_BIN="$(find_liggghts || true)"
if [ -z "$LIGGGHTS_BIN" ]; then
    say "LIGGGHTS is not installed: installing Debian's package 'liggghts'"
    [ "$(id -u)" = 0 ] || die "not root, so cannot install it: run 'apt-get install liggghts' as root, or set LIGGGHTS=/path/to/binary"
    # --no-install-recommends: the package recommends ParaView, which the bench does not need
    apt-get update -q >&2 || die "apt-get update failed: cannot reach Debian's package registry, so LIGGGHTS cannot be installed"
    DEBIAN_FRONTEND=noninteractive apt-get install -y -q --no-install-recommends liggghts >&2 \
        || die "apt-get install liggghts failed: LIGGGHTS cannot be installed here (set LIGGGHTS=/path/to/binary to use another one)"
    LIGGGHTS_BIN="$(find_liggghts || true)"
    [ -n "$LIGGGHTS_BIN" ] || die "the package liggghts installed no binary (see dpkg -L liggghts)"
fi
[ -x "$LIGGGHTS_BIN" ] || die "LIGGGHTS binary $LIGGGHTS_BIN is not executable"
command -v "$MPIRUN" >/dev/null || die "no $MPIRUN (Debian's liggghts depends on mpi-default-bin, which has it)"
# How LIGGGHTS's processes wait, made like powdersim's threads (override: MPIRUN_OPTS):
#  --bind-to none               the OS places them, as it places powdersim's threads
#                               (binding could pin a rank to a core something else uses);
#  --mca mpi_yield_when_idle 1  a rank waiting for a message yields its core between
#                               polls, as powdersim's idle workers do; Open MPI's default
#                               busy-polls, which made 2 ranks about 3× slower while
#                               another process held one of the 2 cores.
# shellcheck disable=SC2206 # the options are words
MPI_OPTS=(${MPIRUN_OPTS:---bind-to none --mca mpi_yield_when_idle 1})
# Open MPI refuses to run as root without this
[ "$(id -u)" = 0 ] && MPI_OPTS+=(--allow-run-as-root)
say "powdersim: $POWDERSIM"
say "LIGGGHTS:  $LIGGGHTS_BIN ($("$LIGGGHTS_BIN" -h -log none </dev/null 2>/dev/null | sed -n 's/^LIGGGHTS (Version \([^,]*\),.*/\1/p' | head -n1))"

mkdir -p "$OUT/runs"
# the runs of an earlier call would otherwise mix with this one's (only our own files)
rm -f "$OUT"/runs/liggghts-* "$OUT"/runs/powdersim-*
RESULTS="$OUT/results.csv"
CHECKS="$OUT/checks.jsonl"
echo "round,variant,cores,code,particle_steps_per_second,steps,seconds" >"$RESULTS"
: >"$CHECKS"

json_field() { python3 -c 'import json,sys; print(json.loads(sys.stdin.readline())[sys.argv[1]])' "$1"; }

# --- 2. the settled bed powdersim bench uses (made once and cached by powdersim) -----
say "asking powdersim bench for its settled bed"
BED_JSON="$("$POWDERSIM" bench --rolling --particles 6000 --threads 1 --seconds 1 --json)" \
    || die "powdersim bench failed"
BED="$(echo "$BED_JSON" | json_field bed)"
[ -f "$BED" ] || die "powdersim bench named the bed $BED, which does not exist"
say "bed: $BED"

# --- 3. the same particles as a LIGGGHTS data file ----------------------------------
python3 "$PEER/bed_to_data.py" "$BED" "$OUT/bed.data" "$OUT/materials.in" --types "$TYPES" \
    >"$OUT/bed.json" || die "could not convert the bed"
say "data file: $OUT/bed.data ($(cat "$OUT/bed.json"))"
NPART="$(json_field particles <"$OUT/bed.json")"
python3 "$PEER/check_bed.py" "$BED" \
    | python3 -c 'import json,sys; c=json.load(sys.stdin); c.update(variant="start",cores=0,round=0); print(json.dumps(c))' \
    >>"$CHECKS"

# --- 4./5. the runs -------------------------------------------------------------------
liggghts_model() { case "$1" in cdt) echo cdt ;; epsd) echo epsd ;; epsd2) echo epsd2 ;; esac; }
powdersim_flags() { case "$1" in cdt) echo "--rolling" ;; *) echo "--rolling --epsd" ;; esac; }

# run_liggghts VARIANT CORES STEPS TAG: prints "particle-steps/s steps seconds"
run_liggghts() {
    local variant="$1" np="$2" steps="$3" tag="$4" log line
    log="$OUT/runs/liggghts-$tag.log"
    # -screen none: the log file has everything; "Loop time" of the second run (the
    # timed one) is the measurement, the first is the 200-step warm-up
    if ! "$MPIRUN" "${MPI_OPTS[@]}" -np "$np" "$LIGGGHTS_BIN" -in "$PEER/bench.in" \
            -log "$log" -screen none -nocite \
            -var data "$OUT/bed.data" -var materials "$OUT/materials.in" \
            -var rolling "$(liggghts_model "$variant")" -var warmup 200 -var steps "$steps" \
            -var final "$OUT/runs/liggghts-$tag.dump" </dev/null >"$OUT/runs/liggghts-$tag.out" 2>&1; then
        tail -n 20 "$log" "$OUT/runs/liggghts-$tag.out" >&2 || true
        die "LIGGGHTS failed ($variant, $np cores); see $log"
    fi
    # a model combination LIGGGHTS was not built for runs through its slower generic
    # path (up to 20 %, it says): the timing would not be LIGGGHTS at its best
    if grep -q 'not located in any whitelist' "$log"; then
        say "WARNING: LIGGGHTS runs '$variant' unoptimised (not in its whitelist); see $log"
    fi
    line="$(grep '^Loop time of' "$log" | tail -n1)"
    [ -n "$line" ] || die "no 'Loop time' line in $log"
    # "Loop time of T on N procs [(..)] for M steps with A atoms"
    echo "$line" | sed -E 's/^Loop time of ([^ ]+) on [0-9]+ procs.* for ([0-9]+) steps with ([0-9]+) atoms.*/\1 \2 \3/' \
        | awk '{ printf "%.6g %d %.6g\n", $3 * $2 / $1, $2, $1 }'
}

run_powdersim() {
    local variant="$1" n="$2" tag="$3" out
    # shellcheck disable=SC2046 # the flags are words
    out="$("$POWDERSIM" bench $(powdersim_flags "$variant") --particles 6000 --threads "$n" \
        --seconds "$SECONDS_PER_RUN" --json)" || die "powdersim bench failed ($variant, $n threads)"
    echo "$out" >"$OUT/runs/powdersim-$tag.json"
    echo "$out" | python3 -c 'import json,sys; r=json.loads(sys.stdin.readline()); print(r["particle_steps_per_second"], r["steps"], r["wall_seconds"])'
}

# LIGGGHTS runs a number of steps, not a time: a short calibration run per variant and
# core count sets how many make --seconds (it also tries the deck once before the rounds),
# and each timed run resets it from the fastest rate seen so far (a calibration slowed
# by the rest of the machine would otherwise make every run short)
declare -A LG_STEPS LG_BEST
steps_for() {  # steps_for RATE: LIGGGHTS steps for --seconds at RATE particle-steps/s
    python3 -c "import math,sys; r,s,n=map(float,sys.argv[1:]); print(max(100, 100 * math.ceil(r * s / n / 100)))" \
        "$1" "$SECONDS_PER_RUN" "$NPART"
}
faster() { python3 -c "import sys; print(max(map(float, sys.argv[1:])))" "$@"; }
for np in $CORES; do
    for v in $VARIANTS; do
        if [ -n "$STEPS" ]; then
            LG_STEPS[$v,$np]="$STEPS"
            continue
        fi
        # (command substitution, not <(..): a failing run must stop the script)
        res="$(run_liggghts "$v" "$np" 500 "calibrate-$v-$np")"
        read -r rate _ _ <<<"$res"
        LG_BEST[$v,$np]="$rate"
        LG_STEPS[$v,$np]="$(steps_for "$rate")"
        say "LIGGGHTS $v on $np: ${rate} particle-steps/s in calibration -> ${LG_STEPS[$v,$np]} steps a run"
    done
done

for round in $(seq 1 "$ROUNDS"); do
    for np in $CORES; do
        for v in $VARIANTS; do
            tag="$v-$np-r$round"
            # alternate who goes first, so a drift in the machine's load hits both alike
            if [ $((round % 2)) = 1 ]; then order="powdersim liggghts"; else order="liggghts powdersim"; fi
            for code in $order; do
                if [ "$code" = powdersim ]; then
                    res="$(run_powdersim "$v" "$np" "$tag")"
                    read -r rate steps secs <<<"$res"
                else
                    res="$(run_liggghts "$v" "$np" "${LG_STEPS[$v,$np]}" "$tag")"
                    read -r rate steps secs <<<"$res"
                    # the bed must still be a settled bed: nothing lost, nothing flying
                    python3 "$PEER/check_bed.py" "$OUT/runs/liggghts-$tag.dump" \
                        | python3 -c 'import json,sys; c=json.load(sys.stdin); c.update(variant=sys.argv[1],cores=int(sys.argv[2]),round=int(sys.argv[3])); print(json.dumps(c))' "$v" "$np" "$round" \
                        >>"$CHECKS"
                    if [ -z "$STEPS" ]; then
                        LG_BEST[$v,$np]="$(faster "${LG_BEST[$v,$np]}" "$rate")"
                        LG_STEPS[$v,$np]="$(steps_for "${LG_BEST[$v,$np]}")"
                    fi
                fi
                echo "$round,$v,$np,$code,$rate,$steps,$secs" >>"$RESULTS"
                say "round $round/$ROUNDS $v $np core(s): $code $(printf '%.4g' "$rate") particle-steps/s ($steps steps, $(printf '%.1f' "$secs") s)"
            done
        done
    done
done

echo
python3 "$PEER/table.py" "$RESULTS" "$CHECKS" | tee "$OUT/table.txt"
if grep -q ' NO$' "$OUT/table.txt"; then
    echo
    say "WARNING: LIGGGHTS's bed did not stay settled in some run (see the table; logs in $OUT/runs)"
fi
echo
echo "work files: $OUT (results.csv, checks.jsonl, runs/)"
