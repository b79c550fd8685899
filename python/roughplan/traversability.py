"""The calibration experiment: the robot's footprint limits against the physics.

Random short straight drives (seeded: position, heading and a length of 1-3 m) on the
paper's field (when its point cloud is at hand) and on synthetic hills, ridges and
motocross, and, in rounds, 1-3 m pieces of paths planned under the limits chosen so far
(:func:`path_pieces`: what planners seek out, which random drives rarely meet). For each
drive, two verdicts:

* predicted: does the drive keep the robot's limits (:class:`roughplan.Limits` with a
  ``robot``, the planners' own check), or a blanket point-slope limit of 25 to 45 degrees;
* driven: did the physics simulation (:func:`roughplan.simulate_batch`, the same robot's
  geometry) reach the end (``goal_reached``) or not (``tipped_over``, ``stuck``, ...).

"Traversable" is the positive class: precision is the share of the drives called traversable
that the robot drove, recall the share of the drives it drove that were called traversable.
The robot's limits are chosen on one half of the drives and reported on the other half: the
largest recall among the limits whose precision is *shown* to be at least 99 % on the training
half, i.e. whose one-sided 95 % Clopper-Pearson lower confidence bound is at least 99 %, there
and on the training path pieces on their own (:func:`choose_limits`; the most conservative
limits among equals).

>>> from roughplan import traversability as tv
>>> c = tv.Confusion(tp=9, fp=1, fn=3, tn=7)
>>> round(c.precision, 3), round(c.recall, 3)
(0.9, 0.75)
"""

from __future__ import annotations

import datetime
import functools
import math
import os
import platform
from dataclasses import dataclass, field
from typing import Any, Callable, Dict, List, Optional, Sequence, Tuple, Union

import numpy as np

from roughplan import _native
from roughplan._native import Limits, PlanResult, Robot, RrtStarResult, Terrain
from roughplan.progress import simulate_batch

#: The blanket point-slope limits compared, degrees.
SLOPE_LIMITS = (25.0, 30.0, 35.0, 40.0, 45.0)
#: The synthetic terrains of the experiment.
SYNTHETIC = ("synthetic:hills", "synthetic:ridges", "synthetic:motocross")
#: Where the paper's point cloud is looked for, relative to the working directory.
PAPER_FIELD = os.path.join("..", "shared", "data", "campinhoremaster3.pcd")
#: The outcome that counts as driven.
DRIVEN = "goal_reached"

#: Candidate values of each limit in the choice of the defaults.
ROLL_CANDIDATES = tuple(np.arange(10.0, 60.01, 2.5))
PITCH_CANDIDATES = tuple(np.arange(10.0, 60.01, 2.5))
STEP_CANDIDATES = tuple(np.round(np.arange(0.01, 0.2001, 0.01), 3))
CLEARANCE_CANDIDATES = tuple(np.round(np.arange(0.0, 0.0801, 0.01), 3))

FEATURES = ("max_roll_deg", "max_pitch_up_deg", "max_pitch_down_deg", "max_step", "min_clearance")


@dataclass(frozen=True)
class Confusion:
    """Counts of one rule against the simulation ("traversable" is positive)."""

    tp: int
    fp: int
    fn: int
    tn: int

    @property
    def precision(self) -> float:
        """TP / (TP + FP); NaN when nothing was called traversable."""
        n = self.tp + self.fp
        return self.tp / n if n else math.nan

    @property
    def recall(self) -> float:
        """TP / (TP + FN); NaN when nothing was driven."""
        n = self.tp + self.fn
        return self.tp / n if n else math.nan

    @staticmethod
    def of(predicted: np.ndarray, driven: np.ndarray) -> "Confusion":
        p, d = np.asarray(predicted, bool), np.asarray(driven, bool)
        return Confusion(int(np.sum(p & d)), int(np.sum(p & ~d)), int(np.sum(~p & d)),
                         int(np.sum(~p & ~d)))


@dataclass
class Drive:
    """One straight drive and both verdicts."""

    terrain: str
    start: Tuple[float, float]
    end: Tuple[float, float]
    outcome: str
    #: The worst pose values along the drive (see :data:`FEATURES`).
    features: Dict[str, float]
    #: Per blanket slope limit: within it (the planners' certified segment check).
    within_slope: Dict[float, bool]
    #: True for the half the limits are chosen on.
    train: bool
    #: ``"random"`` (a random straight drive) or ``"path"`` (a piece of a path planned under
    #: the limits chosen in the round before, see :func:`path_pieces`).
    kind: str = "random"
    #: The polyline driven (a path piece's points; None: the straight ``start -> end``).
    points: Optional[List[Tuple[float, float]]] = None
    #: The choice round that added the drive (0: the random drives).
    round: int = 0

    @property
    def driven(self) -> bool:
        return self.outcome == DRIVEN

    def polyline(self) -> np.ndarray:
        """The points driven, ``(n, 2)``."""
        return np.asarray(self.points if self.points is not None else [self.start, self.end], float)


