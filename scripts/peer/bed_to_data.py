#!/usr/bin/env python3
"""Turns powdersim bench's settled bed (a restart JSON) into LIGGGHTS input.

Usage: python3 scripts/peer/bed_to_data.py BED.restart.json DATA MATERIALS [--types N]

Writes
  DATA       a LAMMPS/LIGGGHTS data file for `atom_style granular` (Atoms: id type
             diameter density x y z; Velocities: id vx vy vz wx wy wz), so that
             LIGGGHTS steps exactly the particles, velocities and spins powdersim steps;
  MATERIALS  a LIGGGHTS include file with the per-type-pair contact constants of
             powdersim's bench material and `variable wall_type` / `variable skin`.
and prints one JSON line describing the bed (count, radii, skin, types, box).

Why several atom types: powdersim's dashpot is Cn = 2 γ sqrt(m* kn) per pair, m* the
pair's reduced mass (a wall: the particle's mass). LIGGGHTS's hooke/stiffness takes the
damping per *type pair* (absolute_damping on: Cn itself), so the radius range is cut into
N bins, one atom type each, and every type pair gets Cn from its bins' mean masses; with
8 bins over 0.7–0.9 mm the per-pair Cn is within about ±3 % of powdersim's. The last type
(N + 1) is the walls' (floor and cylinder), as in powdersim where the wall has the same
material and infinite mass. Standard library only.
"""

import argparse
import json
import math
import sys

# powdersim bench's material (src/bench.rs bench_material, μr from --rolling)
KN = 1e5  # N/m
KT_OVER_KN = 1.0
CT_OVER_CN = 1.0
MU = 0.75
RESTITUTION = 0.3
MU_R = 0.2
# kr = 2.25 kn μr² R*² (Ai et al. 2011; powdersim's default) is built into LIGGGHTS's
# rolling_friction epsd, so only ηr is written
EPSD_DAMPING_RATIO = 0.3  # ηr (powdersim's default)
SKIN_OVER_RMIN = 0.3  # bench_scenario's neighbour skin
DOMAIN_XY = 0.02  # bench_scenario's domain: x, y in ±20 mm, z from −10 mm
DOMAIN_Z_MIN = -0.01


