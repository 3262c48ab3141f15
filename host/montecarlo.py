"""Monte-Carlo runs: many seeds of one closed loop, batched in C, spread over the cores or a Dask cluster.

Seeds: run i of a batch with seed S has the seed `run_seeds(S, N)[i]` (numpy's SeedSequence(S) state words, so a
batch of N is the first N runs of any larger one); `rmc simulate --seed` with that number repeats it. Each run
draws its own uncertainty, disturbance and noise from its seed (sim/plant.py).

Engines: "c" (the generated step, f64 unless the job names another variant, and the plant in one C loop,
host/closedloop.py; laws with a C variant) and
"python" (rmc.sim.loop.simulate with the Python reference: any law, the oracle). Work is cut into chunks of seeds
(`Job`); `run_job` runs one chunk and is the one code path of every executor: in this process, on a thread pool
over the cores (C engine: the C loop releases the GIL), on a process pool (Python engine), or on a Dask distributed
cluster (`--scheduler local` starts one on this machine, `--scheduler tcp://HOST:PORT` uses a running one). A run's
figures depend on its seed only, never on the chunking or the executor: the same seed gives the same figures bit
for bit on every path.

Statistics leave the unstable runs out (sim/metrics.py's `stability`) and count them.
"""
import concurrent.futures as cf
import math
import multiprocessing
import os
import pickle
import threading
from dataclasses import dataclass, replace

import numpy as np

from rmc.model import contract
from rmc.sim import loop, metrics, stats
from rmc.sim.plantspec import KINEMATIC

ENGINES = ("c", "python")
C_VARIANT = "f64"


def run_seeds(seed, n):
    """The seeds of the n runs of a batch with seed `seed`."""
    return [int(s) for s in np.random.SeedSequence(seed).generate_state(n)]


def default_engine(law):
    return "c" if C_VARIANT in contract.law(law).variants else "python"


@dataclass(frozen=True)
class Job:
    """A chunk of runs: everything one needs, picklable (it travels to processes and Dask workers)."""
    robot: object
    law: str
    trajectory: object
    plant: object = KINEMATIC
    gains: tuple = ()         # ((gain field, value), ...)
    engine: str = "c"
    duration: float = None
    ideal: bool = False
    seeds: tuple = ()
    variant: str = C_VARIANT  # the generated variant the C engine steps


_ENGINES = {}
_LOCK = threading.Lock()


def _engine(job):
    from .closedloop import Engine
    key = pickle.dumps(replace(job, seeds=()))
    with _LOCK:
        if key not in _ENGINES:
            _ENGINES[key] = Engine(job.robot, job.law, job.trajectory, job.plant, job.variant, dict(job.gains),
                                   job.duration, job.ideal)
        return _ENGINES[key]


def run_job(job):
    """The summaries (sim/metrics.py) of the job's runs, in seed order."""
    if job.engine == "c":
        return _engine(job).run(job.seeds)
    out = []
    for seed in job.seeds:
        c = loop.make_controller(job.robot, job.law, None, job.trajectory, dict(job.gains))
        r = loop.simulate(job.robot, c, job.trajectory, duration=job.duration, ideal=job.ideal, seed=seed,
                          plant=job.plant)
        out.append(metrics.summary(r))
    return out


def chunks(job, seeds, workers):
    size = max(1, min(25, math.ceil(len(seeds) / (4 * workers))))
    return [replace(job, seeds=tuple(seeds[k:k + size])) for k in range(0, len(seeds), size)]


def workers_default():
    return len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else os.cpu_count() or 1


def client_for(scheduler):
    """A dask.distributed Client: a new local cluster for "local", else the scheduler at that address."""
    from dask.distributed import Client, LocalCluster
    if scheduler == "local":
        return Client(LocalCluster(n_workers=workers_default(), threads_per_worker=1, processes=True))
    return Client(scheduler)


def run(job, seeds, workers=None, scheduler=None, client=None, progress=None):
    """Summaries of one run per seed (in seed order). scheduler: None, "local" or a Dask address; client: a Dask
    Client to use as it is. progress: None or a callable(done, total)."""
    workers = workers or workers_default()
    parts = chunks(job, list(seeds), workers)
    results, done = [None] * len(parts), 0

    def finished(k, value):
        nonlocal done
        results[k] = value
        done += len(parts[k].seeds)
        if progress:
            progress(done, len(seeds))
    if client is not None or scheduler is not None:
        own = client is None
        client = client or client_for(scheduler)
        try:
            futures = client.map(run_job, parts, pure=False)
            index = {f.key: k for k, f in enumerate(futures)}
            from dask.distributed import as_completed
            for f in as_completed(futures):
                finished(index[f.key], f.result())
        finally:
            if own:
                client.close()
    elif workers == 1 or len(parts) == 1:
        for k, part in enumerate(parts):
            finished(k, run_job(part))
    else:
        pool = (cf.ThreadPoolExecutor(workers) if job.engine == "c" else
                cf.ProcessPoolExecutor(workers, mp_context=multiprocessing.get_context("spawn")))
        with pool:
            futures = {pool.submit(run_job, part): k for k, part in enumerate(parts)}
            for f in cf.as_completed(futures):
                finished(futures[f], f.result())
    return [s for part in results for s in part]


# ---- statistics of a batch -----------------------------------------------------------------------------------------
def counted(summaries):
    """The per-run figures (sim/metrics.py RUN_METRICS) with None for the unstable runs."""
    return [None if s["unstable"] else metrics.run_metrics(s) for s in summaries]


def describe(summaries):
    """{"metrics": {name: {"mean", "std", "ci95"}}, "unstable_runs", "unstable_reasons"} over the stable runs."""
    figs = counted(summaries)
    out = {name: stats.describe([f[name] if f else None for f in figs]) for name in metrics.RUN_METRICS}
    for d in out.values():
        d.pop("n")
    reasons = {}
    for s in summaries:
        if s["unstable"]:
            reasons[s["unstable_reason"]] = reasons.get(s["unstable_reason"], 0) + 1
    return {"metrics": out, "unstable_runs": sum(reasons.values()), "unstable_reasons": reasons}


def compare(a, b):
    """Paired differences a - b per metric, over the seeds where both runs are stable."""
    fa, fb = counted(a), counted(b)
    return {name: stats.paired([x[name] if x and y else None for x, y in zip(fa, fb)],
                               [y[name] if x and y else None for x, y in zip(fa, fb)])
            for name in metrics.RUN_METRICS}


def sweep_rows(by_gain, metric_names=("pos_rms_mm", "orient_rms_rad")):
    """Rows of a gain sweep with intervals, the best gain by mean position RMS, and its paired comparison with
    the neighbouring gains (same seeds): is the optimum real or seed noise?"""
    rows = []
    for g, summaries in by_gain.items():
        d = describe(summaries)
        rows.append({"gain": g, **{m: d["metrics"][m] for m in metric_names}, "unstable_runs": d["unstable_runs"],
                     "runs": len(summaries)})
    ranked = [r for r in rows if r["pos_rms_mm"]["mean"] is not None and r["unstable_runs"] == 0]
    best = min(ranked, key=lambda r: r["pos_rms_mm"]["mean"])["gain"] if ranked else None
    neighbours = []
    gains = list(by_gain)
    if best is not None:
        k = gains.index(best)
        for j in (k - 1, k + 1):
            if 0 <= j < len(gains):
                d = compare(by_gain[gains[j]], by_gain[best])["pos_rms_mm"]
                neighbours.append({"gain": gains[j], "pos_rms_mm_minus_best": d})
    return {"rows": rows, "best_gain_pos": best, "best_vs_neighbours": neighbours}