@dataclass
class Row:
    """One rule of the table."""

    rule: str
    train: Confusion
    held_out: Confusion


@dataclass
class CheckReport:
    """The experiment's drives, the limits chosen and the table."""

    drives: List[Drive]
    chosen: Robot
    given: Robot
    rows: List[Row]
    terrains: List[str]
    skipped: List[str]
    seed: int
    #: Drives whose verdict from the features disagrees with ``Limits(robot=chosen).check``
    #: (0 when the machinery is consistent).
    check_mismatches: int
    seconds: float
    meta: Dict[str, str] = field(default_factory=dict)
    #: The limits chosen after each round (the first on the random drives alone).
    history: List[Robot] = field(default_factory=list)

    def outcomes(self) -> Dict[str, int]:
        out: Dict[str, int] = {}
        for d in self.drives:
            out[d.outcome] = out.get(d.outcome, 0) + 1
        return out

    def markdown(self) -> str:
        """The table (held-out half first), as Markdown."""
        lines = [
            "| rule | held-out TP | FP | FN | TN | precision | recall | train precision | train recall |",
            "|---|---:|---:|---:|---:|---:|---:|---:|---:|",
        ]
        for r in self.rows:
            h, t = r.held_out, r.train
            lines.append(
                f"| {r.rule} | {h.tp} | {h.fp} | {h.fn} | {h.tn} | {_pct(h.precision)} | "
                f"{_pct(h.recall)} | {_pct(t.precision)} | {_pct(t.recall)} |")
        return "\n".join(lines)

    def per_terrain_markdown(self) -> str:
        """Held-out figures per terrain: the chosen robot limits and each blanket slope limit."""
        lines = ["| terrain | rule | TP | FP | FN | TN | precision | recall |",
                 "|---|---|---:|---:|---:|---:|---:|---:|"]
        for name in dict.fromkeys(d.terrain for d in self.drives):
            held = [d for d in self.drives if d.terrain == name and not d.train]
            driven = np.array([d.driven for d in held], bool)
            rules: List[Tuple[str, Callable[[Drive], bool]]] = [
                ("robot limits (chosen)", lambda d: keeps_limits(d.features, self.chosen))]
            if self.given != self.chosen:
                rules.append(("robot limits (as given)", lambda d: keeps_limits(d.features, self.given)))
            rules += [(f"slope <= {s:g} deg", lambda d, s=s: d.within_slope[s]) for s in SLOPE_LIMITS]
            for rule, pred in rules:
                c = Confusion.of(np.array([pred(d) for d in held], bool), driven)
                lines.append(f"| {name} | {rule} | {c.tp} | {c.fp} | {c.fn} | {c.tn} | "
                             f"{_pct(c.precision)} | {_pct(c.recall)} |")
        return "\n".join(lines)

    def per_kind_markdown(self) -> str:
        """Held-out figures of the random drives and of the path pieces apart, per terrain
        group (all, the paper field, the synthetic terrains)."""
        lines = ["| drives (held-out) | rule | TP | FP | FN | TN | precision | recall |",
                 "|---|---|---:|---:|---:|---:|---:|---:|"]
        groups: List[Tuple[str, Callable[[Drive], bool]]] = [
            ("all", lambda d: True), ("paper field", lambda d: d.terrain == "paper field"),
            ("synthetic", lambda d: d.terrain != "paper field")]
        for kind in ("random", "path"):
            for gname, gsel in groups:
                held = [d for d in self.drives if not d.train and d.kind == kind and gsel(d)]
                if not held:
                    continue
                driven = np.array([d.driven for d in held], bool)
                rules: List[Tuple[str, Callable[[Drive], bool]]] = [
                    ("robot limits (chosen)", lambda d: keeps_limits(d.features, self.chosen))]
                if self.given != self.chosen:
                    rules.append(("robot limits (as given)",
                                  lambda d: keeps_limits(d.features, self.given)))
                rules += [(f"slope <= {s:g} deg", lambda d, s=s: d.within_slope[s])
                          for s in (35.0, 40.0, 45.0)]
                for rule, pred in rules:
                    c = Confusion.of(np.array([pred(d) for d in held], bool), driven)
                    lines.append(f"| {kind}, {gname} ({len(held)}) | {rule} | {c.tp} | {c.fp} | "
                                 f"{c.fn} | {c.tn} | {_pct(c.precision)} | {_pct(c.recall)} |")
        return "\n".join(lines)

    def to_dict(self) -> Dict[str, Any]:
        return {
            "seed": self.seed,
            "terrains": self.terrains,
            "skipped": self.skipped,
            "outcomes": self.outcomes(),
            "chosen": self.chosen.to_dict(),
            "given": self.given.to_dict(),
            "history": [r.to_dict() for r in self.history],
            "check_mismatches": self.check_mismatches,
            "seconds": self.seconds,
            "meta": self.meta,
            "rows": [
                {"rule": r.rule,
                 "train": {**r.train.__dict__, "precision": r.train.precision,
                           "recall": r.train.recall},
                 "held_out": {**r.held_out.__dict__, "precision": r.held_out.precision,
                              "recall": r.held_out.recall}}
                for r in self.rows
            ],
            "drives": [
                {"terrain": d.terrain, "start": d.start, "end": d.end, "outcome": d.outcome,
                 "train": d.train, "kind": d.kind, "round": d.round, "points": d.points,
                 **d.features,
                 **{f"within_slope_{int(k)}": v for k, v in d.within_slope.items()}}
                for d in self.drives
            ],
        }


