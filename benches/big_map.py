"""Big maps: memory per node and Dijkstra's throughput from 1024^2 to 8192^2 nodes (and 10^8).

For each grid side N (a fresh process each, so that resident memory is the size's own): a
synthetic Hills terrain of N x N nodes at 0.1 m (the grid and its bicubic heightfield), then A*
corner to corner and Dijkstra's full cost-to-come field from a corner, both under the distance
metric. Memory is read from /proc/self/status: the resident set after building the terrain
(VmRSS, minus the interpreter's before), and the peak (VmHWM, reset through
/proc/self/clear_refs before each search) while each search runs. The cost-to-come call hands
the search's own float64 cost array to Python as its field (no copy), so its 8 bytes per node
are both search state and the answer. The terrain's bytes are also broken down as the terrain
itself counts them (`Terrain.memory`: heights, derivatives, known-cell bits, slope bounds), and
the search state is the peak above the terrain's resident set. Throughput is reached nodes per
second of the search, the median of `--repeats` searches from the same corner (each on fresh
arrays, as every call is; the first one's peak memory is the one reported): a single 0.1 s
search at 1024^2 moves by a quarter from run to run on this kind of machine.

    python3 benches/big_map.py [--sizes 1024 4096 8192] [--res 0.1] [--repeats 3]
    python3 benches/big_map.py --sizes 10000     # 10^8 nodes: about 5 GB at about 50 bytes per node

Linux only (reads /proc). Run on an otherwise idle machine; quote `uptime` with the figures.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import subprocess
import sys
import time


def status_kib(field: str) -> int:
    with open("/proc/self/status") as f:
        for line in f:
            if line.startswith(field + ":"):
                return int(line.split()[1])
    raise RuntimeError(f"{field} not in /proc/self/status")


def reset_peak() -> None:
    with open("/proc/self/clear_refs", "w") as f:
        f.write("5")


def child(n: int, res: float, repeats: int = 1) -> dict:
    import numpy as np

    import roughplan

    base = status_kib("VmRSS")
    t0 = time.perf_counter()
    side = (n - 1) * res
    terrain = roughplan.Terrain.synthetic("hills", size=(side, side), resolution=res, seed=1,
                                          interpolation="bicubic")
    build_s = time.perf_counter() - t0
    assert terrain.shape == (n, n), terrain.shape
    # A first query builds the heightfield's lazy parts (slope bounds are built per tile on demand).
    terrain.height([0.5 * side, 0.5 * side])
    terrain_kib = status_kib("VmRSS") - base
    build_peak_kib = status_kib("VmHWM") - base
    nodes = n * n
    # The terrain's own account of its arrays, part by part (no slope limit here, so no bounds).
    parts = {k: v / nodes for k, v in terrain.memory.items()}
    ox, oy = terrain.origin
    start, goal = (ox + res, oy + res), (ox + side - res, oy + side - res)
    metric = roughplan.Distance()

    reset_peak()
    t0 = time.perf_counter()
    a = roughplan.astar(terrain, start, goal, metric=metric)
    astar_s = time.perf_counter() - t0
    astar_peak_kib = status_kib("VmHWM") - base
    assert a.found

    reset_peak()
    t0 = time.perf_counter()
    field = roughplan.cost_to_come(terrain, start, metric=metric)
    ctc_s = time.perf_counter() - t0
    ctc_peak_kib = status_kib("VmHWM") - base
    reached = int(np.isfinite(field).sum())
    del field
    times = [ctc_s]
    for _ in range(repeats - 1):
        t0 = time.perf_counter()
        again = roughplan.cost_to_come(terrain, start, metric=metric)
        times.append(time.perf_counter() - t0)
        del again
    ctc_s = sorted(times)[len(times) // 2]
    return {
        "n": n, "nodes": nodes, "res_m": res,
        "build_s": build_s, "terrain_bytes_per_node": terrain_kib * 1024 / nodes,
        "terrain_parts_bytes_per_node": parts,
        "astar_search_bytes_per_node": (astar_peak_kib - terrain_kib) * 1024 / nodes,
        "cost_to_come_search_bytes_per_node": (ctc_peak_kib - terrain_kib) * 1024 / nodes,
        "build_peak_bytes_per_node": build_peak_kib * 1024 / nodes,
        "astar_s": astar_s, "astar_expanded": a.nodes_expanded,
        "astar_peak_bytes_per_node": astar_peak_kib * 1024 / nodes,
        "cost_to_come_s": ctc_s, "cost_to_come_all_s": times, "reached": reached,
        "cost_to_come_nodes_per_s": reached / ctc_s,
        "cost_to_come_peak_bytes_per_node": ctc_peak_kib * 1024 / nodes,
    }


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--sizes", type=int, nargs="+", default=[1024, 4096, 8192], help="grid sides in nodes")
    ap.add_argument("--res", type=float, default=0.1, help="node spacing in metres (default 0.1)")
    ap.add_argument("--repeats", type=int, default=3,
                    help="cost-to-come searches per size; throughput is their median (default 3)")
    ap.add_argument("--child", type=int, help=argparse.SUPPRESS)
    args = ap.parse_args()
    if args.repeats < 1:
        ap.error(f"--repeats must be >= 1, got {args.repeats}")
    if args.child:
        print(json.dumps(child(args.child, args.res, args.repeats)))
        return
    print(f"# {platform.processor() or platform.machine()}, {os.cpu_count()} cores, load {os.getloadavg()}")
    rows = []
    for n in args.sizes:
        out = subprocess.run([sys.executable, __file__, "--child", str(n), "--res", str(args.res),
                              "--repeats", str(args.repeats)],
                             capture_output=True, text=True, check=True)
        row = json.loads(out.stdout.strip().splitlines()[-1])
        rows.append(row)
        print(f"{n:>6}^2 = {row['nodes']:>11,} nodes: terrain {row['terrain_bytes_per_node']:.1f} B/node "
              f"(build peak {row['build_peak_bytes_per_node']:.1f}), A* peak {row['astar_peak_bytes_per_node']:.1f} "
              f"B/node in {row['astar_s']:.2f} s, cost-to-come peak {row['cost_to_come_peak_bytes_per_node']:.1f} "
              f"B/node (its returned field included) in {row['cost_to_come_s']:.2f} s = {row['cost_to_come_nodes_per_s'] / 1e6:.2f} M nodes/s"
              f" (median of {len(row['cost_to_come_all_s'])}: {', '.join(f'{t:.3f}' for t in row['cost_to_come_all_s'])} s)",
              flush=True)
        p = row["terrain_parts_bytes_per_node"]
        print(f"        breakdown, B/node: heights {p['heights']:.2f} + derivatives {p['derivatives']:.2f} + known cells "
              f"{p['known_cells']:.3f} + slope bounds {p['slope_bounds']:.2f} = {p['total']:.2f} held by the terrain "
              f"(resident {row['terrain_bytes_per_node']:.2f}); search state above the terrain: A* "
              f"{row['astar_search_bytes_per_node']:.2f}, cost-to-come {row['cost_to_come_search_bytes_per_node']:.2f} "
              f"(8 of them the f64 field returned)", flush=True)
    base = rows[0]["cost_to_come_nodes_per_s"]
    for row in rows[1:]:
        print(f"cost-to-come throughput at {row['n']}^2: {100 * row['cost_to_come_nodes_per_s'] / base:.0f}% "
              f"of {rows[0]['n']}^2")
    print(f"# load after: {os.getloadavg()}")


if __name__ == "__main__":
    main()
