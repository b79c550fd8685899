#!/usr/bin/env python3
"""Where and why paths planned under the robot's limits stop in the simulation (paper's field).

    python3 scripts/robot_stuck.py [--field ../shared/data/campinhoremaster3.pcd]
                                   [--check OUT/check.json] [--quick]

1. The Dijkstra distance path (0.3 m, the paper's start and goal) without limits, under the
   blanket 35 degree slope limit, under the default robot's limits and under the defaults with
   a larger step limit: Dijkstra's own cost, the evaluator's length at 0.1 m, what the
   simulation did, and for a run that stops: where, the path vertex nearest to the stop and its
   turn, the wheel speeds the follower commanded while the robot stood, and the static pose at
   the stop.
2. The same report for the paths of ``reproduce --robot`` that stopped before the path
   follower's stall recovery: RRT* height (2000 iterations, seeds 0-1, the median run: the
   quick run's Table 1), RRT* combined (10000 iterations, seeds 0-4: the full run's; skipped
   with ``--quick``) and Lazy Theta* height; each run says how often the follower recovered
   from a stall by turning on the spot.
3. How each of those runs depends on the simulation's settings (the stall recovery off or
   slower to start, controller skid factor and look-ahead, wheel friction, motor torque,
   collider subdivision, time step).
4. With ``--check`` (the ``check.json`` of ``roughplan traversability-check``): a directed step
   (the largest step up and the largest step down in the direction of travel, from the same
   wheel gaps as the pose's step) chosen with limits of its own on the training half, against
   the symmetric step, on one grid of candidates; and how many of the false positives of the
   default limits are path pieces with a turn.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import sys
from typing import Any, Dict, List, Optional, Sequence, Tuple

import numpy as np

import roughplan as rp
from roughplan import problem
from roughplan.reproduce import median_run
from roughplan.traversability import PAPER_FIELD, _load, pose_points

GEOMETRY = ("chassis_length", "chassis_width", "chassis_height", "mass", "wheel_radius",
            "wheel_width", "wheelbase", "track_width", "ground_clearance")


def directed_steps(poses: Any, robot: rp.Robot) -> Tuple[np.ndarray, np.ndarray]:
    """(step up, step down) of each pose: between neighbouring wheels of a side, the front
    wheel's height above the rear one relative to the chassis plane (up) or below it (down);
    the larger of the two is the pose's ``step``."""
    r, hx, hy = robot.wheel_radius, 0.5 * robot.wheelbase, 0.5 * robot.track_width
    u = np.array([hx, 0.0, -hx, hx, 0.0, -hx])
    v = np.array([hy, hy, hy, -hy, -hy, -hy])
    b = np.tan(np.radians(poses.pitch_deg))
    c = np.tan(np.radians(poses.roll_deg)) * np.sqrt(1.0 + b * b)
    gaps = (poses.height + r)[:, None] + b[:, None] * u + c[:, None] * v - (poses.wheel_support + r)
    d = np.stack([gaps[:, behind] - gaps[:, ahead] for ahead, behind in ((0, 1), (1, 2), (3, 4), (4, 5))], 1)
    return d.max(1).clip(0.0), (-d).max(1).clip(0.0)


def turns(points: np.ndarray) -> List[float]:
    """The turn at each interior vertex, degrees (counter-clockwise positive)."""
    d = points[1:] - points[:-1]
    h = np.arctan2(d[:, 1], d[:, 0])
    return [math.degrees((h[i + 1] - h[i] + math.pi) % (2 * math.pi) - math.pi) for i in range(len(h) - 1)]


def stop_report(terrain: rp.Terrain, robot: rp.Robot, path: np.ndarray, sim: Any) -> str:
    """Where a run that did not reach the goal stopped, and what the robot was asked to do."""
    tr = np.asarray(sim.trajectory)
    cols = sim.columns
    x, y, yaw = tr[-1, cols.index("x")], tr[-1, cols.index("y")], tr[-1, cols.index("yaw")]
    pts = np.asarray(path, float)[:, :2]
    tv = turns(pts)
    # the nearest vertex where the path turns (by 5 degrees or more)
    dist = [math.hypot(pts[i + 1, 0] - x, pts[i + 1, 1] - y) if abs(tv[i]) >= 5.0 else math.inf
            for i in range(len(tv))]
    k = int(np.argmin(dist)) if dist and min(dist) < math.inf else None
    # the commands of the last 4 s of recorded rows before the run ended (the robot stood)
    t = tr[:, cols.index("t")]
    still = (t >= t[-1] - 4.5) & (t <= t[-1] - 0.5)
    left = float(np.median(tr[still, cols.index("cmd_left")]))
    right = float(np.median(tr[still, cols.index("cmd_right")]))
    pose = terrain.pose(np.array([[x, y]]), [yaw], robot)
    where = (f"nearest turning vertex ({pts[k + 1, 0]:.2f}, {pts[k + 1, 1]:.2f}) at "
             f"{math.hypot(pts[k + 1, 0] - x, pts[k + 1, 1] - y):.2f} m, turn {tv[k]:+.0f} deg"
             if k is not None else "no turning vertex")
    return (f"stopped at ({x:.2f}, {y:.2f}) heading {math.degrees(yaw):.0f} deg; {where}; wheel speeds "
            f"commanded while standing: left {left:.2f}, right {right:.2f} rad/s; static pose there: roll "
            f"{pose.roll_deg[0]:.1f}, pitch {pose.pitch_deg[0]:.1f} deg, step {pose.step[0]:.3f} m, "
            f"clearance {pose.clearance[0]:.3f} m, roughness {pose.roughness[0]:.3f} m")


