"""What an episode's reset costs, with and without randomisation: ``env.reset()`` of every dm_control task
as it is, with ``randomize=0.2`` (every mass, inertia, length, stiffness and damping drawn again, which
loads the plant with the drawn parameters: its MjSpec edited and recompiled, and the physics reloaded from
the new model), and with observation and action noise as well.

    .venv/bin/python benchmarks/reset.py [--resets 30]

Each contender resets the same task ``resets`` times in a row, round after round interleaved with the
others, and the best round counts (this VM's speed drifts). The compile alone (``dynmodels.load`` with the
drawn values) is timed too, to say where a randomised reset's time goes. It reports and never asserts.
benchmarks/run.py calls ``run`` and ``report``; docs/environments.md quotes the numbers.
"""

from __future__ import annotations

import argparse
import os
import time

ROUNDS = 5
ROBUST = {"randomize": 0.2, "obs_noise": 0.01, "action_noise": 0.05}


def _per_reset(env, resets: int) -> float:
    t0 = time.perf_counter()
    for _ in range(resets):
        env.reset()
    return (time.perf_counter() - t0) / resets


def _per_load(name: str, params: dict, resets: int) -> float:
    import dynmodels

    t0 = time.perf_counter()
    for _ in range(resets):
        dynmodels.load(name, **params)
    return (time.perf_counter() - t0) / resets


def run(resets: int = 30) -> dict:
    """Seconds a reset (best of ``ROUNDS`` interleaved rounds of ``resets`` resets) of every task: plain,
    randomised, randomised with noise; and one load of the plant with drawn parameters."""
    from dynmodels import suite

    machine = {"cpus": os.cpu_count(), "loadavg_before": " ".join(f"{x:.2f}" for x in os.getloadavg())}
    tasks = {}
    for domain, task in suite.ALL_TASKS:
        envs = {"plain": suite.load(domain, task, task_kwargs={"random": 0}),
                "randomize 0.2": suite.load(domain, task, task_kwargs={"random": 0, "randomize": 0.2}),
                "randomize + noise": suite.load(domain, task, task_kwargs={"random": 0, **ROBUST})}
        envs["randomize 0.2"].reset()
        drawn = dict(envs["randomize 0.2"].task.drawn)
        best = dict.fromkeys([*envs, "load alone"], float("inf"))
        for _ in range(ROUNDS):
            for name, env in envs.items():
                best[name] = min(best[name], _per_reset(env, resets))
            best["load alone"] = min(best["load alone"], _per_load(domain, drawn, resets))
        tasks[f"{domain}-{task}"] = best
    machine["loadavg_after"] = " ".join(f"{x:.2f}" for x in os.getloadavg())
    return {"machine": machine, "resets": resets, "rounds": ROUNDS, "seconds": tasks}


def report(res: dict) -> str:
    """The table of ``run``'s numbers, in milliseconds a reset."""
    m = res["machine"]
    head = ["plain", "randomize 0.2", "randomize + noise", "load alone"]
    lines = [f"reset: ms per env.reset(), best of {res['rounds']} rounds of {res['resets']}; {m['cpus']} CPUs, load "
             f"average {m['loadavg_before']} before / {m['loadavg_after']} after",
             f"{'task':28}" + "".join(f"{h:>19}" for h in head)]
    for task, s in res["seconds"].items():
        lines.append(f"{task:28}" + "".join(f"{1e3 * s[h]:19.2f}" for h in head))
    return "\n".join(lines)


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--resets", type=int, default=30)
    print(report(run(parser.parse_args().resets)))
