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

Each larger size's process also searches the first size's grid before, between and after its
own searches (`--pair-each`, 5 each time) and prints the ratio of the two medians: both sizes
then run in the same minutes, which on a shared VM matters more than anything in the search
(the small grid's speed flips between two levels for seconds at a time).

Then (`--reuse-rounds`, 3) it times both sizes again, interleaved, each with a fresh field as
a plain call makes and into a reused `out=` array, and apart from them the first touch of a
fresh float64 array of each size, right after the searches and after 3 s idle: a fresh field's
pages are new memory, which on a VM that hands freed memory back to its host costs about 4 us
per 4 KiB page (seconds at 8192^2). The out= line is the search's own throughput ratio; the
difference to the fresh line is the first touch.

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


def hills(n: int, res: float):
    import roughplan

    side = (n - 1) * res
    return roughplan.Terrain.synthetic("hills", size=(side, side), resolution=res, seed=1,
                                       interpolation="bicubic")


def search_s(terrain, res: float, out=None) -> tuple[float, float, int]:
    """One full cost-to-come search from the corner: wall and CPU seconds (the process's, so
    the search's worker thread is counted) and the reached nodes; into `out` if given."""
    import numpy as np

    import roughplan

    ox, oy = terrain.origin
    c0, t0 = time.process_time(), time.perf_counter()
    field = roughplan.cost_to_come(terrain, (ox + res, oy + res), metric=roughplan.Distance(), out=out)
    wall, cpu = time.perf_counter() - t0, time.process_time() - c0
    reached = int(np.isfinite(field).sum())
    return wall, cpu, reached


def usage() -> tuple[float, float, float, int]:
    """Wall, user and system seconds and minor page faults so far (all threads)."""
    import resource

    r = resource.getrusage(resource.RUSAGE_SELF)
    return time.perf_counter(), r.ru_utime, r.ru_stime, r.ru_minflt


def since(u0: tuple[float, float, float, int]) -> dict:
    u1 = usage()
    return {"wall": u1[0] - u0[0], "user": u1[1] - u0[1], "sys": u1[2] - u0[2], "minflt": u1[3] - u0[3]}


def touch(n: int) -> dict:
    """The first touch of fresh memory as a fresh cost-to-come field pays it: a new (n, n)
    float64 array filled with infinity (what the search does first), then freed."""
    import numpy as np

    u0 = usage()
    a = np.full((n, n), np.inf)
    got = since(u0)
    del a
    return got


def fresh_vs_out(terrain, small, n: int, pair: int, res: float, rounds: int, reached: int) -> dict:
    """Both sizes' searches interleaved in one process, each with a fresh field (as a plain
    call) and into a reused `out=` array (touched once before), and the first touch of a
    fresh array of each size measured apart, right after the searches and after an idle
    pause (on a VM whose freed memory goes back to its host, the pause is what makes fresh
    memory cost; docs/benchmarks.md, "Big maps")."""
    import numpy as np

    # Touched here (np.zeros would leave the pages to the first search to fault in).
    outs = {pair: np.full((pair, pair), np.inf), n: np.full((n, n), np.inf)}
    runs: dict = {f"{k}_{m}": [] for k in ("small", "big") for m in ("fresh", "out")}
    touches: dict = {f"{k}_{w}": [] for k in ("small", "big") for w in ("hot", "idle")}
    for i in range(rounds):
        # Alternate which kind goes first, so that neither always follows the other.
        modes = ("fresh", "out") if i % 2 == 0 else ("out", "fresh")
        for key, t, side in (("small", small, pair), ("big", terrain, n)):
            for mode in modes:
                u0 = usage()
                _, _, got = search_s(t, res, outs[side] if mode == "out" else None)
                d = since(u0)
                d["cpu"] = d["user"] + d["sys"]
                runs[f"{key}_{mode}"].append(d)
                if key == "big":
                    assert got == reached, (got, reached)
        touches["small_hot"].append(touch(pair))
        touches["big_hot"].append(touch(n))
        time.sleep(3.0)
        touches["big_idle"].append(touch(n))
        time.sleep(3.0)
        touches["small_idle"].append(touch(pair))
    med = lambda v: sorted(v)[len(v) // 2]  # noqa: E731
    rates = {}
    for k, nodes in (("small", pair * pair), ("big", reached)):
        for m in ("fresh", "out"):
            for clock in ("wall", "cpu"):
                rates[f"{k}_{m}_{clock}"] = nodes / med([d[clock] for d in runs[f"{k}_{m}"]])
    return {"reuse_rounds": rounds, "reuse_runs": runs, "reuse_touch": touches, "reuse_rates": rates}


def child(n: int, res: float, repeats: int = 1, pair: int = 0, pair_each: int = 5, reuse: int = 0) -> dict:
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
    paired = {}
    if pair:
        # The smaller grid's searches interleaved with this one's, in this process: both
        # sizes then see the same minutes of the machine (on a shared VM the smaller grid's
        # speed flips between two levels for seconds at a time; docs/benchmarks.md, "Big maps").
        small = hills(pair, res)
        small_walls, small_cpus, big_walls, big_cpus = [], [], [], []
        for i in range(repeats + 1):
            for _ in range(pair_each):
                w, c, _ = search_s(small, res)
                small_walls.append(w)
                small_cpus.append(c)
            if i < repeats:
                w, c, got = search_s(terrain, res)
                assert got == reached
                big_walls.append(w)
                big_cpus.append(c)
        med = lambda v: sorted(v)[len(v) // 2]  # noqa: E731
        paired = {
            "pair_n": pair, "pair_small_wall_s": small_walls, "pair_small_cpu_s": small_cpus,
            "pair_big_wall_s": big_walls, "pair_big_cpu_s": big_cpus,
            "pair_ratio_wall": (reached / med(big_walls)) / (pair * pair / med(small_walls)),
            "pair_ratio_cpu": (reached / med(big_cpus)) / (pair * pair / med(small_cpus)),
        }
        if reuse:
            paired.update(fresh_vs_out(terrain, small, n, pair, res, reuse, reached))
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
        **paired,
    }


def joined(rows: list, key: str, fmt: str) -> str:
    return ", ".join(format(d[key], fmt) for d in rows)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--sizes", type=int, nargs="+", default=[1024, 4096, 8192], help="grid sides in nodes")
    ap.add_argument("--res", type=float, default=0.1, help="node spacing in metres (default 0.1)")
    ap.add_argument("--repeats", type=int, default=3,
                    help="cost-to-come searches per size; throughput is their median (default 3)")
    ap.add_argument("--pair-each", type=int, default=5,
                    help="in each larger size's process, searches of the first size before, between "
                         "and after its own cost-to-come searches (default 5; 0: none)")
    ap.add_argument("--reuse-rounds", type=int, default=3,
                    help="in each larger size's process, rounds of fresh-array and out= searches of "
                         "both sizes, interleaved, and of first touches of fresh arrays (default 3; 0: none)")
    ap.add_argument("--child", type=int, help=argparse.SUPPRESS)
    ap.add_argument("--pair", type=int, default=0, help=argparse.SUPPRESS)
    args = ap.parse_args()
    if args.repeats < 1:
        ap.error(f"--repeats must be >= 1, got {args.repeats}")
    if args.child:
        print(json.dumps(child(args.child, args.res, args.repeats, args.pair, args.pair_each, args.reuse_rounds)))
        return
    if args.pair_each < 0:
        ap.error(f"--pair-each must be >= 0, got {args.pair_each}")
    if args.reuse_rounds < 0:
        ap.error(f"--reuse-rounds must be >= 0, got {args.reuse_rounds}")
    print(f"# {platform.processor() or platform.machine()}, {os.cpu_count()} cores, load {os.getloadavg()}")
    rows = []
    for i, n in enumerate(args.sizes):
        pair = args.sizes[0] if i > 0 and args.pair_each > 0 else 0
        out = subprocess.run([sys.executable, __file__, "--child", str(n), "--res", str(args.res),
                              "--repeats", str(args.repeats), "--pair", str(pair),
                              "--pair-each", str(args.pair_each), "--reuse-rounds", str(args.reuse_rounds)],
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
        if "pair_n" in row:
            sw, sc = row["pair_small_wall_s"], row["pair_small_cpu_s"]
            print(f"  interleaved in one process ({len(sw)} searches at {row['pair_n']}^2 around "
                  f"{len(row['pair_big_wall_s'])} at {row['n']}^2): {100 * row['pair_ratio_wall']:.0f}% in wall time, "
                  f"{100 * row['pair_ratio_cpu']:.0f}% in CPU time; {row['pair_n']}^2 searches "
                  f"{min(sw):.3f}-{max(sw):.3f} s wall, {min(sc):.3f}-{max(sc):.3f} s CPU; {row['n']}^2 "
                  f"{', '.join(f'{t:.2f}' for t in row['pair_big_wall_s'])} s wall", flush=True)
        if "reuse_rates" in row:
            r, runs, touches = row["reuse_rates"], row["reuse_runs"], row["reuse_touch"]
            s_n, b_n = row["pair_n"], row["n"]
            print(f"  fresh field vs out= (reused array), interleaved in one process, {row['reuse_rounds']} "
                  f"rounds, M nodes/s wall (CPU):", flush=True)
            for m in ("fresh", "out"):
                sw, bw = r[f"small_{m}_wall"], r[f"big_{m}_wall"]
                sc, bc = r[f"small_{m}_cpu"], r[f"big_{m}_cpu"]
                big = runs[f"big_{m}"]
                print(f"    {m:>5}: {s_n}^2 {sw / 1e6:.2f} ({sc / 1e6:.2f}), {b_n}^2 {bw / 1e6:.2f} ({bc / 1e6:.2f}): "
                      f"{100 * bw / sw:.0f}% in wall time, {100 * bc / sc:.0f}% in CPU time; {b_n}^2 searches "
                      f"{joined(big, 'wall', '.2f')} s wall, {joined(big, 'sys', '.2f')} s system, "
                      f"{joined(big, 'minflt', 'd')} minor faults", flush=True)
            for side, key in ((s_n, "small"), (b_n, "big")):
                for when, what in (("hot", "right after the searches"), ("idle", "after 3 s idle")):
                    t = touches[f"{key}_{when}"]
                    print(f"    first touch of a fresh {side}^2 float64 array, {what}: "
                          f"{joined(t, 'wall', '.3f')} s wall ({joined(t, 'sys', '.3f')} s system, "
                          f"{joined(t, 'minflt', 'd')} minor faults)", flush=True)
    print(f"# load after: {os.getloadavg()}")


if __name__ == "__main__":
    main()
