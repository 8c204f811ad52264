#!/usr/bin/python3
"""Ping-pong between two MPI ranks: the one-way time of a message against its size, and the
latency and bandwidth fitted to it (t = alpha + bytes / beta). The halo model's per-message costs.

    mpirun --allow-run-as-root -np 2 [--mca btl self,tcp] /usr/bin/python3 bench/halo_pingpong.py OUT.json

Each size: 200 short batches of round trips (about 0.2 ms each on an idle link, so that some fall
between the time slices of other processes), one-way time = batch time / (2 x round trips); the
minimum batch (the transport when both ranks ran) and the median (what the loaded machine gave)
are kept.
"""
import json
import sys
import time

import numpy as np
from mpi4py import MPI

SIZES = [8, 64, 512, 4096, 32768, 262144, 1048576, 4194304]


def one_way_times(comm, size, batches, trips):
    buf = np.zeros(max(size, 1), dtype=np.uint8)
    rank = comm.Get_rank()
    out = []
    for b in range(batches + 1):  # the first batch warms up the connection
        comm.Barrier()
        t0 = time.perf_counter()
        for _ in range(trips):
            if rank == 0:
                comm.Send([buf, size, MPI.BYTE], dest=1, tag=1)
                comm.Recv([buf, size, MPI.BYTE], source=1, tag=2)
            else:
                comm.Recv([buf, size, MPI.BYTE], source=0, tag=1)
                comm.Send([buf, size, MPI.BYTE], dest=0, tag=2)
        if b > 0:
            out.append((time.perf_counter() - t0) / (2 * trips))
    return out


def fit(sizes, times):
    """Least squares of t = alpha + m / beta, weighted by 1/t (each size counts in relative terms)."""
    m, t = np.asarray(sizes, float), np.asarray(times, float)
    w = 1.0 / t
    a = np.vstack([w, w * m]).T
    alpha, inv_beta = np.linalg.lstsq(a, w * t, rcond=None)[0]
    return float(alpha), float(1.0 / inv_beta)


def main():
    comm = MPI.COMM_WORLD
    if comm.Get_size() != 2:
        raise SystemExit("run on exactly 2 ranks")
    rows = []
    for size in SIZES:
        trips = max(2, int(2e-4 / (1e-6 + size / 8e9) / 2))
        t = one_way_times(comm, size, batches=200, trips=trips)
        rows.append({"bytes": size, "round_trips_per_batch": trips, "one_way_min_s": min(t),
                     "one_way_median_s": float(np.median(t))})
    if comm.Get_rank() == 0:
        sizes = [r["bytes"] for r in rows]
        a_min, b_min = fit(sizes, [r["one_way_min_s"] for r in rows])
        a_med, b_med = fit(sizes, [r["one_way_median_s"] for r in rows])
        doc = {"what": "MPI ping-pong between 2 ranks on one machine (bench/halo_pingpong.py)",
               "mpi": MPI.Get_library_version().splitlines()[0], "vendor": list(MPI.get_vendor()),
               "utc": time.strftime("%Y-%m-%d %H:%M:%S", time.gmtime()),
               "load_average": list(__import__("os").getloadavg()), "rows": rows,
               "fit_min": {"latency_s": a_min, "bandwidth_B_per_s": b_min},
               "fit_median": {"latency_s": a_med, "bandwidth_B_per_s": b_med}}
        with open(sys.argv[1], "w") as f:
            json.dump(doc, f, indent=1)
        for r in rows:
            print(f"{r['bytes']:>8} B  one-way min {r['one_way_min_s'] * 1e6:9.2f} us  median {r['one_way_median_s'] * 1e6:9.2f} us")
        print(f"fit (min):    latency {a_min * 1e6:.2f} us, bandwidth {b_min / 1e9:.2f} GB/s")
        print(f"fit (median): latency {a_med * 1e6:.2f} us, bandwidth {b_med / 1e9:.2f} GB/s")


if __name__ == "__main__":
    main()
