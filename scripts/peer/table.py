#!/usr/bin/env python3
"""Prints peer_bench.sh's results as small tables.

Usage: python3 scripts/peer/table.py RESULTS.csv CHECKS.jsonl

RESULTS.csv: round,variant,cores,code,particle_steps_per_second,steps,seconds (one row a
run). Each (variant, cores, code) keeps its fastest round, as `powdersim bench
--plugin-costs` does: a run can only be slowed by the rest of the machine, never sped
up. The spread (slowest/fastest) shows how noisy the rounds were.
CHECKS.jsonl: check_bed.py's lines with "variant", "cores" and "round" added; the last
round's are shown, the bed before stepping ("variant": "start") first. "settled" is NO
when any round lost a particle from the vessel, or its largest overlap passed 0.5 % of a
diameter, or a particle moved faster than 0.5 m/s, or the kinetic energy grew past 10×
the given bed's (which has about 0.005 %, 0.07 m/s and 4e-7 J; settled runs end lower).
"""

MAX_OVERLAP = 0.005
MAX_SPEED = 0.5
MAX_KE_GROWTH = 10.0


def settled(c, start):
    ke0 = start["kinetic_energy"] if start else float("inf")
    return (c["inside"] == c["particles"] and c["max_overlap"] < MAX_OVERLAP
            and c["max_speed"] < MAX_SPEED and c["kinetic_energy"] < MAX_KE_GROWTH * ke0)

import csv
import json
import sys


def main():
    results, checks = sys.argv[1], sys.argv[2]
    runs = {}
    order = []
    with open(results) as f:
        for row in csv.DictReader(f):
            key = (row["variant"], int(row["cores"]))
            if key not in order:
                order.append(key)
            runs.setdefault(key, {}).setdefault(row["code"], []).append(
                float(row["particle_steps_per_second"]))
    rounds = max((len(v) for r in runs.values() for v in r.values()), default=0)
    print(f"million particle-steps/s, fastest of {rounds} round(s) "
          "(spread = slowest/fastest round)")
    print(f"{'variant':<8} {'cores':>5} {'powdersim':>10} {'spread':>6} "
          f"{'LIGGGHTS':>10} {'spread':>6} {'powdersim/LIGGGHTS':>18}")
    for key in order:
        r = runs[key]
        ps, lg = r.get("powdersim", []), r.get("liggghts", [])

        def cell(xs):
            if not xs:
                return f"{'-':>10} {'-':>6}"
            return f"{max(xs) / 1e6:>10.3f} {min(xs) / max(xs):>6.2f}"

        ratio = f"{max(ps) / max(lg):>18.3f}" if ps and lg else f"{'-':>18}"
        print(f"{key[0]:<8} {key[1]:>5} {cell(ps)} {cell(lg)} {ratio}")

    last = {}
    ok = {}
    start = None
    with open(checks) as f:
        for line in f:
            c = json.loads(line)
            if c["variant"] == "start":
                start = c
            k = (c["variant"], c["cores"])
            good = settled(c, start) and c["particles"] == (start or c)["particles"]
            ok[k] = ok.get(k, True) and good
            if k not in last or c["round"] >= last[k]["round"]:
                last[k] = c
    if last:
        print()
        print("LIGGGHTS's bed after the timed run (last round; 'start' = the bed it was given)")
        print(f"{'variant':<8} {'cores':>5} {'particles':>9} {'inside':>6} {'max overlap':>11} "
              f"{'max |v| m/s':>11} {'KE J':>9} {'rot. KE J':>9} {'top mm':>7} settled")
        for k, c in last.items():
            cores = c["cores"] if c["variant"] != "start" else "-"
            print(f"{c['variant']:<8} {cores:>5} {c['particles']:>9} {c['inside']:>6} "
                  f"{c['max_overlap']:>11.3g} {c['max_speed']:>11.3g} "
                  f"{c['kinetic_energy']:>9.3g} {c['rotational_energy']:>9.3g} "
                  f"{1e3 * c['top']:>7.2f} {'yes' if ok[k] else 'NO'}")


if __name__ == "__main__":
    main()
