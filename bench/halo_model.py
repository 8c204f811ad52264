#!/usr/bin/python3
"""Halo model of a slab decomposition along z of a packed cylindrical silo (docs/halo_model.md).

A MODEL, not a measurement: per step and per rank, the ghosts a rank receives, the bytes and
messages of their exchange, and the strong-scaling efficiency this projects from two measured
inputs, the compute time per grain-step (bench/peer_results/compare_flow60k_s12.json) and the
per-message cost of a ping-pong on this machine (bench/halo_results/pingpong_*.json).

    /usr/bin/python3 bench/halo_model.py [--out bench/halo_results/halo_model.json]
"""
import argparse
import json
import math
import os
from dataclasses import dataclass
from pathlib import Path

HERE = Path(__file__).resolve().parent
# x, v, omega (3 doubles each), radius, mass (1 each), id (8 bytes): the MPI design's ghost fields.
BYTES_PER_GHOST = (3 + 3 + 3 + 1 + 1) * 8 + 8


@dataclass(frozen=True)
class Silo:
    name: str
    grains: int
    silo_radius: float      # m
    grain_radius: float     # m (mono-disperse: r_max = r)
    skin: float             # m (Verlet skin)
    packing: float = 0.60   # solid fraction of the packed column


def grain_volume(r):
    return 4.0 / 3.0 * math.pi * r ** 3


def number_density(silo):
    """Grains per m^3 in the packed column."""
    return silo.packing / grain_volume(silo.grain_radius)


def column_height(silo):
    """Height the grains stand at their packing in the cylinder (the decomposed length)."""
    return silo.grains / (number_density(silo) * math.pi * silo.silo_radius ** 2)


def ghost_thickness(silo):
    """Ghost layer: the largest pair cut (2 r_max) plus the skin, as the neighbour list's reach."""
    return 2.0 * silo.grain_radius + silo.skin


def ghosts_per_face(density, silo_radius, thickness):
    """Grains within `thickness` of one slab face: density x disk area x thickness."""
    return density * math.pi * silo_radius ** 2 * thickness