def drive(terrain: rp.Terrain, robot: rp.Robot, name: str, path: np.ndarray, cost: Optional[float] = None) -> Any:
    sim = rp.simulate(terrain, path, robot=robot)
    length = rp.evaluate(path, terrain, step=0.1).distance
    head = f"{name}: " + (f"Dijkstra cost {cost:.4f} m, " if cost is not None else "") + \
        f"evaluator {length:.4f} m; {sim.outcome} after {sim.progress:.2f} of {sim.path_length:.2f} m" + \
        (f", {sim.recoveries} stall recoveries" if sim.recoveries else "")
    print(head if sim.outcome == "goal_reached" else f"{head}\n    {stop_report(terrain, robot, path, sim)}", flush=True)
    return sim


def sensitivity(terrain: rp.Terrain, robot: rp.Robot, paths: Dict[str, np.ndarray]) -> None:
    geo = {k: v for k, v in robot.to_dict().items() if k in GEOMETRY}
    variants: List[Tuple[str, Dict[str, Any]]] = [
        ("defaults", {}),
        ("stall recovery off", {"controller": {"stall_time": 0.0}}),
        ("stall time 2 s", {"controller": {"stall_time": 2.0}}),
        ("skid factor 1.5", {"controller": {"skid_factor": 1.5}}),
        ("skid factor 1.8", {"controller": {"skid_factor": 1.8}}),
        ("skid factor 2.2", {"controller": {"skid_factor": 2.2}}),
        ("skid factor 3", {"controller": {"skid_factor": 3.0}}),
        ("look-ahead 0.3 m", {"controller": {"lookahead": 0.3}}),
        ("wheel friction 0.8", {"robot": {**geo, "wheel_friction": 0.8}}),
        ("wheel friction 1.2", {"robot": {**geo, "wheel_friction": 1.2}}),
        ("motor torque 45 N m", {"robot": {**geo, "max_wheel_torque": 45.0}}),
        ("motor torque 60 N m", {"robot": {**geo, "max_wheel_torque": 60.0}}),
        ("collider subdivision 2", {"terrain_subdivision": 2}),
        ("dt 1/240 s", {"dt": 1.0 / 240.0}),
    ]
    names = list(paths)
    print("\n| simulation setting | " + " | ".join(names) + " |")
    print("|---|" + "---|" * len(names))
    for vname, kw in variants:
        cells = []
        for n in names:
            opts = dict(kw)
            opts.setdefault("robot", robot)
            s = rp.simulate(terrain, paths[n], **opts)
            cell = "goal" if s.outcome == "goal_reached" else f"{s.outcome} at {s.progress:.1f} m"
            cells.append(cell + (f" ({s.recoveries} rec.)" if s.recoveries else ""))
        print(f"| {vname} | " + " | ".join(cells) + " |", flush=True)


