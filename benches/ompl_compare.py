#!/usr/bin/env python3
"""RRT* side by side: OMPL's RRTstar (radius rewiring) against roughplan.rrt_star.

The problem is the usual flat 2-D benchmark: the unit square [0, 1]^2 without obstacles, path
length as the cost, start (0.1, 0.1), goal (0.9, 0.9) with a goal region of radius 0.05, steer
length (OMPL's "range") 0.05, goal bias 0.05, the same number of iterations for both planners.

OMPL is set up to run the same algorithm as roughplan:
  * ``setKNearest(False)``: radius rewiring, r = min(gamma (ln n / n)^(1/2), range);
  * ``setRewireFactor(1.0)`` (option ``--rewire-factor``): OMPL's gamma is rewire_factor times
    2 (1 + 1/d)^(1/d) (area / unit ball)^(1/d), the paper's (and roughplan's) default gamma;
  * no state validity checker (OMPL then treats every state as valid without a callback);
  * a path-length objective with cost threshold 0, so it never stops early;
  * an exact iteration count: a PlannerTerminationCondition that returns true once
    ``planner.numIterations()`` reaches N (it is a Python callback, evaluated once per
    iteration; its overhead is measured and subtracted from OMPL's time, in OMPL's favour).
    After each run the script checks ``numIterations()`` and the planner data's vertex count.

roughplan's time is the wall-clock time of the Python call (binding overhead included).

Needs ``pip install ompl`` (the PyPI wheel, 2.0.1 here; a benchmark-only dependency, never a
runtime one) and the roughplan Python package (``pip install .`` at the repository root).
This script installs nothing.

Usage: python benches/ompl_compare.py [--iterations 1000 10000] [--seeds 5] [--ompl-only]
"""

from __future__ import annotations

import argparse
import math
import statistics
import sys
import time

START = (0.1, 0.1)
GOAL = (0.9, 0.9)


def ompl_rrt_star(iterations: int, seed: int, steer: float, goal_radius: float, goal_bias: float, rewire_factor: float):
    """One OMPL RRTstar run; returns (seconds, cost, found, iterations done, tree vertices)."""
    from ompl import base as ob
    from ompl import geometric as og
    from ompl import util as ou

    ou.setLogLevel(ou.LOG_WARN)
    if not ompl_rrt_star.seeded:
        # OMPL seeds its generator once per process, before the first sampler is allocated: the
        # runs of one invocation differ and the whole table is reproducible.
        ou.RNG.setSeed(seed)
        ompl_rrt_star.seeded = True
    space = ob.RealVectorStateSpace(2)
    bounds = ob.RealVectorBounds(2)
    bounds.setLow(0.0)
    bounds.setHigh(1.0)
    space.setBounds(bounds)
    si = ob.SpaceInformation(space)
    si.setStateValidityChecker(ob.AllValidStateValidityChecker(si))
    si.setup()
    start = space.allocState()
    goal = space.allocState()
    start[0], start[1] = START
    goal[0], goal[1] = GOAL
    pdef = ob.ProblemDefinition(si)
    pdef.setStartAndGoalStates(start, goal, goal_radius)
    objective = ob.PathLengthOptimizationObjective(si)
    objective.setCostThreshold(ob.Cost(0.0))
    pdef.setOptimizationObjective(objective)
    planner = og.RRTstar(si)
    planner.setRange(steer)
    planner.setGoalBias(goal_bias)
    planner.setKNearest(False)
    planner.setRewireFactor(rewire_factor)
    planner.setProblemDefinition(pdef)
    planner.setup()

    def done() -> bool:
        return planner.numIterations() >= iterations

    ptc = ob.PlannerTerminationCondition(done)
    clock = time.perf_counter()
    planner.solve(ptc)
    seconds = time.perf_counter() - clock
    done_iterations = planner.numIterations()
    data = ob.PlannerData(si)
    planner.getPlannerData(data)
    found = pdef.hasExactSolution()
    cost = planner.bestCost().value() if found else math.inf
    if found:
        path = pdef.getSolutionPath()
        length = path.length() if hasattr(path, "length") else cost
        if abs(length - cost) > 1e-6 * cost:
            print(f"warning: OMPL best cost {cost} differs from its solution path length {length}", file=sys.stderr)
    return seconds, cost, found, done_iterations, data.numVertices()


ompl_rrt_star.seeded = False


def callback_overhead(iterations: int) -> float:
    """Seconds a Python loop takes to call the termination predicate `iterations` times: a
    lower bound of what the per-iteration callback costs OMPL."""

    class Counter:
        n = 0

        def numIterations(self) -> int:  # noqa: N802 (mirrors OMPL's name)
            return self.n

    planner = Counter()

    def done() -> bool:
        return planner.numIterations() >= iterations

    clock = time.perf_counter()
    for _ in range(iterations):
        done()
    return time.perf_counter() - clock


