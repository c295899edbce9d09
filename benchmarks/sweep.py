"""A parameter sweep four ways (issue 10): ``dynmodels.sweep`` in one process, a plain loop of
``load(...).simulate(...)``, ``dynmodels.sweep(engine="ray")`` on a local Ray cluster of 2 workers, and
the one-process sweep pinned to one core (the per-core rate that Ray's workers multiply).

    .venv/bin/python benchmarks/sweep.py [--rounds 2]

The sweep: the cart-pole at 8 x 8 = 64 points of (l, M), 2000 steps each (t_final 2 s at its 1 ms step)
from its default x0 with a constant push u = 1 N. Each contender builds its own models (MuJoCo's compile
is part of a sweep's cost: ~25 ms a cart-pole point, as long as its 2000 RK4 steps). The
contenders take turns round after round and the best round of each counts. Ray's start-up (``ray.init``
and a first task on each worker, which imports dynmodels) is timed once and reported apart; the sweeps
are checked bit for bit against each other. It reports and never asserts. benchmarks/run.py calls
``run`` and ``report``; docs/sweeps.md quotes the numbers.
"""

from __future__ import annotations

import argparse
import os
import time

import numpy as np

PLANT = "cartpole"
GRID = {"l": np.linspace(0.3, 1.5, 8).tolist(), "M": np.linspace(0.5, 4.0, 8).tolist()}
STEPS = 2000
U = [1.0]
RAY_WORKERS = 2


def _loop():
    """The sweep as a user would write it without dynmodels.sweep: one load and one simulate a point."""
    import dynmodels

    out = {}
    for l in GRID["l"]:
        for M in GRID["M"]:
            plant = dynmodels.load(PLANT, l=l, M=M)
            out[l, M] = plant.simulate(t_final=STEPS * plant.dt, u=U)
    return out


def _start_ray() -> float:
    """Seconds to start a local Ray instance of RAY_WORKERS CPUs and have every worker import dynmodels
    and compile one model (tasks that wait for each other, so that each lands on its own worker)."""
    import ray

    start = time.perf_counter()
    ray.init(num_cpus=RAY_WORKERS, object_store_memory=200 * 2**20, include_dashboard=False,
             log_to_driver=False, configure_logging=False)

    @ray.remote(num_cpus=1)
    def warm(n):
        import dynmodels
        import dynmodels.sweeps  # noqa: F401

        dynmodels.load(PLANT)
        time.sleep(0.5)
        return os.getpid()

    pids = ray.get([warm.remote(i) for i in range(RAY_WORKERS)])
    elapsed = time.perf_counter() - start
    if len(set(pids)) < RAY_WORKERS:
        print(f"note: the warm-up reached {len(set(pids))} of {RAY_WORKERS} workers")
    return elapsed


def _on_one_core(fn):
    """``fn()`` with this process pinned to one core (its affinity mask): simulate_many and the sweep's
    model builds then use one thread, the per-core rate that Ray's workers scale."""
    if not hasattr(os, "sched_setaffinity"):
        return fn()
    cpus = os.sched_getaffinity(0)
    os.sched_setaffinity(0, {min(cpus)})
    try:
        return fn()
    finally:
        os.sched_setaffinity(0, cpus)


def run(rounds: int = 2) -> dict:
    """Seconds of each contender (best of ``rounds`` interleaved rounds), Ray's start-up, the speed-ups and
    whether the three agree bit for bit; the machine's cores and load average before and after."""
    import dynmodels
    from dynmodels import sim
    from dynmodels.sweeps import sweep

    kwargs = dict(t_final=STEPS * dynmodels.load(PLANT).dt, u=U)
    machine = {"cpus": os.cpu_count(), "loadavg_before": " ".join(f"{x:.2f}" for x in os.getloadavg()),
               "simulate_many": hasattr(sim, "simulate_many")}
    startup = _start_ray()
    contenders = {"sweep, one process": lambda: sweep(PLANT, GRID, **kwargs),
                  "loop of load().simulate()": _loop,
                  f"sweep, Ray ({RAY_WORKERS} workers)": lambda: sweep(PLANT, GRID, engine="ray", **kwargs),
                  "sweep, one process on 1 core": lambda: _on_one_core(lambda: sweep(PLANT, GRID, **kwargs))}
    best = dict.fromkeys(contenders, float("inf"))
    last = {}
    for _ in range(rounds):
        for name, fn in contenders.items():
            t = time.perf_counter()
            last[name] = fn()
            best[name] = min(best[name], time.perf_counter() - t)
    import ray

    ray.shutdown()
    local, loop, remote, one_core = last.values()
    same_loop = all(np.array_equal(local["theta"].sel(l=l, M=M).values, tr["theta"])
                    and np.array_equal(local["x_dot"].sel(l=l, M=M).values, tr["x_dot"]) for (l, M), tr in loop.items())
    machine["loadavg_after"] = " ".join(f"{x:.2f}" for x in os.getloadavg())
    names = list(contenders)
    points = len(GRID["l"]) * len(GRID["M"])
    return {"plant": PLANT, "points": points, "steps": STEPS, "rounds": rounds, "seconds": best,
            "ray_startup_s": startup,
            "speedup_over_loop": {n: best[names[1]] / best[n] for n in names},
            "ray_speedup_over_one_process": best[names[0]] / best[names[2]],
            "ray_speedup_over_one_core": best[names[3]] / best[names[2]],
            "identical": {"sweep = loop": bool(same_loop), "ray = one process": bool(remote.identical(local)),
                          "1 core = one process": bool(one_core.identical(local))},
            "machine": machine}


def report(res: dict) -> str:
    """The table of ``run``'s numbers."""
    m = res["machine"]
    lines = [f"sweep: {res['plant']}, {res['points']} points x {res['steps']} steps, best of {res['rounds']} "
             f"rounds; {m['cpus']} CPUs, load average {m['loadavg_before']} before / {m['loadavg_after']} after; "
             f"dynmodels.sim.simulate_many {'used' if m['simulate_many'] else 'absent (a loop of simulate)'}",
             f"{'contender':32} {'seconds':>8} {'ms/point':>9} {'vs loop':>8}"]
    for name, s in res["seconds"].items():
        lines.append(f"{name:32} {s:8.3f} {1e3 * s / res['points']:9.1f} {res['speedup_over_loop'][name]:7.2f}x")
    lines.append(f"Ray over one process: {res['ray_speedup_over_one_process']:.2f}x, over one process on 1 core: "
                 f"{res['ray_speedup_over_one_core']:.2f}x; Ray start-up (ray.init and a first task per worker), "
                 f"not counted above: {res['ray_startup_s']:.2f} s")
    lines.append("bit for bit: " + ", ".join(f"{k} {'yes' if v else 'NO'}" for k, v in res["identical"].items()))
    return "\n".join(lines)


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--rounds", type=int, default=2)
    print(report(run(parser.parse_args().rounds)))