def _pct(v: float, digits: int = 1) -> str:
    return "n/a" if math.isnan(v) else f"{100.0 * v:.{digits}f} %"


def pose_points(robot: Robot, a: np.ndarray, b: np.ndarray) -> Tuple[np.ndarray, float]:
    """The poses the planners check along ``a -> b``: both ends and at most
    ``robot.pose_spacing`` apart, ``(points (n+1, 2), yaw)``."""
    d = b - a
    length = float(np.hypot(d[0], d[1]))
    yaw = math.atan2(d[1], d[0]) if length > 0 else 0.0
    n = max(1, math.ceil(length / robot.pose_spacing)) if length > 0 else 0
    t = np.arange(n + 1) / max(n, 1)
    pts = a[None, :] + t[:, None] * d[None, :]
    pts[-1] = b
    return pts, yaw


def drive_features(terrain: Terrain, robot: Robot, a: np.ndarray, b: np.ndarray
                   ) -> Optional[Dict[str, float]]:
    """The worst pose values along the drive; None when part of a footprint has no terrain."""
    pts, yaw = pose_points(robot, a, b)
    poses = terrain.pose(pts, yaw, robot)
    if not bool(np.all(poses.known)):
        return None
    pitch = poses.pitch_deg
    return {
        "max_roll_deg": float(np.max(np.abs(poses.roll_deg))),
        "max_pitch_up_deg": float(max(0.0, np.max(pitch))),
        "max_pitch_down_deg": float(max(0.0, np.max(-pitch))),
        "max_step": float(np.max(poses.step)),
        "min_clearance": float(np.min(poses.clearance)),
    }


def polyline_features(terrain: Terrain, robot: Robot, points: np.ndarray
                      ) -> Optional[Dict[str, float]]:
    """The worst pose values over every segment of a polyline (each segment's poses at its
    own heading, as the planners check a path); None when part of a footprint has no terrain."""
    worst: Optional[Dict[str, float]] = None
    for a, b in zip(points[:-1], points[1:]):
        if float(np.hypot(*(b - a))) == 0.0:
            continue
        f = drive_features(terrain, robot, a, b)
        if f is None:
            return None
        if worst is None:
            worst = f
        else:
            worst = {k: (min(worst[k], v) if k == "min_clearance" else max(worst[k], v))
                     for k, v in f.items()}
    return worst


def cut_path(path: np.ndarray, rng: np.random.Generator, min_length: float = 1.0,
             max_length: float = 3.0) -> List[np.ndarray]:
    """Consecutive pieces of a path, each of a random arc length from ``min_length`` to
    ``max_length`` (the last one dropped when shorter than ``min_length``); each piece keeps
    the path's vertices inside it and ends at interpolated points."""
    pts = np.asarray(path, float)[:, :2]
    seg = np.hypot(*(pts[1:] - pts[:-1]).T)
    s = np.concatenate([[0.0], np.cumsum(seg)])
    total = float(s[-1])

    def at(x: float) -> np.ndarray:
        i = int(np.clip(np.searchsorted(s, x, "right") - 1, 0, len(seg) - 1))
        t = 0.0 if seg[i] == 0 else (x - s[i]) / seg[i]
        return np.asarray(pts[i] + t * (pts[i + 1] - pts[i]))

    pieces: List[np.ndarray] = []
    lo = 0.0
    while True:
        hi = lo + float(rng.uniform(min_length, max_length))
        if hi > total:
            break
        inner = pts[(s > lo + 1e-9) & (s < hi - 1e-9)]
        pieces.append(np.vstack([at(lo), inner, at(hi)]))
        lo = hi
    return pieces


