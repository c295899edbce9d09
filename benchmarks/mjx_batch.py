"""MJX against the C engine: ``simulate(x0=(B, n), u=(B, N, m), engine="mjx")`` against the same batch on
``engine="c"`` (``mujoco.rollout`` on a pool of every core), for every plugin-free MuJoCo plant.

    .venv/bin/python benchmarks/mjx_batch.py [--plants pendulum ...] [--batch 256] [--steps 1000]

Both contenders run the same B x N batch (x0 around the check run's, the check spec's smooth sine scaled
per run), round after round interleaved, and the best round counts (this VM's speed drifts); MJX's first
call, which traces and compiles the batch for its shapes, is timed on its own. Each round's MJX result is
compared with C's (the largest relative difference is reported beside the speed). The device is JAX's
default one, named in the report: a CPU here; the same script measures a GPU when one is lent. It reports
and never asserts. benchmarks/run.py calls ``run`` and ``report``; docs/jax.md quotes the numbers.
"""

from __future__ import annotations

import argparse
import os
import time

import numpy as np

ROUNDS = 3


def _batch(p, batch: int, steps: int):
    from dynmodels import check
    from dynmodels.checkspec import CheckSpec

    spec = check.spec(p)
    rng = np.random.default_rng(0)
    X0 = spec.x0() + 0.05 * rng.uniform(-1, 1, (batch, len(p.states))) * np.asarray(spec.state_box)
    t = p.grid(steps * p.dt)
    return X0, CheckSpec.input(spec, t)[None] * rng.uniform(0.5, 1.0, (batch, 1, 1))


def run(plants=None, batch: int = 256, steps: int = 1000) -> dict:
    """Steps/s (B x N over the best round's seconds) of each plant's batch on MJX and on C, MJX's first
    call (trace and compile included), and the largest relative difference between the two."""
    import jax

    import dynmodels
    from dynmodels import MujocoPlant

    names = [n for n in dynmodels.names() if issubclass(dynmodels.plants.plant_class(n), MujocoPlant)
             and not dynmodels.plants.plant_class(n).uses_plugins]
    names = [n for n in names if not plants or n in plants]
    device = jax.devices()[0]
    machine = {"cpus": os.cpu_count(), "device": f"{device.platform}: {device.device_kind}",
               "loadavg_before": " ".join(f"{x:.2f}" for x in os.getloadavg())}
    rows = {}
    for name in names:
        p = dynmodels.load(name)
        X0, U = _batch(p, batch, steps)
        t_final = steps * p.dt
        t0 = time.perf_counter()
        first = p.simulate(x0=X0, t_final=t_final, u=U, engine="mjx")
        first_s = time.perf_counter() - t0
        best = {"c": float("inf"), "mjx": float("inf")}
        diff = 0.0
        for _ in range(ROUNDS):
            out = {}
            for engine in best:
                t0 = time.perf_counter()
                out[engine] = p.simulate(x0=X0, t_final=t_final, u=U, engine=engine)
                best[engine] = min(best[engine], time.perf_counter() - t0)
            diff = max(diff, float((np.abs(out["mjx"].x - out["c"].x) / np.maximum(1.0, np.abs(out["c"].x))).max()))
        del first
        rows[name] = {"first_mjx_s": first_s, "c_s": best["c"], "mjx_s": best["mjx"],
                      "c_steps_per_s": batch * steps / best["c"], "mjx_steps_per_s": batch * steps / best["mjx"],
                      "mjx_vs_c": best["c"] / best["mjx"], "max_rel_diff": diff}
        print(f"bench: mjx {name}: {rows[name]['mjx_vs_c']:.3f}x C", flush=True)
    machine["loadavg_after"] = " ".join(f"{x:.2f}" for x in os.getloadavg())
    return {"machine": machine, "batch": batch, "steps": steps, "rounds": ROUNDS, "plants": rows}


def report(res: dict) -> str:
    """The table of ``run``'s numbers."""
    m = res["machine"]
    lines = [f"mjx_batch: simulate(engine='mjx') vs engine='c' (mujoco.rollout, {m['cpus']} threads), batch "
             f"{res['batch']} x {res['steps']} steps, best of {res['rounds']} rounds; JAX device {m['device']}; "
             f"load average {m['loadavg_before']} before / {m['loadavg_after']} after",
             f"{'plant':20}{'C Msteps/s':>12}{'MJX Msteps/s':>14}{'MJX vs C':>10}{'first MJX call':>16}"
             f"{'max rel diff':>14}"]
    for name, r in res["plants"].items():
        lines.append(f"{name:20}{r['c_steps_per_s'] / 1e6:12.3f}{r['mjx_steps_per_s'] / 1e6:14.3f}"
                     f"{r['mjx_vs_c']:9.3f}x{r['first_mjx_s']:15.1f}s{r['max_rel_diff']:14.2g}")
    return "\n".join(lines)


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--plants", nargs="*")
    parser.add_argument("--batch", type=int, default=256)
    parser.add_argument("--steps", type=int, default=1000)
    args = parser.parse_args()
    print(report(run(args.plants, args.batch, args.steps)))
