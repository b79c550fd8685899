"""Throughput and per-job overhead of the bench engines, side by side in one run.

256 jobs of 10k-iteration RRT* on the Hills problem of the criterion bench (40 x 40 m at
0.25 m, seed 7, slope limit 25 degrees, corner to corner), each job a different seed, stored
in a fresh SQLite database per run, on:

- the in-process engine with 1 and 2 threads;
- a Dask LocalCluster of 1 and 2 worker processes (one thread each; `bench.local_cluster`, what
  `--dask local:N` starts), started before the clock (a cluster's start-up is paid once per
  sweep, not per job).

The engines run interleaved, round after round, in an order that flips every round (the runs
of each comparison next to each other), so a busy or drifting machine slows them alike; the
table gives the median of the rounds, and each ratio is also given as the median of the
rounds' paired ratios. "In a job": the mean time an RRT* job takes inside its
worker (thread or process), so that a slower engine shows whether its jobs ran slower or it
lost time between them. Per-job overhead: 256 trivial jobs (Dijkstra on a 4 x 4 m flat
square), wall time per job times workers minus the mean time a job takes in the worker.

    python benches/bench_engines.py [--jobs 256] [--iterations 10000] [--rounds 6]
"""

from __future__ import annotations

import argparse
import os
import platform
import statistics
import sys
import tempfile
import time

from roughplan import bench

HILLS = """
name = "engines"
runs = {jobs}
metrics = ["distance"]
[limits]
max_slope = 25.0
[[terrains]]
name = "hills"
synthetic = "hills"
size = [40.0, 40.0]
resolution = 0.25
seed = 7
[queries]
pairs = [[[-17.0, -17.0], [17.0, 17.0]]]
[[planners]]
type = "rrt_star"
iterations = {iterations}
"""

TINY = """
name = "tiny"
runs = {jobs}
metrics = ["distance"]
[[terrains]]
name = "flat"
synthetic = "flat"
size = [4.0, 4.0]
resolution = 0.5
[queries]
pairs = [[[0.5, 0.5], [3.5, 3.5]]]
[[planners]]
type = "dijkstra"
"""


def timed(spec: bench.Spec, **engine) -> tuple:
    with tempfile.TemporaryDirectory() as d:
        t0 = time.perf_counter()
        recs = bench.run(spec, d, progress=False, logs=False, **engine)
        wall = time.perf_counter() - t0
    assert len(recs) == len(bench.expand(spec)) and all(r["job_key"] for r in recs)
    return wall, recs


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--jobs", type=int, default=256)
    ap.add_argument("--iterations", type=int, default=10_000)
    ap.add_argument("--rounds", type=int, default=6)
    args = ap.parse_args()

    from distributed import Client

    load_before = os.getloadavg()[0]
    hills = bench.parse_spec(HILLS.format(jobs=args.jobs, iterations=args.iterations))
    tiny = bench.parse_spec(TINY.format(jobs=args.jobs))
    # The clusters `dask="local:N"` starts (single-thread workers, Dask's profiler off).
    clusters = {n: bench.local_cluster(n) for n in (1, 2)}
    clients = {n: Client(c) for n, c in clusters.items()}
    engines = {
        "in-process, 1 thread": ({"threads": 1}, 1),
        "in-process, 2 threads": ({"threads": 2}, 2),
        "Dask LocalCluster, 1 worker": ({"dask": clients[1]}, 1),
        "Dask LocalCluster, 2 workers": ({"dask": clients[2]}, 2),
    }
    # Warm up: each worker builds the terrains once (what a long sweep pays once).
    for kw, _ in engines.values():
        timed(bench.parse_spec(HILLS.format(jobs=2, iterations=10)), **kw)
        timed(bench.parse_spec(TINY.format(jobs=2)), **kw)

    walls = {k: [] for k in engines}
    in_job = {k: [] for k in engines}
    overhead = {k: [] for k in engines}
    reference = None
    # The two comparisons (Dask 2 workers against 1, and against the in-process engine on 2
    # threads) are each made of runs next to each other, in an order that flips every round
    # (A B C D, then D C B A), so that a machine that drifts slows both sides of a ratio alike.
    order = ["in-process, 1 thread", "Dask LocalCluster, 1 worker", "Dask LocalCluster, 2 workers",
             "in-process, 2 threads"]
    for rnd in range(args.rounds):
        for name in (order if rnd % 2 == 0 else order[::-1]):
            kw, _ = engines[name]
            wall, recs = timed(hills, **kw)
            walls[name].append(wall)
            in_job[name].append(statistics.mean(r["wall_time"] for r in recs))
            costs = [(r["job_key"], r["cost"], r["path"].tobytes()) for r in recs]
            if reference is None:
                reference = costs
            assert costs == reference, f"{name}: results differ from the first engine's"
            print(f"round {rnd + 1} {name}: {wall:.2f} s for {len(recs)} jobs", file=sys.stderr, flush=True)
    # Per-job overhead, apart from the rounds so that it does not separate the pairs above.
    for rnd in range(max(1, min(args.rounds, 3))):
        for name, (kw, workers) in engines.items():
            twall, trecs = timed(tiny, **kw)
            inside = statistics.mean(r["wall_time"] for r in trecs)
            overhead[name].append(twall * workers / len(trecs) - inside)
    for c in clients.values():
        c.close()
    for c in clusters.values():
        c.close()

    med = {k: statistics.median(v) for k, v in walls.items()}
    thr = {k: args.jobs / v for k, v in med.items()}
    print(f"\n{args.jobs} jobs of {args.iterations}-iteration RRT* on Hills; median of {args.rounds} interleaved "
          f"rounds; {platform.machine()}, {os.cpu_count()} cores, Python {platform.python_version()}; "
          f"load average (1 min) before: {load_before:.1f}, after: {os.getloadavg()[0]:.1f}\n")
    print("| engine | wall (s) | jobs/s | in a job (ms) | per-job overhead (ms) |")
    print("|---|---:|---:|---:|---:|")
    for k in engines:
        print(f"| {k} | {med[k]:.2f} | {thr[k]:.1f} | {1000 * statistics.median(in_job[k]):.1f} "
              f"| {1000 * statistics.median(overhead[k]):.2f} |")
    d1, d2 = thr["Dask LocalCluster, 1 worker"], thr["Dask LocalCluster, 2 workers"]
    t2 = thr["in-process, 2 threads"]
    # Paired: the ratio of the two runs next to each other in each round.
    scale = [a / b for a, b in zip(walls["Dask LocalCluster, 1 worker"], walls["Dask LocalCluster, 2 workers"])]
    versus = [a / b for a, b in zip(walls["in-process, 2 threads"], walls["Dask LocalCluster, 2 workers"])]
    print(f"\nDask 2 workers / 1 worker: {d2 / d1:.2f}x on the medians, {statistics.median(scale):.2f}x the "
          f"median of the rounds' ratios (target >= 1.7); per round: " + ", ".join(f"{r:.2f}" for r in scale))
    print(f"Dask 2 workers / in-process 2 threads: {d2 / t2:.2f} on the medians, {statistics.median(versus):.2f} "
          f"the median of the rounds' ratios (target within 10 %: >= 0.90); per round: "
          + ", ".join(f"{r:.2f}" for r in versus))
    print(f"in-process 2 threads / 1 thread: {t2 / thr['in-process, 1 thread']:.2f}x")
    print("results identical (costs and paths, bit for bit) across all engines and rounds: yes")
    return 0


if __name__ == "__main__":
    sys.exit(main())