def max_ranks(silo):
    """Slabs thinner than the ghost layer would need ghosts from beyond the adjacent rank."""
    return int(column_height(silo) // ghost_thickness(silo))


def slab_ghosts(silo, ranks):
    """Ghosts received per step by each rank (list, rank order) for equal-count slabs; the two end
    ranks have one neighbour, the others two. Raises if a slab is thinner than the ghost layer."""
    if ranks < 1 or ranks > max(1, max_ranks(silo)):
        raise ValueError(f"{ranks} ranks: slabs of {column_height(silo) / max(ranks, 1):.4g} m are thinner "
                         f"than the ghost layer {ghost_thickness(silo):.4g} m (at most {max_ranks(silo)} ranks)")
    face = ghosts_per_face(number_density(silo), silo.silo_radius, ghost_thickness(silo))
    return [face * ((r > 0) + (r < ranks - 1)) for r in range(ranks)]


@dataclass(frozen=True)
class MessageCost:
    """One-way time of a message against its size: the measured ping-pong table, interpolated
    linearly between sizes and extended beyond the largest by its bandwidth."""
    sizes: tuple
    times: tuple

    def time(self, nbytes):
        s, t = self.sizes, self.times
        if nbytes <= s[0]:
            return t[0]
        for k in range(1, len(s)):
            if nbytes <= s[k]:
                return t[k - 1] + (t[k] - t[k - 1]) * (nbytes - s[k - 1]) / (s[k] - s[k - 1])
        return t[-1] + (nbytes - s[-1]) * (t[-1] - t[-2]) / (s[-1] - s[-2])


def load_message_cost(path, column="one_way_min_s"):
    rows = json.loads(Path(path).read_text())["rows"]
    times, best = [], 0.0
    for r in rows:  # a loaded machine can make a larger message look faster: keep the table monotone
        best = max(best, r[column])
        times.append(best)
    return MessageCost(tuple(r["bytes"] for r in rows), tuple(times))


@dataclass(frozen=True)
class StepCost:
    owned: float            # grains this rank integrates
    duplicated: float       # grain-equivalents of cross-boundary pairs computed on both sides
    halo_bytes: float       # bytes sent per step (= received, for an interior rank)
    halo_messages: int      # halo messages sent per step
    compute_s: float
    halo_s: float
    reduce_s: float

    @property
    def total_s(self):
        return self.compute_s + self.halo_s + self.reduce_s


def step_cost(silo, ranks, seconds_per_grain_step, cost, bytes_per_ghost=BYTES_PER_GHOST):
    """The slowest (interior) rank's step. Ghost forces are not sent back (each rank computes its
    owned grains' whole force), so a pair across a face is computed on both sides; each received
    ghost costs at most half a grain (docs/halo_model.md). The faces are exchanged in two phases
    (down, then up; send and receive of a phase overlap), not overlapped with compute. The rebuild
    decision needs an allreduce per step: ceil(log2 P) latency-bound rounds."""
    ghosts = max(slab_ghosts(silo, ranks))
    faces = 2 if ranks > 2 else ranks - 1
    per_face = ghosts / faces if faces else 0.0
    message = per_face * bytes_per_ghost
    owned = silo.grains / ranks
    duplicated = 0.5 * ghosts
    return StepCost(owned=owned, duplicated=duplicated, halo_bytes=faces * message, halo_messages=faces,
                    compute_s=(owned + duplicated) * seconds_per_grain_step,
                    halo_s=faces * cost.time(message) if faces else 0.0,
                    reduce_s=math.ceil(math.log2(ranks)) * cost.time(8) if ranks > 1 else 0.0)


def efficiency(silo, ranks, seconds_per_grain_step, cost):
    """Strong-scaling efficiency: one rank's step time over ranks x the P-rank step time."""
    one = silo.grains * seconds_per_grain_step
    return one / (ranks * step_cost(silo, ranks, seconds_per_grain_step, cost).total_s)


def seconds_per_grain_step(path=HERE / "peer_results" / "compare_flow60k_s12.json"):
    """1 / hourglass's median one-thread rate on flow60k (the paper's grains and contact law)."""
    doc = json.loads(Path(path).read_text())
    one = next(s for s in doc["summary"] if s["workers"] == 1)
    return 1.0 / one["hg_pss_median"]


PAPER = Silo("paper (examples/paper.toml geometry, 262,144 grains)", 262144, 0.5, 0.015625, 0.003)
BIG = Silo("10M grains, d = 1/32 m, R = 2 m", 10_000_000, 2.0, 0.015625, 0.003)
RANKS = [2, 4, 8, 16, 32, 64]


def table(silo, tgs, costs, bytes_per_ghost=BYTES_PER_GHOST):
    rows = []
    for p in RANKS:
        row = {"ranks": p}
        for label, cost in costs.items():
            c = step_cost(silo, p, tgs, cost, bytes_per_ghost)
            row.update({"owned": c.owned, "ghosts": max(slab_ghosts(silo, p)), "bytes_sent": c.halo_bytes,
                        "halo_messages_sent": c.halo_messages,
                        "allreduce_rounds": math.ceil(math.log2(p)) if p > 1 else 0,
                        "compute_s": c.compute_s, f"halo_s_{label}": c.halo_s, f"reduce_s_{label}": c.reduce_s,
                        f"efficiency_{label}": efficiency(silo, p, tgs, cost)})
        rows.append(row)
    return rows


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--out", default=str(HERE / "halo_results" / "halo_model.json"))
    ap.add_argument("--bytes-per-ghost", type=int, default=BYTES_PER_GHOST,
                    help="bytes a ghost costs per step (default 96: x, v, omega, radius, mass, id)")
    args = ap.parse_args()
    tgs = seconds_per_grain_step()
    costs = {k: load_message_cost(HERE / "halo_results" / f"pingpong_{k}.json") for k in ("shm", "tcp")}
    doc = {"model": "slab decomposition along z, docs/halo_model.md; a model, not a measurement",
           "bytes_per_ghost": args.bytes_per_ghost, "seconds_per_grain_step": tgs,
           "seconds_per_grain_step_from": "bench/peer_results/compare_flow60k_s12.json (hourglass, 1 worker, median)",
           "message_cost_from": {k: f"bench/halo_results/pingpong_{k}.json (one_way_min_s)" for k in costs},
           "systems": []}
    for silo in (PAPER, BIG):
        rows = table(silo, tgs, costs, args.bytes_per_ghost)
        doc["systems"].append({"name": silo.name, "grains": silo.grains, "silo_radius_m": silo.silo_radius,
                               "grain_radius_m": silo.grain_radius, "skin_m": silo.skin, "packing": silo.packing,
                               "column_height_m": column_height(silo), "ghost_thickness_m": ghost_thickness(silo),
                               "ghosts_per_face": ghosts_per_face(number_density(silo), silo.silo_radius,
                                                                  ghost_thickness(silo)),
                               "max_ranks": max_ranks(silo), "rows": rows})
        print(f"\n{silo.name}: column {column_height(silo):.2f} m, ghost layer {ghost_thickness(silo) * 1e3:.2f} mm, "
              f"{doc['systems'][-1]['ghosts_per_face']:.0f} ghosts per face, at most {max_ranks(silo)} ranks")
        print("| ranks | owned | ghosts received | bytes sent | halo messages sent + allreduce rounds | compute us "
              "| halo + allreduce us, shm / tcp | efficiency shm | efficiency tcp |")
        print("|---|---|---|---|---|---|---|---|---|")
        for r in rows:
            print(f"| {r['ranks']} | {r['owned']:.0f} | {r['ghosts']:.0f} | {r['bytes_sent'] / 1e3:.0f} kB | "
                  f"{r['halo_messages_sent']} + {r['allreduce_rounds']} | {r['compute_s'] * 1e6:.0f} | "
                  f"{(r['halo_s_shm'] + r['reduce_s_shm']) * 1e6:.1f} / {(r['halo_s_tcp'] + r['reduce_s_tcp']) * 1e6:.1f} | "
                  f"{r['efficiency_shm']:.2f} | {r['efficiency_tcp']:.2f} |")
    Path(args.out).write_text(json.dumps(doc, indent=1) + "\n")
    print(f"\nwrote {os.path.relpath(args.out, HERE.parent)}")


if __name__ == "__main__":
    main()
