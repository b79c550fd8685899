"""Where the CPU of a sweep goes, per engine: the jobs' own CPU and everything else.

The sweep of benches/bench_engines.py (256 jobs of 10k-iteration RRT* on Hills, one seed per
job) runs on the in-process engine (1 and 2 threads) and on the Dask LocalCluster that
`--dask local:N` starts (`bench.local_cluster`, 1 and 2 workers), round after round. Around
each run the script reads the CPU time (user + system) of this process and of every process
it started (the Dask worker processes), and each job's own CPU time in the thread that ran
it (`time.thread_time()` around `bench.run_job`, in this process or, installed with
`client.run`, in each worker). "Other" is the difference: storing the results, the engine's
Python, and for Dask the client, the scheduler, the nannies (all three in this process), the
workers' event loops, heartbeats and (de)serialisation. CPU time does not depend on how busy
the machine is the way wall time does, so these figures can be compared across loads (not
perfectly: a loaded machine's caches make every instruction a little dearer).

It also reads the CPU an idle cluster burns per second (its housekeeping), and the CPU of
this process's threads by name (client, scheduler and nanny event loops, the main thread).

    python benches/engine_cpu.py [--jobs 256] [--iterations 10000] [--rounds 3] [--idle 5]
        [--variant NAME=KEY:VALUE,KEY:VALUE ...] [--workers 1,2] [--chunk K] [--no-inprocess]

On Linux it also reads, for each job, how long its thread was runnable but waiting for a core
(the scheduler's run-queue time, /proc/thread-self/schedstat): a job's wall time is its CPU
time plus that wait (plus anything it blocked on), so the last column tells whether an
engine's jobs ran slower because they needed more CPU or because other threads held the
cores. (The kernel books a wait when the thread gets a core back, so a wait that began just
before a job can be booked to it: good for sums over many jobs of milliseconds or more, not
for one short job.)

A variant is a LocalCluster made under extra Dask configuration (for instance
`--variant amm-off=distributed.scheduler.active-memory-manager.start:False`), or the special
key `nanny:False`; the variants run alongside the default `local_cluster` in each round.
"""

from __future__ import annotations

import argparse
import os
import statistics
import sys
import tempfile
import threading
import time
from typing import Any, Dict, List, Tuple

import psutil  # type: ignore[import-untyped]  # installed with distributed (the dask extra)

from roughplan import bench

# The sweep of bench_engines.py (this script is run from benches/, beside it).
from bench_engines import HILLS  # noqa: E402


def install_timer() -> int:
    """Wraps bench.run_job (and run_jobs, to count chunks) in this process so that each job's
    thread CPU time is recorded. Shipped by value to Dask workers with client.run."""
    import time as _time

    import roughplan.bench as b

    if not hasattr(b, "_cpu_log"):
        b._cpu_log = []  # type: ignore[attr-defined]
        b._cpu_tasks = [0]  # type: ignore[attr-defined]
        job, jobs = b.run_job, b.run_jobs

        def waited() -> float:
            # Linux: the seconds this thread has been runnable but waiting for a core.
            try:
                with open("/proc/thread-self/schedstat") as f:
                    return int(f.read().split()[1]) / 1e9
            except (OSError, ValueError, IndexError):
                return 0.0

        def run_job(j: Any, data: Any) -> Any:
            t, w, q = _time.thread_time(), _time.perf_counter(), waited()
            r = job(j, data)
            b._cpu_log.append((_time.thread_time() - t, _time.perf_counter() - w,  # type: ignore[attr-defined]
                               waited() - q))
            return r

        def run_jobs(js: Any, data: Any) -> Any:
            b._cpu_tasks[0] += 1  # type: ignore[attr-defined]
            return jobs(js, data)

        b.run_job = run_job  # type: ignore[assignment]
        b.run_jobs = run_jobs  # type: ignore[assignment]
    return os.getpid()


def take_timer() -> Tuple[float, int, int, float, float]:
    """The jobs' CPU seconds, jobs and chunks recorded since the last call, and the jobs' wall
    seconds and the seconds of it they waited for a core (runnable, not running)."""
    import roughplan.bench as b

    log, tasks = b._cpu_log, b._cpu_tasks[0]  # type: ignore[attr-defined]
    out = (sum(x[0] for x in log), len(log), tasks, sum(x[1] for x in log), sum(x[2] for x in log))
    log.clear()
    b._cpu_tasks[0] = 0  # type: ignore[attr-defined]
    return out


