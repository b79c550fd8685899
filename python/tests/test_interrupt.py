"""Ctrl-C stops every long native call: a subprocess runs one call that would take many
seconds, gets SIGINT while inside it, and must raise KeyboardInterrupt and exit promptly.

The latency measured from the signal to the process's exit (including the interpreter's
shutdown) is printed with ``pytest -s``; the bound asserted is generous because the machine
may be busy: the native side polls within milliseconds and the calling thread every 50 ms."""

import os
import signal
import subprocess
import sys
import textwrap
import time

import pytest

SETUP = textwrap.dedent("""\
    import sys, time
    import numpy as np
    import roughplan as rp
    kind = sys.argv[1]
    if kind in ("dijkstra", "astar", "cost_to_come"):
        big = rp.Terrain.synthetic("hills", size=(200.0, 200.0), resolution=0.1, seed=0)   # 2001 x 2001
    flat = rp.Terrain.synthetic("flat", size=(100.0, 100.0), resolution=0.5)
    snake = np.array([[x, y] for i, y in enumerate(np.arange(5.0, 96.0, 5.0))
                      for x in ((5.0, 95.0) if i % 2 == 0 else (95.0, 5.0))])
    calls = {
        "dijkstra": lambda: rp.dijkstra(big, (-99, -99), (99, 99), metric=rp.Slope()),
        "astar": lambda: rp.astar(big, (-99, -99), (99, 99), metric=rp.Slope()),
        "cost_to_come": lambda: rp.cost_to_come(big, (-99, -99), metric=rp.Slope()),
        "rrt_star": lambda: rp.rrt_star(flat, (10, 10), (90, 90), iterations=50_000_000),
        "rrt_star_time": lambda: rp.rrt_star(flat, (10, 10), (90, 90), iterations=0, time_budget=60.0),
        "rrt_star_batch": lambda: rp.rrt_star_batch(flat, (10, 10), (90, 90), seeds=[0, 1, 2, 3],
                                                    iterations=50_000_000, threads=2),
        "simulate": lambda: rp.simulate(flat, snake, max_time=100_000.0),
        "simulate_batch": lambda: rp.simulate_batch(flat, [snake, snake[::-1]], max_time=100_000.0, threads=2),
        "rrt_star_batch_progress": lambda: rp.rrt_star_batch(flat, (10, 10), (90, 90), seeds=[0, 1, 2, 3],
                                                             iterations=50_000_000, threads=2, progress=True),
        "simulate_batch_progress": lambda: rp.simulate_batch(flat, [snake, snake[::-1], snake], max_time=100_000.0,
                                                             threads=2, progress=True),
    }
    call = calls[kind]
    print("ready", flush=True)
    t0 = time.perf_counter()
    try:
        call()
        print(f"finished in {time.perf_counter() - t0:.1f} s", flush=True)
    except KeyboardInterrupt:
        print("KeyboardInterrupt", flush=True)
""")

CALLS = ["dijkstra", "astar", "cost_to_come", "rrt_star", "rrt_star_time", "rrt_star_batch", "simulate",
         "simulate_batch", "rrt_star_batch_progress", "simulate_batch_progress"]

#: Generous bound on signal-to-exit, seconds (the target is 0.5 s; the machine may be busy).
BOUND = 2.0


def _interrupt(cmd, wait_for, after=0.5, stream="stdout", timeout=120):
    """Starts cmd, waits for a line containing wait_for on the given stream, sleeps `after`,
    sends SIGINT; returns (exit code, stdout, stderr, seconds from the signal to the exit)."""
    p = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    source = p.stdout if stream == "stdout" else p.stderr
    seen = []
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        line = source.readline()
        if not line:
            break
        seen.append(line)
        if wait_for in line:
            break
    else:
        p.kill()
        pytest.fail(f"no {wait_for!r} within {timeout} s: {''.join(seen)}")
    time.sleep(after)
    assert p.poll() is None, "the call finished before the signal: make the workload longer"
    t0 = time.monotonic()
    p.send_signal(signal.SIGINT)
    out, err = p.communicate(timeout=60)
    latency = time.monotonic() - t0
    return p.returncode, "".join(seen if stream == "stdout" else []) + out, \
        "".join(seen if stream == "stderr" else []) + err, latency


@pytest.mark.parametrize("kind", CALLS)
def test_sigint_stops_the_call_with_keyboard_interrupt(kind):
    code, out, err, latency = _interrupt([sys.executable, "-c", SETUP, kind], "ready", after=0.7)
    print(f"\n{kind}: SIGINT to exit {latency:.3f} s")
    assert "KeyboardInterrupt" in out, (out, err)
    assert "finished" not in out
    assert code == 0, err
    assert latency < BOUND, f"{kind} took {latency:.2f} s to stop"


def test_reproduce_exits_130_with_one_line_and_keeps_existing_files(tmp_path):
    out = tmp_path / "out"
    out.mkdir()
    (out / "table1.md").write_text("from an earlier run\n")
    cmd = [sys.executable, "-m", "roughplan.cli", "reproduce", "--iterations", "3000000", "--runs", "2",
           "--no-simulate", "--out", str(out)]
    code, _, err, latency = _interrupt(cmd, "Fig. 7/8: RRT*", after=1.0, stream="stderr")
    print(f"\nreproduce: SIGINT to exit {latency:.3f} s")
    assert code == 130, err
    assert err.rstrip().splitlines()[-1].split("\r")[-1].strip() == "roughplan: interrupted", err
    assert "Traceback" not in err
    assert latency < BOUND
    assert (out / "table1.md").read_text() == "from an earlier run\n"
    assert not [n for n in os.listdir(out) if n.endswith(".tmp")]


def test_an_uninterrupted_call_from_a_thread_is_unaffected():
    """Signal handlers run only on the main thread: from another thread the call just runs,
    and gives the same result as from the main thread."""
    import threading

    import roughplan as rp

    t = rp.Terrain.synthetic("hills", size=(20.0, 20.0), resolution=0.5, seed=3)
    main = rp.rrt_star(t, (-8, -8), (8, 8), iterations=2000, seed=4)
    got = {}
    th = threading.Thread(target=lambda: got.update(r=rp.rrt_star(t, (-8, -8), (8, 8), iterations=2000, seed=4)))
    th.start()
    th.join()
    assert got["r"].cost == main.cost and (got["r"].path == main.path).all()
