"""Soak test: many random queries, mixed planners and metrics, from several Python threads on
one terrain. Checks that every result equals the serial run's (bit for bit: cost and path) and
that resident memory stays flat after a warm-up.

    python3 benches/soak.py                       # 10,000 queries, 4 threads
    python3 benches/soak.py --queries 2000 --threads 2

Prints one line per phase and a summary; exits 1 when a result differs or memory grows by
more than --rss-tolerance (default 5 %) after the warm-up (the first 20 % of the threaded
queries). python/tests/test_soak.py runs a short version.
"""

import argparse
import concurrent.futures
import hashlib
import os
import random
import sys
import time
from typing import Any, Dict, List, Sequence, Tuple

import numpy as np

import roughplan as rp

PLANNERS = ("dijkstra", "astar", "rrt_star", "cost_to_come")
METRICS = ("distance", "height", "slope", "combined", "energy")

Query = Tuple[str, str, Tuple[float, float], Tuple[float, float], int, bool]


def rss_bytes() -> int:
    """Resident set size of this process (Linux /proc)."""
    with open("/proc/self/statm") as f:
        return int(f.read().split()[1]) * os.sysconf("SC_PAGE_SIZE")


def terrain() -> rp.Terrain:
    return rp.Terrain.synthetic("hills", size=(24.0, 24.0), resolution=0.4, seed=7)


def make_queries(n: int, seed: int, t: rp.Terrain) -> List[Query]:
    """n random queries: planner, metric, start, goal, RRT* seed, and whether under a slope limit."""
    rng = random.Random(seed)
    min_x, max_x, min_y, max_y = t.bounds
    out: List[Query] = []
    for _ in range(n):
        planner = rng.choices(PLANNERS, weights=(4, 4, 3, 1))[0]
        metric = rng.choice(METRICS)
        start = (rng.uniform(min_x + 1, max_x - 1), rng.uniform(min_y + 1, max_y - 1))
        goal = (rng.uniform(min_x + 1, max_x - 1), rng.uniform(min_y + 1, max_y - 1))
        out.append((planner, metric, start, goal, rng.randrange(2**32), rng.random() < 0.3))
    return out


def run_query(t: rp.Terrain, q: Query) -> str:
    """A digest of the query's result (found, cost, path or field bytes), or of its error."""
    planner, metric, start, goal, seed, limited = q
    limits = rp.Limits(max_slope=30.0) if limited else None
    h = hashlib.sha256()
    try:
        if planner == "cost_to_come":
            h.update(np.ascontiguousarray(rp.cost_to_come(t, start, metric=metric, limits=limits)).tobytes())
        else:
            if planner == "rrt_star":
                r = rp.rrt_star(t, start, goal, metric=metric, limits=limits, iterations=150, seed=seed)
            else:
                r = getattr(rp, planner)(t, start, goal, metric=metric, limits=limits)
            h.update(repr((r.found, r.cost)).encode())
            h.update(np.ascontiguousarray(r.path).tobytes())
    except ValueError as e:  # an endpoint beyond the slope limit, say: the same error each time
        h.update(f"ValueError: {e}".encode())
    return h.hexdigest()


def soak(queries: int = 10_000, threads: int = 4, seed: int = 0, samples: int = 20,
         log: Any = None) -> Dict[str, Any]:
    """Runs the queries serially, then from `threads` threads; returns the counts, the
    mismatches and the RSS samples of the threaded phase."""
    t = terrain()
    qs = make_queries(queries, seed, t)
    t0 = time.perf_counter()
    serial = [run_query(t, q) for q in qs]
    serial_s = time.perf_counter() - t0
    if log:
        print(f"serial: {queries} queries in {serial_s:.1f} s", file=log, flush=True)

    rss: List[Tuple[int, int]] = []
    chunk = max(1, queries // samples)
    threaded: List[str] = [""] * queries
    t0 = time.perf_counter()
    with concurrent.futures.ThreadPoolExecutor(max_workers=threads) as pool:
        for start in range(0, queries, chunk):
            idx = range(start, min(start + chunk, queries))
            for i, digest in zip(idx, pool.map(lambda i: run_query(t, qs[i]), idx)):
                threaded[i] = digest
            rss.append((idx[-1] + 1, rss_bytes()))
    threaded_s = time.perf_counter() - t0
    mismatches = [i for i, (a, b) in enumerate(zip(serial, threaded)) if a != b]
    warm = max(1, len(rss) // 5)
    base = rss[warm - 1][1]
    peak = max(r for _, r in rss[warm - 1:])
    if log:
        print(f"{threads} threads: {queries} queries in {threaded_s:.1f} s; {len(mismatches)} results differ "
              f"from the serial run", file=log, flush=True)
    return {
        "queries": queries,
        "threads": threads,
        "serial_s": serial_s,
        "threaded_s": threaded_s,
        "mismatches": mismatches,
        "rss": rss,
        "rss_after_warmup": base,
        "rss_peak_after_warmup": peak,
        "rss_growth": peak / base - 1.0,
        "planners": {p: sum(q[0] == p for q in qs) for p in PLANNERS},
    }


def main(argv: Sequence[str] = ()) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--queries", type=int, default=10_000)
    ap.add_argument("--threads", type=int, default=4)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--rss-tolerance", type=float, default=0.05)
    args = ap.parse_args(list(argv))
    r = soak(args.queries, args.threads, args.seed, log=sys.stdout)
    mb = 1 / 2**20
    print("queries per planner: " + ", ".join(f"{k} {v}" for k, v in r["planners"].items()))
    print("RSS (MiB) after each 5 %: " + " ".join(f"{b * mb:.1f}" for _, b in r["rss"]))
    print(f"RSS after warm-up {r['rss_after_warmup'] * mb:.1f} MiB, peak after it "
          f"{r['rss_peak_after_warmup'] * mb:.1f} MiB: growth {100 * r['rss_growth']:+.2f} % "
          f"(tolerance {100 * args.rss_tolerance:.0f} %)")
    ok = not r["mismatches"] and r["rss_growth"] <= args.rss_tolerance
    print("OK" if ok else f"FAILED: {len(r['mismatches'])} mismatches, growth {100 * r['rss_growth']:.2f} %")
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