def cpu(p: psutil.Process) -> float:
    t = p.cpu_times()
    return t.user + t.system


def tree_cpu() -> Dict[int, float]:
    me = psutil.Process()
    out = {me.pid: cpu(me)}
    for c in me.children(recursive=True):
        try:
            out[c.pid] = cpu(c)
        except psutil.Error:
            pass
    return out


def thread_cpu() -> Dict[str, float]:
    names = {t.native_id: t.name for t in threading.enumerate()}
    out: Dict[str, float] = {}
    for t in psutil.Process().threads():
        name = names.get(t.id, "other")
        out[name] = out.get(name, 0.0) + t.user_time + t.system_time
    return out


def make_cluster(n: int, settings: Dict[str, Any]) -> Tuple[Any, Any]:
    import dask.config
    from distributed import Client

    cfg = {k: v for k, v in settings.items() if k != "nanny"}
    kwargs: Dict[str, Any] = {}
    if settings.get("nanny") is False:
        kwargs["nanny"] = False
    with dask.config.set(cfg):
        cluster = bench.local_cluster(n, **kwargs)
        client = Client(cluster)
    return cluster, client


def parse_value(v: str) -> Any:
    low = v.lower()
    if low in ("true", "false"):
        return low == "true"
    if low in ("none", "null"):
        return None
    return v


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--jobs", type=int, default=256)
    ap.add_argument("--iterations", type=int, default=10_000)
    ap.add_argument("--rounds", type=int, default=3)
    ap.add_argument("--idle", type=float, default=5.0, help="seconds of idle cluster to measure (0: none)")
    ap.add_argument("--variant", action="append", default=[])
    ap.add_argument("--no-inprocess", action="store_true")
    ap.add_argument("--workers", default="1,2")
    ap.add_argument("--chunk", type=int, default=None,
                    help="jobs per Dask chunk (default: the engine's sizing); against a large one, "
                         "a small one shows what a chunk costs")
    args = ap.parse_args()

    variants: Dict[str, Dict[str, Any]] = {"local_cluster": {}}
    for v in args.variant:
        name, _, body = v.partition("=")
        variants[name] = {k: parse_value(val) for k, _, val in (kv.partition(":") for kv in body.split(","))}

    load_before = os.getloadavg()
    spec = bench.parse_spec(HILLS.format(jobs=args.jobs, iterations=args.iterations))
    warm = bench.parse_spec(HILLS.format(jobs=2, iterations=10))
    install_timer()

    def run_once(kw: Dict[str, Any], client: Any, s: bench.Spec) -> Dict[str, Any]:
        take_timer()
        if client is not None:
            client.run(take_timer)
        before, threads_before = tree_cpu(), thread_cpu()
        with tempfile.TemporaryDirectory() as d:
            t0 = time.perf_counter()
            recs = bench.run(s, d, progress=False, logs=False, **kw)
            wall = time.perf_counter() - t0
        after, threads_after = tree_cpu(), thread_cpu()
        assert len(recs) == len(bench.expand(s))
        jobs_cpu, njobs, tasks, jobs_wall, jobs_wait = take_timer()
        worker_jobs: Dict[int, float] = {}
        if client is not None:
            pids = client.run(os.getpid)
            for addr, (c, nj, nt, jw, jq) in client.run(take_timer).items():
                worker_jobs[pids[addr]] = c
                jobs_cpu += c
                njobs += nj
                tasks += nt
                jobs_wall += jw
                jobs_wait += jq
        assert njobs == len(recs), (njobs, len(recs))
        me = os.getpid()
        procs = {pid: after[pid] - before.get(pid, 0.0) for pid in after}
        main_other = procs.get(me, 0.0) - (jobs_cpu if client is None else 0.0)
        workers_other = sum(procs.get(pid, 0.0) - c for pid, c in worker_jobs.items())
        thr = {k: threads_after.get(k, 0.0) - threads_before.get(k, 0.0) for k in threads_after}
        return {"wall": wall, "jobs_cpu": jobs_cpu, "jobs": njobs, "tasks": tasks, "total": sum(procs.values()),
                "jobs_wall": jobs_wall, "jobs_wait": jobs_wait,
                "main_other": main_other, "workers_other": workers_other, "threads": thr,
                "costs": [(r["job_key"], r["cost"], r["path"].tobytes()) for r in recs]}

    # One engine alive at a time: a cluster is started for its run (and its idle reading) and
    # closed before the next engine, so that no other cluster's housekeeping is counted.
    engines: List[Tuple[str, Any]] = []
    if not args.no_inprocess:
        engines += [("in-process, 1 thread", 1), ("in-process, 2 threads", 2)]
    for vname in variants:
        for n in (int(x) for x in args.workers.split(",")):
            engines.append((f"Dask {vname}, {n} worker{'s' if n > 1 else ''}", (vname, n)))
    results: Dict[str, List[Dict[str, Any]]] = {k: [] for k, _ in engines}
    idle: Dict[str, List[float]] = {}
    reference = None
    for rnd in range(args.rounds):
        for name, what in (engines if rnd % 2 == 0 else engines[::-1]):
            if isinstance(what, int):
                run_once({"threads": what}, None, warm)
                r = run_once({"threads": what}, None, spec)
            else:
                cluster, client = make_cluster(what[1], variants[what[0]])
                try:
                    client.run(install_timer)
                    run_once({"dask": client}, client, warm)
                    r = run_once({"dask": client, "chunk": args.chunk}, client, spec)
                    if args.idle > 0:
                        before = tree_cpu()
                        time.sleep(args.idle)
                        after = tree_cpu()
                        idle.setdefault(name, []).append(
                            sum(after[p] - before.get(p, 0.0) for p in after) / args.idle)
                finally:
                    client.close()
                    cluster.close()
            if reference is None:
                reference = r["costs"]
            assert r["costs"] == reference, f"{name}: results differ from the first engine's"
            results[name].append(r)
            print(f"round {rnd + 1} {name}: wall {r['wall']:.2f} s, jobs {r['jobs_cpu']:.2f} s CPU, other "
                  f"{r['total'] - r['jobs_cpu']:.3f} s CPU ({r['tasks']} chunks)", file=sys.stderr, flush=True)

    m = statistics.median
    print(f"\n{args.jobs} jobs of {args.iterations}-iteration RRT* on Hills; medians of {args.rounds} rounds; "
          f"{os.cpu_count()} cores; load average (1, 5, 15 min) before: "
          + ", ".join(f"{x:.1f}" for x in load_before) + "; after: "
          + ", ".join(f"{x:.1f}" for x in os.getloadavg()) + "\n")
    print("| engine | wall (s) | CPU in all (s) | in the jobs (s) | other (s) | other per job (ms) "
          "| of which this process (ms) | in the workers (ms) | chunks | a job: CPU, waiting for a core, wall (ms) |")
    print("|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|")
    for name, rs in results.items():
        other = [r["total"] - r["jobs_cpu"] for r in rs]
        n = rs[0]["jobs"]
        print(f"| {name} | {m(r['wall'] for r in rs):.2f} | {m(r['total'] for r in rs):.2f} "
              f"| {m(r['jobs_cpu'] for r in rs):.2f} | {m(other):.3f} | {1000 * m(other) / n:.2f} "
              f"| {1000 * m(r['main_other'] for r in rs) / n:.2f} | {1000 * m(r['workers_other'] for r in rs) / n:.2f} "
              f"| {m(r['tasks'] for r in rs):.0f} | {1000 * m(r['jobs_cpu'] for r in rs) / n:.1f}, "
              f"{1000 * m(r['jobs_wait'] for r in rs) / n:.1f}, {1000 * m(r['jobs_wall'] for r in rs) / n:.1f} |")
    print("\nThis process's threads, CPU per run (s, medians):")
    for name, rs in results.items():
        keys = sorted({k for r in rs for k in r["threads"]})
        parts = [f"{k} {m(r['threads'].get(k, 0.0) for r in rs):.3f}" for k in keys]
        print(f"  {name}: " + ", ".join(p for p in parts if not p.endswith(" 0.000")))
    if idle:
        print("\nIdle cluster, CPU of all its processes (median): "
              + ", ".join(f"{k} {1000 * m(v):.1f} ms/s" for k, v in idle.items()))
    print("results identical (costs and paths, bit for bit) across all engines and rounds: yes")
    return 0


if __name__ == "__main__":
    sys.exit(main())
