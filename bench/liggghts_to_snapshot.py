#!/usr/bin/python3
"""Convert the first snapshot of a LIGGGHTS 'dump custom ... id type x y z radius mass vx vy vz
[omegax omegay omegaz]' into an hourglass snapshot file (layout of src/hourglass/io/snapshot_file.hpp),
so hourglass can start from the very grains LIGGGHTS settled (same positions, radii, masses,
velocities). Angular velocities are zero when the dump has none. No contacts are written: the
contact history of the peer is not transferable (different tangential-spring bookkeeping), and a
settled column re-establishes it within one contact time (~77 steps at dt = 1e-6).

For the throughput-vs-N scan the settled column can be cut or stacked, as the peer's 60k case is
built: --zmax drops grains above Z (bouncers), --copies K stacks K copies shifted by k*DZ in z
(copies k > 0 at rest, new ids), --count N keeps the N lowest grains.

usage: liggghts_to_snapshot.py DUMP OUT.h5 [--zmax Z] [--copies K --dz DZ] [--count N]
"""
import argparse

import h5py
import numpy as np


def read_first_dump(path):
    with open(path) as f:
        lines = f.read().split("\n")
    step = int(lines[lines.index("ITEM: TIMESTEP") + 1])
    n = int(lines[lines.index("ITEM: NUMBER OF ATOMS") + 1])
    jb = next(k for k, l in enumerate(lines) if l.startswith("ITEM: BOX BOUNDS"))
    box = np.array([[float(v) for v in lines[jb + 1 + a].split()[:2]] for a in range(3)])
    ja = next(k for k, l in enumerate(lines) if l.startswith("ITEM: ATOMS"))
    cols = lines[ja].split()[2:]
    data = np.array([[float(v) for v in l.split()] for l in lines[ja + 1:ja + 1 + n]])
    if data.shape != (n, len(cols)):
        raise SystemExit(f"{path}: expected {n} rows of {len(cols)} columns, got {data.shape}")
    return step, box, {c: data[:, k] for k, c in enumerate(cols)}


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("dump")
    ap.add_argument("out")
    ap.add_argument("--zmax", type=float, default=None)
    ap.add_argument("--copies", type=int, default=1)
    ap.add_argument("--dz", type=float, default=0.732, help="vertical shift between copies [m]")
    ap.add_argument("--count", type=int, default=None, help="keep only the N lowest grains")
    a = ap.parse_args()
    step, box, c = read_first_dump(a.dump)
    for need in ("id", "x", "y", "z", "radius", "mass", "vx", "vy", "vz"):
        if need not in c:
            raise SystemExit(f"{a.dump}: column '{need}' missing")
    keep = np.ones(len(c["id"]), bool) if a.zmax is None else c["z"] <= a.zmax
    order = np.argsort(c["id"][keep], kind="stable")

    def col(name):
        return c[name][keep][order]

    pos = np.stack([col("x"), col("y"), col("z")], axis=1)
    vel = np.stack([col("vx"), col("vy"), col("vz")], axis=1)
    if "omegax" in c:
        omega = np.stack([col("omegax"), col("omegay"), col("omegaz")], axis=1)
    else:
        omega = np.zeros_like(pos)
    ids, rad, mass = col("id"), col("radius"), col("mass")
    if a.copies > 1:
        n1, id_off = len(ids), ids.max()
        pos = np.concatenate([pos + [0.0, 0.0, k * a.dz] for k in range(a.copies)])
        vel = np.concatenate([vel] + [np.zeros_like(vel)] * (a.copies - 1))
        omega = np.concatenate([omega] + [np.zeros_like(omega)] * (a.copies - 1))
        ids = np.concatenate([ids + k * id_off for k in range(a.copies)])
        rad, mass = np.tile(rad, a.copies), np.tile(mass, a.copies)
        assert len(ids) == a.copies * n1
    if a.count is not None:
        if a.count > len(ids):
            raise SystemExit(f"--count {a.count} > {len(ids)} grains available (use more --copies)")
        low = np.sort(np.argsort(pos[:, 2], kind="stable")[:a.count])
        pos, vel, omega, ids, rad, mass = pos[low], vel[low], omega[low], ids[low], rad[low], mass[low]
    n = len(ids)
    box[2, 1] = max(box[2, 1], pos[:, 2].max() + 0.1)
    # an initial state for a new run: step and time start at zero (the peer's step is kept as an attribute)
    peer_step, step, time = step, 0, 0.0
    with h5py.File(a.out, "w") as f:
        h = f.create_group("h5md")
        h.attrs["version"] = np.array([1, 1], dtype=np.int32)
        h.create_group("author").attrs["name"] = "bench/liggghts_to_snapshot.py"
        cr = h.create_group("creator")
        cr.attrs["name"] = "LIGGGHTS 3.8 dump via hourglass bench"
        cr.attrs["version"] = "1"
        allg = f.create_group("particles/all")
        b = allg.create_group("box")
        b.attrs["dimension"] = np.int32(3)
        b.attrs["boundary"] = np.array([b"none", b"none", b"none"])
        b.create_dataset("edges", data=box[:, 1] - box[:, 0])

        def series(name, value):
            g = allg.create_group(name)
            g.create_dataset("step", data=np.array([step], dtype=np.int64))
            g.create_dataset("time", data=np.array([time]))
            g.create_dataset("value", data=value[None, ...])

        series("position", pos)
        series("velocity", vel)
        series("angular_velocity", omega)
        series("id", ids.astype(np.int64))
        series("radius", rad)
        series("mass", mass)
        for grp in ("contacts/pair", "contacts/wall"):
            f.create_group(grp)
        f["contacts/pair"].create_dataset("i", data=np.zeros(0, np.int64))
        f["contacts/pair"].create_dataset("j", data=np.zeros(0, np.int64))
        f["contacts/pair"].create_dataset("force", data=np.zeros((0, 3)))
        f["contacts/pair"].create_dataset("branch", data=np.zeros((0, 3)))
        f["contacts/wall"].create_dataset("id", data=np.zeros(0, np.int64))
        f["contacts/wall"].create_dataset("wall", data=np.zeros(0, np.int32))
        f["contacts/wall"].create_dataset("force", data=np.zeros((0, 3)))
        f["contacts/wall"].create_dataset("point", data=np.zeros((0, 3)))
        p = f.create_group("parameters")
        p.attrs["config_text"] = f"# converted from LIGGGHTS dump {a.dump}\n"
        p.attrs["dim"] = np.int32(3)
        p.attrs["source_step"] = np.int64(peer_step)
        p.attrs["wall_names"] = np.array([b""])[:0]
    print(f"wrote {a.out}: {n} grains from {a.dump} (step {peer_step}), z in [{pos[:, 2].min():.4f}, {pos[:, 2].max():.4f}] m")


if __name__ == "__main__":
    main()
