"""Planning with the robot's limits against planning without them, side by side in one process.

Dijkstra corner to corner (1 m inside the corners: the robot cannot stand on them) on a
1024 x 1024 Hills grid at 0.1 m, with the default robot's limits and with none, on a fresh
terrain each run (so the lazily built per-node poses and certificates are paid each time); RRT*
10k iterations on the 40 m Hills at 0.25 m of the criterion bench with the 25 degree slope limit
and with the robot's limits added (seeds 0-2, their median per round). Medians over the rounds.

    python3 benches/robot_speed.py [--rounds 3]
"""

from __future__ import annotations

import argparse
import os
import statistics
import time

import roughplan as rp


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--rounds", type=int, default=3)
    args = ap.parse_args()
    print(f"load average {os.getloadavg()}")
    side = 102.3
    start, goal = (-side / 2 + 1, -side / 2 + 1), (side / 2 - 1, side / 2 - 1)
    rows: dict = {"Dijkstra, no limits": [], "Dijkstra, robot": [], "RRT* 10k, slope 25": [], "RRT* 10k, robot": []}
    for rnd in range(args.rounds):
        for name, lim in (("Dijkstra, no limits", rp.Limits()), ("Dijkstra, robot", rp.Limits(robot=rp.Robot()))):
            t = rp.Terrain.synthetic("hills", size=(side, side), resolution=0.1, seed=1)
            t0 = time.perf_counter()
            r = rp.dijkstra(t, start, goal, limits=lim)
            rows[name].append(time.perf_counter() - t0)
            print(f"round {rnd + 1} {name}: {rows[name][-1]:.3f} s, cost {r.cost:.3f}", flush=True)
        hills = rp.Terrain.synthetic("hills", size=(40.0, 40.0), resolution=0.25, seed=7)
        for name, lim in (("RRT* 10k, slope 25", rp.Limits(max_slope=25.0)),
                          ("RRT* 10k, robot", rp.Limits(max_slope=25.0, robot=rp.Robot()))):
            ts = []
            for seed in range(3):
                t0 = time.perf_counter()
                rp.rrt_star(hills, (-17.0, -17.0), (17.0, 17.0), limits=lim, iterations=10_000, seed=seed)
                ts.append(time.perf_counter() - t0)
            rows[name].append(statistics.median(ts))
            print(f"round {rnd + 1} {name}: {rows[name][-1] * 1000:.1f} ms", flush=True)
    m = {k: statistics.median(v) for k, v in rows.items()}
    print(f"Dijkstra robot / no limits: {m['Dijkstra, robot'] / m['Dijkstra, no limits']:.1f}x (target <= 3x); "
          f"RRT* robot / slope limit: {m['RRT* 10k, robot'] / m['RRT* 10k, slope 25']:.1f}x (target <= 3x)")
    print(f"load average after {os.getloadavg()}")


if __name__ == "__main__":
    main()