def directed_check(check_json: str, robot: rp.Robot, field: str) -> None:
    with open(check_json) as fh:
        drives = json.load(fh)["drives"]
    terrains: Dict[str, rp.Terrain] = {}
    up = np.zeros(len(drives))
    down = np.zeros(len(drives))
    for i, d in enumerate(drives):
        spec = d["terrain"]
        if spec not in terrains:  # the report names the paper's field "paper field"
            terrains[spec] = _load(spec if spec.startswith("synthetic:") else field, 0.3)
        pts = np.asarray(d["points"] if d["points"] is not None else [d["start"], d["end"]], float)
        for a, b in zip(pts[:-1], pts[1:]):
            if float(np.hypot(*(b - a))) == 0.0:
                continue
            q, yaw = pose_points(robot, a, b)
            su, sd = directed_steps(terrains[spec].pose(q, yaw, robot), robot)
            up[i], down[i] = max(up[i], float(su.max())), max(down[i], float(sd.max()))
    step = np.array([d["max_step"] for d in drives])
    assert np.allclose(np.maximum(up, down), step), "the directed steps do not give the pose's step"
    driven = np.array([d["outcome"] == "goal_reached" for d in drives])
    train = np.array([d["train"] for d in drives])
    piece = np.array([d["kind"] == "path" for d in drives])
    f = {k: np.array([d[k] for d in drives]) for k in
         ("max_roll_deg", "max_pitch_up_deg", "max_pitch_down_deg", "min_clearance")}
    steps = np.round(np.arange(0.01, 0.3001, 0.01), 3)
    iu = np.searchsorted(steps, up - 1e-12)
    idn = np.searchsorted(steps, down - 1e-12)

    def counts(sel: np.ndarray) -> Tuple[np.ndarray, np.ndarray]:
        """(TP, FP) over every (step up, step down) candidate pair among the drives ``sel``."""
        n = len(steps) + 1
        pos = np.zeros((n, n), np.int64)
        neg = np.zeros((n, n), np.int64)
        np.add.at(pos, (iu[sel & driven], idn[sel & driven]), 1)
        np.add.at(neg, (iu[sel & ~driven], idn[sel & ~driven]), 1)
        pos = pos.cumsum(0).cumsum(1)[:-1, :-1]
        neg = neg.cumsum(0).cumsum(1)[:-1, :-1]
        return pos, neg

    best: Dict[str, Tuple[Tuple[float, ...], Tuple[float, ...]]] = {}
    diagonal = np.eye(len(steps), dtype=bool)
    index_sum = np.add.outer(np.arange(len(steps)), np.arange(len(steps)))
    positives = int(np.sum(train & driven))
    for roll in np.arange(20.0, 45.01, 2.5):
        for pu in np.arange(20.0, 50.01, 2.5):
            for pd in np.arange(30.0, 60.01, 5.0):
                for clr in (0.0, 0.01, 0.02, 0.03, 0.04):
                    pre = ((f["max_roll_deg"] <= roll) & (f["max_pitch_up_deg"] <= pu)
                           & (f["max_pitch_down_deg"] <= pd) & (f["min_clearance"] >= clr))
                    tp, fp = counts(pre & train)
                    ptp, pfp = counts(pre & train & piece)
                    prec = tp / np.maximum(tp + fp, 1)
                    pprec = np.where(ptp + pfp > 0, ptp / np.maximum(ptp + pfp, 1), 1.0)
                    ok = (prec >= 0.99) & (pprec >= 0.99) & (tp + fp > 0)
                    for kind in ("symmetric", "directed"):
                        okk = ok & diagonal if kind == "symmetric" else ok
                        if not okk.any():
                            continue
                        # the largest recall, then the larger precision, then the smaller steps
                        cand = okk & (tp == np.where(okk, tp, -1).max())
                        cand &= prec >= np.where(cand, prec, -1.0).max() - 1e-12
                        a, b = np.unravel_index(np.argmin(np.where(cand, index_sum, 1 << 30)), cand.shape)
                        key = (tp[a, b] / positives, prec[a, b], -float(a + b))
                        if kind not in best or key > best[kind][0]:
                            best[kind] = (key, (roll, pu, pd, steps[a], steps[b], clr))
    print("\nStep limits chosen on the training half (precision >= 99 % overall and on the path pieces; "
          "roll 20-45 by 2.5, pitch up 20-50 by 2.5, pitch down 30-60 by 5 deg, steps 0.01-0.30 m by 0.01, "
          "clearance 0-0.04 m):\n")
    print("| step | roll, pitch up, pitch down (deg) | step up, step down (m) | clearance (m) | "
          "held-out TP | FP | FN | TN | precision | recall |")
    print("|---|---|---|---:|---:|---:|---:|---:|---:|---:|")
    for kind in ("symmetric", "directed"):
        lroll, lpu, lpd, lsu, lsd, lclr = best[kind][1]
        m = ((f["max_roll_deg"] <= lroll) & (f["max_pitch_up_deg"] <= lpu) & (f["max_pitch_down_deg"] <= lpd)
             & (up <= lsu) & (down <= lsd) & (f["min_clearance"] >= lclr))
        h = ~train
        htp, hfp = int(np.sum(m & h & driven)), int(np.sum(m & h & ~driven))
        hfn, htn = int(np.sum(~m & h & driven)), int(np.sum(~m & h & ~driven))
        print(f"| {kind} | {lroll:g}, {lpu:g}, {lpd:g} | {lsu:g}, {lsd:g} | {lclr:g} | {htp} | {hfp} | {hfn} | {htn} | "
              f"{100 * htp / max(htp + hfp, 1):.1f} % | {100 * htp / max(htp + hfn, 1):.1f} % |")
    within = ((f["max_roll_deg"] <= robot.max_roll_deg) & (f["max_pitch_up_deg"] <= robot.max_pitch_up_deg)
              & (f["max_pitch_down_deg"] <= robot.max_pitch_down_deg) & (step <= robot.max_step)
              & (f["min_clearance"] >= robot.min_clearance))
    turned = np.array([max((abs(t) for t in turns(np.asarray(d["points"], float))), default=0.0) > 30.0
                       if d["points"] is not None else False for d in drives])
    fp_all = within & ~driven
    tp_pieces = within & driven & piece
    print(f"\nFalse positives of the given limits (both halves): {int(fp_all.sum())}, of them path pieces "
          f"{int(np.sum(fp_all & piece))}, with a turn of more than 30 deg {int(np.sum(fp_all & turned))}; "
          f"driven path pieces within the limits: {int(tp_pieces.sum())}, with such a turn "
          f"{int(np.sum(tp_pieces & turned))}. Failure rate within the limits: pieces with such a turn "
          f"{int(np.sum(fp_all & turned))} of {int(np.sum(within & piece & turned))}, path pieces without "
          f"{int(np.sum(fp_all & piece & ~turned))} of {int(np.sum(within & piece & ~turned))}, random straight "
          f"drives {int(np.sum(fp_all & ~piece))} of {int(np.sum(within & ~piece))}.")