def path_pieces(terrain: Terrain, robot: Robot, count: int, rng: np.random.Generator,
                min_query: float = 8.0, max_attempts: int = 200, rrt_iterations: int = 2000
                ) -> List[Tuple[np.ndarray, Dict[str, float]]]:
    """About ``count`` drives that planners seek out: pieces (1-3 m, :func:`cut_path`) of
    shortest-distance paths planned under ``Limits(robot=robot)`` between random start and
    goal points at least ``min_query`` apart, by Dijkstra and by RRT* (``rrt_iterations``,
    seeded from ``rng``) in turn. A shortest path hugs the edge of what the limits allow
    (steps, belly clearance, side slopes), which random drives rarely meet; RRT*'s long
    straight segments cross rough ground that grid paths go round. Queries whose start or
    goal the robot cannot stand on, or with no path, are drawn again (at most
    ``max_attempts`` queries)."""
    from roughplan import Distance, dijkstra, rrt_star

    x0, x1, y0, y1 = terrain.bounds
    margin = 0.5 * math.hypot(robot.footprint_length, robot.track_width + robot.wheel_width) + 0.2
    limits = Limits(robot=robot)
    out: List[Tuple[np.ndarray, Dict[str, float]]] = []
    planned = 0
    for _ in range(max_attempts):
        if len(out) >= count:
            break
        a = (float(rng.uniform(x0 + margin, x1 - margin)), float(rng.uniform(y0 + margin, y1 - margin)))
        b = (float(rng.uniform(x0 + margin, x1 - margin)), float(rng.uniform(y0 + margin, y1 - margin)))
        if math.dist(a, b) < min_query:
            continue
        try:
            r: Union[PlanResult, RrtStarResult]
            if planned % 2 == 0:
                r = dijkstra(terrain, a, b, metric=Distance(), limits=limits)
            else:
                r = rrt_star(terrain, a, b, metric=Distance(), limits=limits, iterations=rrt_iterations,
                             seed=int(rng.integers(2**31)))
            planned += 1
        except ValueError:  # the robot cannot stand at the start or the goal, or no terrain there
            continue
        if not r.found:
            continue
        for piece in cut_path(np.asarray(r.path), rng):
            f = polyline_features(terrain, robot, piece)
            if f is not None:
                out.append((piece, f))
            if len(out) >= count:
                break
    return out


def keeps_limits(features: Dict[str, float], robot: Robot) -> bool:
    """The robot's limits hold at every pose (from the worst values)."""
    return (features["max_roll_deg"] <= robot.max_roll_deg
            and features["max_pitch_up_deg"] <= robot.max_pitch_up_deg
            and features["max_pitch_down_deg"] <= robot.max_pitch_down_deg
            and features["max_step"] <= robot.max_step
            and features["min_clearance"] >= robot.min_clearance)


def random_drives(terrain: Terrain, robot: Robot, count: int, rng: np.random.Generator,
                  min_length: float = 1.0, max_length: float = 3.0
                  ) -> List[Tuple[np.ndarray, np.ndarray, Dict[str, float]]]:
    """``count`` drives with uniform random start, heading and length, whose every pose has
    terrain under its whole footprint (others are drawn again)."""
    x0, x1, y0, y1 = terrain.bounds
    margin = 0.5 * math.hypot(robot.footprint_length, robot.track_width + robot.wheel_width)
    out: List[Tuple[np.ndarray, np.ndarray, Dict[str, float]]] = []
    attempts = 0
    while len(out) < count:
        attempts += 1
        if attempts > 200 * count + 1000:
            raise ValueError(
                f"found only {len(out)} of {count} drives with known terrain under the robot on "
                f"this terrain after {attempts} attempts")
        a = np.array([rng.uniform(x0 + margin, x1 - margin), rng.uniform(y0 + margin, y1 - margin)])
        yaw = rng.uniform(-math.pi, math.pi)
        length = rng.uniform(min_length, max_length)
        b = a + length * np.array([math.cos(yaw), math.sin(yaw)])
        if not (x0 + margin <= b[0] <= x1 - margin and y0 + margin <= b[1] <= y1 - margin):
            continue
        f = drive_features(terrain, robot, a, b)
        if f is not None:
            out.append((a, b, f))
    return out


def _binom_cdf(f: int, n: int, q: float) -> float:
    """P(F <= f) for F ~ Binomial(n, q), summed in log space (no underflow at large n)."""
    if f < 0:
        return 0.0
    if f >= n or q <= 0.0:
        return 1.0
    if q >= 1.0:
        return 0.0
    lq, lp = math.log(q), math.log1p(-q)
    terms = [math.lgamma(n + 1) - math.lgamma(i + 1) - math.lgamma(n - i + 1) + i * lq + (n - i) * lp
             for i in range(f + 1)]
    top = max(terms)
    return min(1.0, math.exp(top) * sum(math.exp(t - top) for t in terms))


