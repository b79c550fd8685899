"""Progress bars for long work: batches of RRT* runs and of simulated drives, and the paper's
experiment (``roughplan reproduce``).

On a terminal (stderr is a TTY) the bars are drawn by tqdm. Elsewhere (a log file, a pipe, a
notebook's captured stderr, CI) batches print nothing and :class:`StageProgress` prints one
plain line per stage.

The batch functions here are the ones exported as :func:`roughplan.rrt_star_batch` and
:func:`roughplan.simulate_batch`. Without ``progress`` they call the native batch directly
(one call, parallel on rayon). With ``progress`` they call it on consecutive chunks of
``threads`` runs (all cores when None), from the calling thread, and the bar advances after
each chunk; Ctrl-C stops a chunk as it stops the whole batch. The results are the same either
way: a run depends only on its seed (RRT*) or its path (simulation), never on the scheduling.

>>> import roughplan
>>> t = roughplan.Terrain.synthetic("hills", size=(10.0, 10.0), resolution=0.25)
>>> a = roughplan.rrt_star_batch(t, (-4, -4), (4, 4), seeds=[0, 1, 2], iterations=300)
>>> b = roughplan.rrt_star_batch(t, (-4, -4), (4, 4), seeds=[0, 1, 2], iterations=300, progress=True)
>>> [x.cost for x in a] == [y.cost for y in b]
True
"""

from __future__ import annotations

import os
import re
import sys
import time
from typing import IO, Any, Callable, List, Optional, Sequence, Union

from roughplan import _native

#: ``progress`` of the batch functions: False (no bar), True (a tqdm bar on stderr, hidden when
#: stderr is not a terminal) or a callable taking the number of runs just finished (for
#: example a tqdm bar's ``update``, or :meth:`StageProgress.advance`).
ProgressArg = Union[bool, None, Callable[[int], Any]]

_U64_MAX = 2**64 - 1


def is_terminal(stream: Optional[IO[str]] = None) -> bool:
    """Whether ``stream`` (default stderr) is an interactive terminal."""
    stream = sys.stderr if stream is None else stream
    try:
        return bool(stream.isatty())
    except (AttributeError, ValueError, OSError):
        return False


def default_threads() -> int:
    """The number of threads rayon uses by default: ``RAYON_NUM_THREADS`` when set to a whole
    number > 0, else the cores this process may run on."""
    env = os.environ.get("RAYON_NUM_THREADS", "")
    if env.isdigit() and int(env) > 0:
        return int(env)
    try:
        return max(len(os.sched_getaffinity(0)), 1)
    except (AttributeError, OSError):
        return max(os.cpu_count() or 1, 1)


class StageProgress:
    """Progress over stages of counted work, for a long job such as ``roughplan reproduce``.

    On a terminal it is a tqdm bar whose description names the current stage; otherwise one
    line per :meth:`stage` (``[ 12/40  30%  4.1 s] label``) so a log stays short.
    ``enabled=False`` prints nothing.
    """

    def __init__(self, total: int, stream: Optional[IO[str]] = None, enabled: bool = True,
                 desc: str = "roughplan"):
        self.total = max(int(total), 1)
        self.done = 0
        self.stream = sys.stderr if stream is None else stream
        self.enabled = enabled
        self.label = ""
        self.start = time.perf_counter()
        self.bar: Any = None
        if enabled and is_terminal(self.stream):
            from tqdm import tqdm  # type: ignore[import-untyped]

            self.bar = tqdm(total=self.total, file=self.stream, desc=desc, unit="step", dynamic_ncols=True,
                            bar_format="{l_bar}{bar}| {n_fmt}/{total_fmt} [{elapsed}<{remaining}] {postfix}")

    @property
    def interactive(self) -> bool:
        """Whether a live bar is drawn (so it is worth advancing run by run)."""
        return self.bar is not None

    def _line(self) -> str:
        frac = min(self.done / self.total, 1.0)
        elapsed = time.perf_counter() - self.start
        return f"[{self.done:>4}/{self.total} {100 * frac:3.0f}% {elapsed:7.1f} s] {self.label}"

    def stage(self, label: str) -> None:
        """Names the work that follows."""
        self.label = label
        if not self.enabled:
            return
        if self.bar is not None:
            self.bar.set_postfix_str(label, refresh=True)
        else:
            print(self._line(), file=self.stream, flush=True)

    def advance(self, n: int = 1) -> None:
        """Counts ``n`` units of work done (callable from any thread)."""
        n = min(int(n), self.total - self.done)
        if n <= 0:
            return
        self.done += n
        if self.bar is not None:
            self.bar.update(n)

    def callback(self) -> Optional[Callable[[int], None]]:
        """:meth:`advance` when a live bar is drawn (to pass as a batch's ``progress``), else
        None, so that batches run as one native call when nobody watches."""
        return self.advance if self.interactive else None

    def close(self, label: str = "done") -> None:
        """Completes the bar (and prints the last line when not on a terminal)."""
        self.advance(self.total - self.done)
        self.label = label
        if not self.enabled:
            return
        if self.bar is not None:
            self.bar.set_postfix_str(label, refresh=True)
            self.bar.close()
            self.bar = None
        else:
            print(self._line(), file=self.stream, flush=True)


