"""The batched reference against a loop of single references (issue 10): B = 256 runs x 1000 steps.

For each plant, random initial states in its ordinary range (``dynmodels.check.spec(plant).sample``, the
derivative check's box) and per-run inputs; the batched ``plant.reference(x0=(B, n), u=...)`` against 256
single ``plant.reference`` calls on the same runs, each side the best of ``rounds`` interleaved repeats
(like benchmarks/run.py's ``best_per_call``). The goal: the batch at least 20x faster. It reports and
never asserts.

- pendulum (nonlinear, DOP853): u = None, free swings from |theta| <= pi, |theta_dot| <= 4 rad/s;
- cartpole (nonlinear, DOP853, Coulomb friction): each run pushed by a constant u = mu_c sign(x_dot0),
  which balances the friction so that the cart keeps sliding (the book's sign(x_dot) has no sticking
  phase, and a stack takes the smallest step any run needs); a (B, N, 1) input array;
- machine_tool (linear: the exact zero-order hold): random inputs in its box at every step, (B, N, 1).

"max diff" is max |batched - single| over all runs, samples and states; "single err" is the single
reference's own error scale: max |single - tight| over the first ``ERROR_RUNS`` - 1 runs and the run of
the largest difference, where tight is DOP853 at rtol = atol = 3e-14 ("batched err": the same for the
batch's rows; for the linear plant tight is DOP853 against the exact hold, so it bounds DOP853's error).

Run standalone: ``.venv/bin/python benchmarks/reference_batch.py``; benchmarks/run.py calls ``run`` and
``report``.
"""

from __future__ import annotations

import sys
import time
from pathlib import Path

import numpy as np

if __package__ in (None, ""):  # standalone: the checkout's dynmodels, not an installed one
    sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

import dynmodels  # noqa: E402
from dynmodels import reference  # noqa: E402
from dynmodels.check import spec  # noqa: E402

BATCH = 256
STEPS = 1000
GOAL = 20.0  # the batched reference >= 20x faster than the loop of single calls
ERROR_RUNS = 4
TIGHT = 3e-14  # above scipy's rtol floor of 100 eps
SEED = 10


def _case(name: str, rng: np.random.Generator) -> tuple:
    """(plant, X0 (B, n), u, t_final) of one plant's benchmark."""
    plant = dynmodels.load(name)
    X0, U = spec(plant).sample(rng, BATCH)
    if name == "pendulum":
        u = None
    elif name == "cartpole":
        push = plant.params["mu_c"] * np.sign(X0[:, 3])  # balances the friction: the cart keeps sliding
        u = np.repeat(push[:, None, None], STEPS, axis=1)
    else:
        box = np.asarray(spec(plant).input_box)
        u = rng.uniform(-1, 1, (BATCH, STEPS, len(plant.inputs))) * box
    return plant, X0, u, STEPS * plant.dt


def _single_u(u, i):
    return None if u is None else u[i]


def bench(name: str, rounds: int, rng: np.random.Generator) -> dict:
    plant, X0, u, t_final = _case(name, rng)

    def batched():
        return plant.reference(x0=X0, t_final=t_final, u=u)

    def loop():
        return [plant.reference(x0=X0[i], t_final=t_final, u=_single_u(u, i)) for i in range(BATCH)]

    batch, singles = batched(), loop()  # warm-up (first-call caches: the hold's matrices, scipy's import)
    best = {"batched": float("inf"), "loop": float("inf")}
    for _ in range(rounds):
        for label, fn in (("batched", batched), ("loop", loop)):
            t = time.perf_counter()
            fn()
            best[label] = min(best[label], time.perf_counter() - t)
    diffs = [float(np.abs(batch.x[i] - s.x).max()) for i, s in enumerate(singles)]
    err = batch_err = 0.0
    for i in {*range(ERROR_RUNS - 1), int(np.argmax(diffs))}:  # and the run of the largest difference
        tight = reference.integrate(plant, X0[i], t_final, _single_u(u, i), None, 0.0, rtol=TIGHT, atol=TIGHT)
        err = max(err, float(np.abs(singles[i].x - tight.x).max()))
        batch_err = max(batch_err, float(np.abs(batch.x[i] - tight.x).max()))
    return {"plant": name, "batch": BATCH, "steps": STEPS, "integrator": batch.meta["integrator"],
            "batched_s": best["batched"], "loop_s": best["loop"], "speedup": best["loop"] / best["batched"],
            "goal": GOAL, "meets": best["loop"] / best["batched"] >= GOAL, "max_diff": max(diffs), "single_err": err,
            "batched_err": batch_err,
            "max_abs_x": float(np.abs(batch.x).max())}


def run(rounds: int = 3) -> dict:
    """The benchmark of each plant: {"cases": [per-plant dicts], "rounds": rounds}."""
    rng = np.random.default_rng(SEED)
    return {"rounds": rounds, "cases": [bench(name, rounds, rng) for name in ("pendulum", "cartpole", "machine_tool")]}


def report(res: dict) -> str:
    """A small text table of ``run``'s result."""
    head = ("plant", "B", "steps", "integrator", "batched s", "loop s", "speed-up", "goal", "meets",
            "max diff", "single err", "batched err", "max |x|")
    rows = [(c["plant"], str(c["batch"]), str(c["steps"]), c["integrator"], f"{c['batched_s']:.3f}",
             f"{c['loop_s']:.2f}", f"{c['speedup']:.0f}x", f">= {c['goal']:g}x",
             "meets" if c["meets"] else "below goal", f"{c['max_diff']:.2e}", f"{c['single_err']:.2e}",
             f"{c['batched_err']:.2e}", f"{c['max_abs_x']:.3g}") for c in res["cases"]]
    widths = [max(len(r[i]) for r in [head, *rows]) for i in range(len(head))]
    lines = [f"batched reference vs a loop of single references (best of {res['rounds']} interleaved rounds)",
             "  ".join(h.ljust(w) for h, w in zip(head, widths)), "  ".join("-" * w for w in widths)]
    lines += ["  ".join(v.ljust(w) for v, w in zip(r, widths)) for r in rows]
    return "\n".join(lines)


if __name__ == "__main__":
    print(report(run()))