def _check_confidence(confidence: float) -> None:
    if not (isinstance(confidence, (int, float)) and 0.0 < confidence < 1.0):
        raise ValueError(f"confidence must be between 0 and 1 (exclusive), got {confidence!r}")


def precision_lower_bound(tp: int, called: int, confidence: float = 0.95) -> float:
    """The one-sided Clopper-Pearson lower confidence bound of a precision: the smallest
    precision ``p`` at which ``tp`` or more of ``called`` drives called traversable would be
    driven with probability at least ``1 - confidence`` (the ``1 - confidence`` quantile of
    Beta(tp, called - tp + 1)); 0 when ``tp`` is 0, NaN when nothing was called.

    >>> round(precision_lower_bound(299, 299), 4)   # 299 of 299: 0.05 ** (1 / 299)
    0.99
    """
    _check_confidence(confidence)
    if called < 0 or tp < 0 or tp > called:
        raise ValueError(f"expected 0 <= tp <= called, got tp={tp}, called={called}")
    if called == 0:
        return math.nan
    if tp == 0:
        return 0.0
    alpha = 1.0 - confidence
    if tp == called:
        return alpha ** (1.0 / called)
    # P_p(X >= tp) = P_{1-p}(F <= called - tp) grows with p: bisect for where it is alpha
    lo, hi = 0.0, 1.0
    for _ in range(100):
        mid = 0.5 * (lo + hi)
        if _binom_cdf(called - tp, called, 1.0 - mid) > alpha:
            hi = mid
        else:
            lo = mid
    return 0.5 * (lo + hi)


def max_false_positives(n: int, min_precision: float, confidence: float = 0.95) -> np.ndarray:
    """For ``m`` = 0 .. ``n`` drives called traversable, the most false positives among them
    at which the precision's lower bound (:func:`precision_lower_bound`) is still at least
    ``min_precision``; -1 where none is (always at ``m`` = 0). The bound is at least
    ``p0`` exactly when ``P(F <= fp) <= 1 - confidence`` for ``F ~ Binomial(m, 1 - p0)``
    (the exact one-sided binomial test of "precision < p0"), which this counts."""
    _check_confidence(confidence)
    out = np.full(n + 1, -1, dtype=np.int64)
    if min_precision <= 0.0:
        out[1:] = np.arange(1, n + 1)
        return out
    alpha, q = 1.0 - confidence, 1.0 - min_precision
    f = -1
    for m in range(1, n + 1):
        # the largest f only grows with m (F's distribution moves up with m)
        while f + 1 <= m and _binom_cdf(f + 1, m, q) <= alpha:
            f += 1
        out[m] = f
    return out


def _counts(drives: Sequence[Drive], grids: List[np.ndarray]) -> Tuple[np.ndarray, np.ndarray]:
    """(TP, FP) of every combination of the candidate ``grids``, exactly: each drive is binned
    at the first candidate of each limit that lets it pass, and cumulative sums give every
    combination's counts at once."""
    shape = tuple(len(g) + 1 for g in grids)
    pos = np.zeros(shape, dtype=np.int64)
    neg = np.zeros(shape, dtype=np.int64)
    for d in drives:
        f = d.features
        idx = [
            int(np.searchsorted(grids[0], f["max_roll_deg"] - 1e-12, "left")),
            int(np.searchsorted(grids[1], f["max_pitch_up_deg"] - 1e-12, "left")),
            int(np.searchsorted(grids[2], f["max_pitch_down_deg"] - 1e-12, "left")),
            int(np.searchsorted(grids[3], f["max_step"] - 1e-12, "left")),
            # descending clearances: the first one at or below the drive's clearance
            int(np.sum(grids[4] > f["min_clearance"] + 1e-12)),
        ]
        (pos if d.driven else neg)[tuple(idx)] += 1
    for axis in range(5):
        pos = np.cumsum(pos, axis=axis)
        neg = np.cumsum(neg, axis=axis)
    core = tuple(slice(0, len(g)) for g in grids)
    return pos[core], neg[core]