def main(argv: Optional[Sequence[str]] = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--field", default=PAPER_FIELD, help="the paper's point cloud (default %(default)s)")
    ap.add_argument("--check", help="a check.json of roughplan traversability-check (part 4)")
    ap.add_argument("--quick", action="store_true", help="skip the 10000-iteration RRT* runs")
    args = ap.parse_args(argv)
    if not os.path.isfile(args.field):
        print(f"robot_stuck.py: --field {args.field!r}: no such file", file=sys.stderr)
        return 2
    terrain = rp.Terrain.from_file(args.field, **rp.PAPER)
    start, goal = rp.PAPER_START, rp.PAPER_GOAL
    robot = rp.Robot()
    print("1. The Dijkstra distance path\n")
    stopped: Dict[str, np.ndarray] = {}
    rules: List[Tuple[str, Optional[rp.Limits]]] = [
        ("no limits", None),
        ("slope <= 35 deg", rp.Limits(max_slope=35.0)),
        ("robot limits (the defaults)", rp.Limits(robot=robot)),
    ]
    for s in (0.22, 0.26):
        rules.append((f"the defaults with max_step {s} m",
                      rp.Limits(robot=rp.Robot(**{**robot.to_dict(), "max_step": s}))))
    for name, limits in rules:
        res = rp.dijkstra(terrain, start, goal, limits=limits)
        path = np.asarray(res.path)
        drive(terrain, robot, name, path, res.cost)
        if name.startswith(("slope", "the defaults with max_step 0.22")):
            stopped[f"Dijkstra distance, {name}"] = path
    print("\n2. The paths of reproduce --robot that stopped before the stall recovery\n")
    limits = rp.Limits(robot=robot)
    runs = [("RRT* height, 2000 iterations x 2", "height", 2000, 2)]
    if not args.quick:
        runs.append(("RRT* combined, 10000 iterations x 5", "combined", 10000, 5))
    for name, metric, iterations, seeds in runs:
        rs = rp.rrt_star_batch(terrain, start, goal, seeds=list(range(seeds)), iterations=iterations,
                               metric=problem.make_metric(metric, "rrtstar", terrain, limits=limits), limits=limits)
        best = median_run(rs)
        if best is None:
            print(f"{name}: no run found a path", flush=True)
            continue
        path = np.asarray(best.path)
        drive(terrain, robot, f"{name} (median run, seed {best.seed})", path)
        stopped[name] = path
    t = rp.theta_star(terrain, start, goal, metric=problem.make_metric("height", "thetastar", terrain, limits=limits),
                      limits=limits)
    drive(terrain, robot, "Lazy Theta* height", np.asarray(t.path))
    stopped["Lazy Theta* height"] = np.asarray(t.path)
    print("\n3. The same paths under other simulation settings")
    sensitivity(terrain, robot, stopped)
    if args.check:
        print("\n4. A directed step on the calibration's drives")
        directed_check(args.check, robot, args.field)
    return 0


if __name__ == "__main__":
    sys.exit(main())