def damping_ratio(e):
    """γ = −ln e / sqrt(π² + ln² e), as powdersim's contact::lsd::damping_ratio."""
    l = math.log(e)
    return -l / math.sqrt(math.pi**2 + l * l)


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("bed")
    ap.add_argument("data")
    ap.add_argument("materials")
    ap.add_argument("--types", type=int, default=8, help="radius bins (atom types) [8]")
    a = ap.parse_args()

    with open(a.bed) as f:
        restart = json.load(f)
    if restart.get("format") != "powdersim-restart":
        sys.exit(f"bed_to_data: {a.bed} is not a powdersim restart file")
    ps = restart["particles"]
    if not ps:
        sys.exit(f"bed_to_data: {a.bed} has no particles")

    rs = [p["r"] for p in ps]
    rmin, rmax = min(rs), max(rs)
    nb = max(1, a.types)
    width = (rmax - rmin) / nb or 1.0

    def bin_of(r):
        return min(nb - 1, int((r - rmin) / width))

    # density from the stored mass (m = ρ 4/3 π r³), so LIGGGHTS's masses are powdersim's
    rows = []
    mass_sum = [0.0] * nb
    count = [0] * nb
    for p in ps:
        r, m = p["r"], p["m"]
        rho = m / (4.0 / 3.0 * math.pi * r**3)
        b = bin_of(r)
        mass_sum[b] += m
        count[b] += 1
        rows.append((p["id"], b + 1, r, rho, p["x"], p.get("v", [0, 0, 0]), p.get("w", [0, 0, 0])))
    # mean mass per bin (an empty bin gets its centre's mass; it has no particle anyway)
    rho0 = rows[0][3]
    bin_mass = [
        mass_sum[b] / count[b]
        if count[b]
        else rho0 * 4.0 / 3.0 * math.pi * (rmin + (b + 0.5) * width) ** 3
        for b in range(nb)
    ]

    # LAMMPS tags start at 1; powdersim ids start at 0
    id_shift = 1 if min(r[0] for r in rows) == 0 else 0
    ztop = max(r[4][2] + r[2] for r in rows)
    box = [
        [-DOMAIN_XY, DOMAIN_XY],
        [-DOMAIN_XY, DOMAIN_XY],
        [DOMAIN_Z_MIN, ztop + 0.02],
    ]
    ntypes = nb + 1  # the last is the walls'
    with open(a.data, "w") as f:
        f.write(f"LIGGGHTS data file from powdersim bed {a.bed}\n\n")
        f.write(f"{len(rows)} atoms\n{ntypes} atom types\n\n")
        for (lo, hi), ax in zip(box, "xyz"):
            f.write(f"{lo!r} {hi!r} {ax}lo {ax}hi\n")
        f.write("\nAtoms\n\n")
        for i, t, r, rho, x, _, _ in rows:
            f.write(f"{i + id_shift} {t} {2 * r!r} {rho!r} {x[0]!r} {x[1]!r} {x[2]!r}\n")
        f.write("\nVelocities\n\n")
        for i, _, _, _, _, v, w in rows:
            f.write(f"{i + id_shift} {v[0]!r} {v[1]!r} {v[2]!r} {w[0]!r} {w[1]!r} {w[2]!r}\n")

    gamma = damping_ratio(RESTITUTION)

    def reduced_mass(ti, tj):
        # types are 1-based; the wall type has infinite mass, so m* is the particle's
        if ti == ntypes and tj == ntypes:
            return bin_mass[0]  # wall–wall: never used, any finite value
        if ti == ntypes:
            return bin_mass[tj - 1]
        if tj == ntypes:
            return bin_mass[ti - 1]
        mi, mj = bin_mass[ti - 1], bin_mass[tj - 1]
        return mi * mj / (mi + mj)

    def matrix(fn):
        return [fn(i, j) for i in range(1, ntypes + 1) for j in range(1, ntypes + 1)]

    def cn(i, j):
        return 2.0 * gamma * math.sqrt(reduced_mass(i, j) * KN)

    props = [
        ("kn", "kn", matrix(lambda i, j: KN)),
        ("kt", "kt", matrix(lambda i, j: KN * KT_OVER_KN)),
        ("gn", "gamman_abs", matrix(cn)),
        ("gt", "gammat_abs", matrix(lambda i, j: CT_OVER_CN * cn(i, j))),
        ("mu", "coefficientFriction", matrix(lambda i, j: MU)),
        ("mur", "coefficientRollingFriction", matrix(lambda i, j: MU_R)),
        ("etar", "coefficientRollingViscousDamping", matrix(lambda i, j: EPSD_DAMPING_RATIO)),
    ]
    skin = SKIN_OVER_RMIN * rmin
    with open(a.materials, "w") as f:
        f.write("# powdersim bench material as LIGGGHTS per-type-pair properties\n")
        f.write(f"# (written by scripts/peer/bed_to_data.py from {a.bed})\n")
        f.write(f"# types 1..{nb}: radius bins of {width:.4g} m from {rmin:.6g} m; "
                f"type {ntypes}: walls\n")
        f.write(f"# gamma = {gamma:.6f} (e = {RESTITUTION}); Cn = 2 gamma sqrt(m* kn) "
                "with the bins' mean masses\n")
        f.write(f"variable wall_type index {ntypes}\n")
        f.write(f"variable skin index {skin!r}\n")
        for fid, name, vals in props:
            f.write(f"fix m_{fid} all property/global {name} peratomtypepair {ntypes} &\n")
            for i in range(ntypes):
                row = " ".join(f"{v:.10g}" for v in vals[i * ntypes:(i + 1) * ntypes])
                f.write(f"    {row}{' &' if i < ntypes - 1 else ''}\n")

    print(json.dumps({
        "particles": len(rows),
        "r_min": rmin,
        "r_max": rmax,
        "skin": skin,
        "types": ntypes,
        "per_type": count,
        "box": box,
        "gamma": gamma,
    }))


if __name__ == "__main__":
    main()