def choose_limits(drives: Sequence[Drive], base: Robot, min_precision: float = 0.99,
                  path_precision: Optional[float] = None,
                  confidence: Optional[float] = 0.95) -> Robot:
    """The limits with the largest recall among those whose precision on ``drives`` is shown
    to be at least ``min_precision``: its one-sided ``confidence`` lower bound
    (:func:`precision_lower_bound`) is at least ``min_precision`` (ties: the larger
    precision, then the most conservative limits), on the candidate grids
    :data:`ROLL_CANDIDATES` ... :data:`CLEARANCE_CANDIDATES`. With ``path_precision``, the
    drives cut from planned paths (``kind == "path"``) must also reach that precision on their
    own, by the same bound: a path of 30 m is some 15 such pieces, so whole paths need a
    per-piece precision far above the per-drive one. ``confidence=None`` compares the
    precision itself (the point estimate) instead of its bound: the earlier rule, which among
    the grid's 1.7 million combinations picks the one that the training half's few false
    positives happen to spare (see docs/traversability.md). When no combination qualifies,
    the one with the largest precision (then recall) is taken. The counting is exact (see
    :func:`_counts`)."""
    if confidence is not None:
        _check_confidence(confidence)
    grids = [np.array(ROLL_CANDIDATES), np.array(PITCH_CANDIDATES), np.array(PITCH_CANDIDATES),
             np.array(STEP_CANDIDATES), np.array(CLEARANCE_CANDIDATES)[::-1]]
    tp, fp = _counts(drives, grids)
    positives = sum(1 for d in drives if d.driven)
    called = tp + fp
    precision = np.where(called > 0, tp / np.maximum(called, 1), 0.0)
    recall = tp / max(positives, 1)

    def shown(tp_: np.ndarray, fp_: np.ndarray, n: int, p0: float) -> np.ndarray:
        c = tp_ + fp_
        if confidence is None:
            return np.asarray((c > 0) & (tp_ / np.maximum(c, 1) >= p0))
        return np.asarray((c > 0) & (fp_ <= max_false_positives(n, p0, confidence)[c]))

    ok = shown(tp, fp, len(drives), min_precision)
    pieces = [d for d in drives if d.kind == "path"]
    if path_precision is not None and pieces:
        ptp, pfp = _counts(pieces, grids)
        # no piece called traversable: no false positive either
        ok &= ((ptp + pfp) == 0) | shown(ptp, pfp, len(pieces), path_precision)
    if ok.any():
        score = np.where(ok, recall, -1.0)
        tied = ok & (score >= score.max() - 1e-12)
        prec_best = np.where(tied, precision, -1.0).max()
        tied &= precision >= prec_best - 1e-12
    else:
        cand = called > 0
        prec_best = np.where(cand, precision, -1.0).max()
        tied = cand & (precision >= prec_best - 1e-12)
        rec_best = np.where(tied, recall, -1.0).max()
        tied &= recall >= rec_best - 1e-12
    # the most conservative: the smallest sum of candidate indices
    idx = np.indices(tp.shape).sum(axis=0)
    pick = np.unravel_index(np.argmin(np.where(tied, idx, np.iinfo(np.int64).max)), tp.shape)
    values = [float(g[i]) for g, i in zip(grids, pick)]
    kw = base.to_dict()
    kw.update(max_roll_deg=values[0], max_pitch_up_deg=values[1], max_pitch_down_deg=values[2],
              max_step=values[3], min_clearance=min(values[4], base.ground_clearance))
    return Robot(**kw)


def _load(spec: str, resolution: float) -> Terrain:
    from roughplan.problem import PAPER, load_terrain
    if spec.startswith("synthetic:"):
        return load_terrain(spec, resolution)
    return Terrain.from_file(spec, **PAPER)


