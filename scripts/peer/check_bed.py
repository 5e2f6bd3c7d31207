#!/usr/bin/env python3
"""Is a bed still a settled bed? Prints one JSON line about it.

Usage: python3 scripts/peer/check_bed.py FILE [--vessel-radius R]

FILE is a powdersim restart JSON (the bed before stepping) or a LIGGGHTS dump written
by scripts/peer/bench.in (`write_dump ... custom id type radius x y z vx vy vz omegax
omegay omegaz`, the state after the timed run). Printed, in SI units:
  particles      how many there are (LIGGGHTS drops the ones that leave its box)
  inside         how many are inside the vessel (0 ≤ z, within the cylinder, r included)
  max_overlap    the largest overlap, as powdersim counts it: pair δ / (2 min(ri, rj)),
                 wall δ / (2 r)
  max_speed      the largest particle speed, m/s
  kinetic_energy translational, J;  rotational_energy: ½ I ω² summed, J
  top            the highest sphere top, m
Standard library only; pairs are found with a cell grid.
"""

import argparse
import json
import math


def read(path):
    """(r, x, v, w) lists of every particle in FILE."""
    with open(path) as f:
        head = f.read(1)
        f.seek(0)
        if head == "{":
            ps = json.load(f)["particles"]
            return [(p["r"], p["x"], p.get("v", [0, 0, 0]), p.get("w", [0, 0, 0])) for p in ps]
        lines = f.read().splitlines()
    k = next(i for i, l in enumerate(lines) if l.startswith("ITEM: ATOMS"))
    cols = lines[k].split()[2:]
    at = {c: i for i, c in enumerate(cols)}
    out = []
    for l in lines[k + 1:]:
        v = l.split()
        if not v:
            continue
        g = lambda c: float(v[at[c]])
        out.append((
            g("radius"),
            [g("x"), g("y"), g("z")],
            [g("vx"), g("vy"), g("vz")],
            [g("omegax"), g("omegay"), g("omegaz")],
        ))
    return out


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("file")
    ap.add_argument("--vessel-radius", type=float, default=0.0125)
    ap.add_argument("--density", type=float, default=2500.0)
    a = ap.parse_args()
    ps = read(a.file)
    R = a.vessel_radius

    max_ov = 0.0
    inside = 0
    ke = rke = 0.0
    vmax = 0.0
    top = -math.inf
    for r, x, v, w in ps:
        m = a.density * 4.0 / 3.0 * math.pi * r**3
        s2 = v[0] ** 2 + v[1] ** 2 + v[2] ** 2
        ke += 0.5 * m * s2
        rke += 0.5 * 0.4 * m * r * r * (w[0] ** 2 + w[1] ** 2 + w[2] ** 2)
        vmax = max(vmax, math.sqrt(s2))
        top = max(top, x[2] + r)
        rho = math.hypot(x[0], x[1])
        if x[2] >= -r and rho <= R + r:
            inside += 1
        max_ov = max(max_ov, (r - x[2]) / (2 * r), (rho + r - R) / (2 * r))

    # pairs: cells of the largest diameter, each pair looked at once
    cell = 2 * max(p[0] for p in ps) if ps else 1.0
    grid = {}
    for i, (r, x, _, _) in enumerate(ps):
        grid.setdefault(tuple(int(math.floor(c / cell)) for c in x), []).append(i)
    for (cx, cy, cz), members in grid.items():
        near = []
        for dx in (-1, 0, 1):
            for dy in (-1, 0, 1):
                for dz in (-1, 0, 1):
                    near.extend(grid.get((cx + dx, cy + dy, cz + dz), ()))
        for i in members:
            ri, xi = ps[i][0], ps[i][1]
            for j in near:
                if j <= i:
                    continue
                rj, xj = ps[j][0], ps[j][1]
                d = math.dist(xi, xj)
                ov = ri + rj - d
                if ov > 0:
                    max_ov = max(max_ov, ov / (2 * min(ri, rj)))

    print(json.dumps({
        "particles": len(ps),
        "inside": inside,
        "max_overlap": max(max_ov, 0.0),
        "max_speed": vmax,
        "kinetic_energy": ke,
        "rotational_energy": rke,
        "top": top,
    }))


if __name__ == "__main__":
    main()