def roughplan_rrt_star(iterations: int, seed: int, steer: float, goal_radius: float, goal_bias: float):
    """One roughplan run on the flat unit square; returns (seconds, cost, found, iterations, nodes)."""
    import numpy as np
    import roughplan

    terrain = roughplan_rrt_star.terrain
    if terrain is None:
        terrain = roughplan.Terrain.from_heights(np.zeros((101, 101)), resolution=0.01, origin=(0.0, 0.0))
        roughplan_rrt_star.terrain = terrain
    clock = time.perf_counter()
    r = roughplan.rrt_star(
        terrain,
        START,
        GOAL,
        metric=roughplan.Distance(),
        iterations=iterations,
        steer_length=steer,
        goal_radius=goal_radius,
        goal_bias=goal_bias,
        seed=seed,
    )
    seconds = time.perf_counter() - clock
    return seconds, r.cost, r.found, r.iterations, r.nodes


roughplan_rrt_star.terrain = None


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--iterations", type=int, nargs="+", default=[1000, 10000])
    ap.add_argument("--seeds", type=int, default=5, help="runs per planner and iteration count")
    ap.add_argument("--steer", type=float, default=0.05)
    ap.add_argument("--goal-radius", type=float, default=0.05)
    ap.add_argument("--goal-bias", type=float, default=0.05)
    ap.add_argument("--rewire-factor", type=float, default=1.0, help="OMPL's rewire factor (1.0 = roughplan's gamma)")
    ap.add_argument("--ompl-only", action="store_true", help="run only the OMPL half")
    args = ap.parse_args()

    try:
        import ompl  # noqa: F401
    except ImportError:
        print("ompl is not installed: pip install ompl (benchmark-only dependency)", file=sys.stderr)
        return 2
    have_roughplan = not args.ompl_only
    if have_roughplan:
        try:
            import roughplan  # noqa: F401
        except ImportError:
            print("roughplan is not installed (pip install . at the repository root); running OMPL only", file=sys.stderr)
            have_roughplan = False

    straight = math.dist(START, GOAL) - args.goal_radius
    print(f"flat unit square, {START} -> {GOAL}, goal radius {args.goal_radius}, steer {args.steer}, "
          f"goal bias {args.goal_bias}, OMPL rewire factor {args.rewire_factor}; lower bound of the cost {straight:.4f}")
    header = f"{'iterations':>10} {'seed':>4} | {'OMPL s':>8} {'OMPL-cb s':>9} {'OMPL cost':>9} {'verts':>6} |"
    if have_roughplan:
        header += f" {'ours s':>8} {'ours cost':>9} {'nodes':>6} | {'speed-up':>8}"
    print(header)
    print("-" * len(header))
    failures = 0
    for n in args.iterations:
        overhead = callback_overhead(n)
        rows = []
        for seed in range(1, args.seeds + 1):
            o_s, o_cost, o_found, o_it, o_verts = ompl_rrt_star(n, seed, args.steer, args.goal_radius, args.goal_bias, args.rewire_factor)
            if o_it != n:
                print(f"error: OMPL did {o_it} iterations, expected {n}", file=sys.stderr)
                failures += 1
            o_adj = max(o_s - overhead, 1e-9)
            line = f"{n:>10} {seed:>4} | {o_s:>8.4f} {o_adj:>9.4f} {o_cost:>9.4f} {o_verts:>6} |"
            row = {"ompl_s": o_adj, "ompl_cost": o_cost, "ompl_found": o_found}
            if have_roughplan:
                r_s, r_cost, r_found, r_it, r_nodes = roughplan_rrt_star(n, seed, args.steer, args.goal_radius, args.goal_bias)
                if r_it != n:
                    print(f"error: roughplan did {r_it} iterations, expected {n}", file=sys.stderr)
                    failures += 1
                line += f" {r_s:>8.4f} {r_cost:>9.4f} {r_nodes:>6} | {o_adj / r_s:>7.1f}x"
                row.update(ours_s=r_s, ours_cost=r_cost, ours_found=r_found)
            print(line)
            rows.append(row)
        med = statistics.median
        summary = (f"{n:>10} {'med':>4} | {'':>8} {med(r['ompl_s'] for r in rows):>9.4f} "
                   f"{med(r['ompl_cost'] for r in rows):>9.4f} {'':>6} |")
        if have_roughplan:
            o_t, r_t = med(r["ompl_s"] for r in rows), med(r["ours_s"] for r in rows)
            o_c, r_c = med(r["ompl_cost"] for r in rows), med(r["ours_cost"] for r in rows)
            summary += f" {r_t:>8.4f} {r_c:>9.4f} {'':>6} | {o_t / r_t:>7.1f}x"
            print(summary)
            print(f"{'':>10} median time ratio OMPL/ours {o_t / r_t:.1f}x (callback overhead {overhead:.4f} s subtracted "
                  f"from OMPL), median cost OMPL {o_c:.4f} vs ours {r_c:.4f} ({'ours lower or equal' if r_c <= o_c else 'ours HIGHER'})")
        else:
            print(summary)
        print("-" * len(header))
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