def traversability_check(
    *,
    robot: Optional[Robot] = None,
    drives: int = 400,
    seed: int = 0,
    terrains: Optional[Sequence[str]] = None,
    paper_field: Optional[str] = None,
    paper_share: float = 0.4,
    resolution: float = 0.3,
    threads: Optional[int] = None,
    progress: Any = False,
    choose: bool = True,
    sim_options: Optional[Dict[str, Any]] = None,
    log: Optional[Callable[[str], None]] = None,
    path_drives: int = 0,
    rounds: int = 1,
    path_precision: Optional[float] = None,
    confidence: Optional[float] = 0.95,
) -> CheckReport:
    """Runs the calibration experiment (see the module's text) and returns its report.

    ``drives`` in all: ``paper_share`` of them on the paper's field when ``paper_field`` (by
    default :data:`PAPER_FIELD`) exists, the rest shared evenly by the synthetic
    ``terrains`` (default :data:`SYNTHETIC`). ``robot`` gives the geometry and the limits
    reported as "given" (default ``Robot()``); with ``choose`` the limits are also chosen on
    the training half. ``sim_options`` go to :func:`roughplan.simulate_batch`.

    ``path_drives`` > 0 adds, in each of ``rounds`` rounds, about that many pieces of paths
    planned under the limits chosen so far (:func:`path_pieces`, shared by the terrains like
    the random drives; the pieces of half of the paths train, of the other half are held
    out), and chooses again on the whole training half, with ``path_precision`` for the
    pieces; ``confidence`` is that of the precision's lower bound in the choice (None: the
    precision itself; see :func:`choose_limits`)."""
    import time

    if drives < 2:
        raise ValueError(f"drives must be at least 2 (one to choose on, one to report on), got {drives}")
    if not (0.0 <= paper_share <= 1.0):
        raise ValueError(f"paper_share must be from 0 to 1, got {paper_share}")
    if path_drives < 0 or rounds < 0:
        raise ValueError(f"path_drives and rounds must be >= 0, got {path_drives} and {rounds}")
    if path_precision is not None and not (0.0 <= path_precision <= 1.0):
        raise ValueError(f"path_precision must be from 0 to 1, got {path_precision}")
    if confidence is not None:
        _check_confidence(confidence)
    t0 = time.perf_counter()
    robot = robot if robot is not None else Robot()
    say = log or (lambda _m: None)
    rng = np.random.default_rng(seed)
    synthetic = list(terrains) if terrains is not None else list(SYNTHETIC)
    field_path = paper_field if paper_field is not None else PAPER_FIELD
    skipped: List[str] = []
    plan: List[Tuple[str, int]] = []
    use_paper = os.path.exists(field_path) and paper_share > 0
    if not use_paper and paper_share > 0:
        skipped.append(f"paper field ({field_path} not found)")
    n_paper = int(round(drives * paper_share)) if use_paper else 0
    if not synthetic:
        n_paper = drives if use_paper else 0
    if use_paper and n_paper:
        plan.append((field_path, n_paper))
    rest = drives - n_paper
    for i, spec in enumerate(synthetic):
        n = rest // len(synthetic) + (1 if i < rest % len(synthetic) else 0)
        if n:
            plan.append((spec, n))
    if not plan:
        raise ValueError("no terrain to drive on (the paper field is missing and no synthetic terrain was given)")
    all_drives: List[Drive] = []
    loaded: Dict[str, Terrain] = {}

    def name_of(spec: str) -> str:
        return spec if spec.startswith("synthetic:") else "paper field"

    def add(spec: str, terrain: Terrain, lines: List[np.ndarray], feats: List[Dict[str, float]],
            train: List[bool], kind: str, round_: int) -> None:
        results = simulate_batch(terrain, lines, robot=robot, threads=threads, progress=progress,
                                 **(sim_options or {}))
        for line, f, tr, res in zip(lines, feats, train, results):
            within = {s: all(Limits(max_slope=s).check(terrain, p, q) is None
                             for p, q in zip(line[:-1], line[1:])) for s in SLOPE_LIMITS}
            pts = [(float(x), float(y)) for x, y in line]
            all_drives.append(Drive(name_of(spec), pts[0], pts[-1], res.outcome, f, within,
                                    train=tr, kind=kind,
                                    points=pts if kind != "random" else None, round=round_))

    for spec, n in plan:
        say(f"{spec}: {n} drives")
        terrain = _load(spec, resolution)
        found = random_drives(terrain, robot, n, rng)
        add(spec, terrain, [np.array([a, b]) for a, b, _ in found], [f for _, _, f in found],
            [k % 2 == 0 for k in range(len(found))], "random", 0)
        loaded[spec] = terrain

    def choose_now() -> Robot:
        train = [d for d in all_drives if d.train]
        return (choose_limits(train, robot, path_precision=path_precision, confidence=confidence)
                if choose else robot)

    chosen = choose_now()
    history = [chosen]
    for round_ in range(1, rounds + 1 if choose else 1):
        if path_drives <= 0:
            break
        say(f"round {round_}: pieces of paths planned under {_describe(chosen)}")
        for i, (spec, _) in enumerate(plan):
            n = path_drives // len(plan) + (1 if i < path_drives % len(plan) else 0)
            if not n:
                continue
            terrain = loaded[spec]
            # two independent sets of queries: one for each half, so that no path has pieces
            # on both sides
            tr = path_pieces(terrain, chosen, (n + 1) // 2, rng)
            ho = path_pieces(terrain, chosen, n // 2, rng)
            say(f"{spec}: {len(tr) + len(ho)} path pieces")
            pieces = tr + ho
            add(spec, terrain, [p for p, _ in pieces], [f for _, f in pieces],
                [True] * len(tr) + [False] * len(ho), "path", round_)
        chosen = choose_now()
        history.append(chosen)
    train = [d for d in all_drives if d.train]
    held = [d for d in all_drives if not d.train]
    # the features' verdict must be the planners' own check (same poses, same model)
    mismatches = 0
    lim = Limits(robot=chosen)
    for spec, terrain in loaded.items():
        for d in all_drives:
            if d.terrain != name_of(spec):
                continue
            line = d.polyline()
            ok = all(lim.check(terrain, p, q) is None for p, q in zip(line[:-1], line[1:])
                     if float(np.hypot(*(q - p))) > 0)
            if ok != keeps_limits(d.features, chosen):
                mismatches += 1

    def conf(ds: Sequence[Drive], pred: Callable[[Drive], bool]) -> Confusion:
        return Confusion.of(np.array([pred(d) for d in ds], bool),
                            np.array([d.driven for d in ds], bool))

    rows = [Row(f"robot limits, chosen on the training half ({_describe(chosen)})",
                conf(train, lambda d: keeps_limits(d.features, chosen)),
                conf(held, lambda d: keeps_limits(d.features, chosen)))]
    if choose:
        rows.append(Row(f"robot limits as given ({_describe(robot)})",
                        conf(train, lambda d: keeps_limits(d.features, robot)),
                        conf(held, lambda d: keeps_limits(d.features, robot))))
    for s in SLOPE_LIMITS:
        rows.append(Row(f"blanket point slope <= {s:g} deg",
                        conf(train, functools.partial(_within, s)),
                        conf(held, functools.partial(_within, s))))
    tc = conf(train, lambda d: keeps_limits(d.features, chosen))
    tpc = conf([d for d in train if d.kind == "path"], lambda d: keeps_limits(d.features, chosen))
    if not choose:
        rule = "none (the given limits)"
    elif confidence is None:
        rule = "the largest recall at a training precision of at least 99 %"
    else:
        rule = (f"the largest recall whose training precision's one-sided {100 * confidence:g} % "
                "lower confidence bound (Clopper-Pearson) is at least 99 %")
    if choose and path_precision is not None:
        rule += f", and at least {100 * path_precision:g} % on the training path pieces alone"
    bound = (lambda c: precision_lower_bound(c.tp, c.tp + c.fp, confidence or 0.95)
             if c.tp + c.fp else math.nan)
    meta = {
        "choice rule": rule,
        "chosen on training": (
            f"precision {_pct(tc.precision)} ({tc.tp} of {tc.tp + tc.fp}; "
            f"{100 * (confidence or 0.95):g} % lower bound {_pct(bound(tc), 2)}), recall {_pct(tc.recall)}; "
            f"path pieces {_pct(tpc.precision)} ({tpc.tp} of {tpc.tp + tpc.fp}; lower bound "
            f"{_pct(bound(tpc), 2)})"),
        "date": datetime.datetime.now(datetime.timezone.utc).strftime("%Y-%m-%d %H:%M UTC"),
        "machine": f"{platform.machine()}, {os.cpu_count()} cores, {platform.system()}",
        "roughplan": _native.__version__,
    }
    return CheckReport(all_drives, chosen, robot, rows, [s for s, _ in plan], skipped, seed,
                       mismatches, time.perf_counter() - t0, meta, history)


def _within(limit: float, d: "Drive") -> bool:
    return bool(d.within_slope[limit])


def _describe(r: Robot) -> str:
    return (f"roll {r.max_roll_deg:g}, pitch up {r.max_pitch_up_deg:g}, pitch down "
            f"{r.max_pitch_down_deg:g} deg, step {r.max_step:g} m, clearance {r.min_clearance:g} m")


def load_robot_config(path: str) -> Robot:
    """A :class:`roughplan.Robot` from a TOML file of its fields (any subset; the others keep
    their defaults), at the top level or under a ``[robot]`` table. Unknown keys and
    non-numbers are a ValueError naming them."""
    try:
        import tomllib  # Python 3.11+
    except ImportError:  # pragma: no cover - older Pythons
        import tomli as tomllib  # type: ignore[no-redef,import-not-found]
    with open(path, "rb") as fh:
        try:
            data = tomllib.load(fh)
        except tomllib.TOMLDecodeError as e:
            raise ValueError(f"{path}: not valid TOML: {e}") from None
    if set(data) == {"robot"} and isinstance(data["robot"], dict):
        data = data["robot"]
    known = set(Robot().to_dict())
    unknown = sorted(set(data) - known)
    if unknown:
        raise ValueError(f"{path}: unknown robot key(s) {unknown}; expected some of {sorted(known)}")
    kw: Dict[str, float] = {}
    for k, v in data.items():
        if isinstance(v, bool) or not isinstance(v, (int, float)):
            raise ValueError(f"{path}: {k} = {v!r}: expected a number")
        kw[k] = float(v)
    try:
        return Robot(**kw)
    except ValueError as e:
        raise ValueError(f"{path}: {e}") from None