def _reporter(progress: ProgressArg, total: int, desc: str) -> "tuple[Callable[[int], Any], Callable[[], None]]":
    """(advance, close) for a batch's ``progress`` argument."""
    if callable(progress):
        return progress, lambda: None
    from tqdm import tqdm  # type: ignore[import-untyped]

    bar = tqdm(total=total, desc=desc, unit="run", disable=None, file=sys.stderr)
    return bar.update, bar.close


def _in_chunks(
    items: Sequence[Any],
    size: int,
    call: Callable[[List[Any]], List[Any]],
    advance: Callable[[int], Any],
    name: str,
) -> List[Any]:
    """``call`` on consecutive chunks of ``size`` items, from this thread (so that Ctrl-C
    stops the native call within milliseconds), advancing by each chunk's length. A ValueError
    naming ``name[j]`` of a chunk is renamed to the item's index in the whole batch."""
    out: List[Any] = []
    for offset in range(0, len(items), size):
        chunk = list(items[offset:offset + size])
        try:
            out.extend(call(chunk))
        except ValueError as e:
            msg = re.sub(rf"\b{name}\[(\d+)\]", lambda m: f"{name}[{offset + int(m.group(1))}]", str(e))
            raise ValueError(msg) from None
        advance(len(chunk))
    return out


def rrt_star_batch(
    terrain: _native.Terrain,
    start: Any,
    goal: Any,
    *,
    seeds: Optional[Sequence[int]] = None,
    threads: Optional[int] = None,
    progress: ProgressArg = False,
    **options: Any,
) -> List[_native.RrtStarResult]:
    """One RRT* run per seed (default seeds 0..4), in parallel on ``threads`` threads (None:
    all cores); results in seed order, identical whatever the thread count and whether or not
    ``progress`` is shown. ``options`` are :func:`roughplan.rrt_star`'s (``metric``,
    ``limits``, ``iterations``, ...). ``progress``: False, True (a bar on stderr when it is a
    terminal) or a callable given the number of runs just finished.

    With ``time_budget`` a run stops by the clock, so its result depends on the machine's load
    with or without progress.
    """
    if not progress:
        return _native.rrt_star_batch(terrain, start, goal, seeds=seeds, threads=threads, **options)
    seed_list = list(range(5)) if seeds is None else list(seeds)
    for i, s in enumerate(seed_list):
        if isinstance(s, int) and not 0 <= s <= _U64_MAX:
            expected = ">= 0" if s < 0 else f"<= {_U64_MAX}"
            raise ValueError(f"invalid seeds[{i}] = {s}: expected an integer {expected}")
    # every other argument is checked by the native batch itself, on no seeds
    _native.rrt_star_batch(terrain, start, goal, seeds=[], threads=threads, **options)
    advance, close = _reporter(progress, len(seed_list), "RRT*")
    size = threads or default_threads()
    try:
        return _in_chunks(seed_list, size, lambda chunk: _native.rrt_star_batch(
            terrain, start, goal, seeds=chunk, threads=threads, **options), advance, "seeds")
    finally:
        close()


def simulate_batch(
    terrain: _native.Terrain,
    paths: Sequence[Any],
    *,
    threads: Optional[int] = None,
    progress: ProgressArg = False,
    **options: Any,
) -> List[_native.SimResult]:
    """Drives every path (in parallel on ``threads`` threads, None: all cores); results in
    input order, identical whether or not ``progress`` is shown. ``options`` are
    :func:`roughplan.simulate`'s (``robot``, ``controller``, ``dt``, ``max_time``, ...). A path
    that cannot be driven raises ValueError naming its index. ``progress``: False, True (a bar
    on stderr when it is a terminal) or a callable given the number of drives just finished."""
    if not progress:
        return _native.simulate_batch(terrain, paths, threads=threads, **options)
    path_list = list(paths)
    # the options and the thread count are checked by the native batch itself, on no paths
    _native.simulate_batch(terrain, [], threads=threads, **options)
    advance, close = _reporter(progress, len(path_list), "simulate")
    size = threads or default_threads()
    try:
        return _in_chunks(path_list, size, lambda chunk: _native.simulate_batch(
            terrain, chunk, threads=threads, **options), advance, "paths")
    finally:
        close()
