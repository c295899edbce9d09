"""Classical controllers that prove each dm_control task: designed from the plant's own model, they must
score well where doing nothing and acting at random do not.

``policy(plant, task, env)`` returns ``policy(time_step) -> action`` (normalised to [-1, 1], as the
task's action spec) for a task of ``dynmodels.suite``; each domain module designs its own in
``baseline(task, env)`` (LQR from ``Plant.ss`` through python-control for balancing, holding and
positioning, energy shaping for swing-up, skyhook damping for ride comfort, ...). ``evaluate`` runs a
policy over seeded episodes; ``compare`` puts the baseline beside the zero action and uniform random
actions (``dynmodels baselines``). With ``randomize`` every mass, inertia, length, stiffness and damping
of the plant is drawn +-width each episode (the task's ``randomize``), while each baseline stays designed
on the nominal plant (it is built before the first episode draws): that row measures its robustness.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import asdict, dataclass

import numpy as np

from . import suite
from .errors import InputError, UnknownPlantError
from .params import closest
from .suite.control import set_point_lqr  # noqa: F401  (public here too: the domains' shared LQR design)

SEEDS = tuple(range(10))
POLICIES = ("baseline", "zero", "random")


def task_name(plant: str, task: str) -> str:
    """A task as ``dynmodels baselines --tasks`` takes it and ``table`` prints it.

    Parameters
    ----------
    plant, task : str
        The domain and the task of dynmodels.suite.

    Returns
    -------
    str
        ``"DOMAIN-TASK"``, one spelling for input and output.

    Examples
    --------
    >>> task_name("cartpole", "balance")
    'cartpole-balance'
    """
    return f"{plant}-{task}"


def select(names, field: str = "tasks") -> tuple[tuple[str, str], ...]:
    """The (domain, task) pairs of dynmodels.suite.ALL_TASKS that ``names`` picks, in suite order.

    Parameters
    ----------
    names : iterable of str
        Domains (``"cartpole"``: all its tasks) or tasks as ``task_name`` spells them (``"cartpole-balance"``).
    field : str
        What an error message calls ``names`` (the CLI: ``"--tasks"``).

    Returns
    -------
    tuple of (str, str)
        The selected (domain, task) pairs, each once.

    Raises
    ------
    InputError
        A name that is neither a domain nor a task, with the closest names (``did you mean``) and the choices.

    Examples
    --------
    >>> select(["mass_spring_damper"])
    (('mass_spring_damper', 'hold'),)
    """
    domains = sorted({d for d, _ in suite.ALL_TASKS})
    tasks = [task_name(d, t) for d, t in suite.ALL_TASKS]
    wanted = [names] if isinstance(names, str) else list(names)
    for name in wanted:
        if name not in domains and name not in tasks:
            raise InputError(f"{field}: unknown task {name!r}{closest(str(name), domains + tasks)}; give a domain "
                             f"({', '.join(domains)}) or DOMAIN-TASK ({', '.join(tasks)})")
    return tuple((d, t) for d, t in suite.ALL_TASKS if d in wanted or task_name(d, t) in wanted)


def _domain(plant: str):
    if plant not in suite.DOMAINS:
        raise UnknownPlantError(f"no dm_control domain {plant!r}; domains: {', '.join(sorted(suite.DOMAINS))}")
    return suite.DOMAINS[plant]


def policy(plant: str, task: str, env) -> Callable:
    """The classical baseline of ``task`` on ``plant`` for the environment ``env`` (built by
    ``dynmodels.suite.load``): a callable time_step -> normalised action."""
    return _domain(plant).baseline(task, env)


def zero_policy(env) -> Callable:
    zero = np.zeros(env.action_spec().shape)
    return lambda time_step: zero


def random_policy(env, seed: int) -> Callable:
    spec = env.action_spec()
    rng = np.random.default_rng(seed)
    return lambda time_step: rng.uniform(spec.minimum, spec.maximum)


def episode(env, act: Callable) -> np.ndarray:
    """The rewards of one episode of ``env`` (already built and seeded) under ``act``."""
    time_step = env.reset()
    rewards = []
    while not time_step.last():
        time_step = env.step(act(time_step))
        rewards.append(time_step.reward)
    return np.asarray(rewards, dtype=float)


@dataclass(frozen=True)
class Score:
    """The mean per-step reward of a policy on a task over seeded episodes, and its spread over seeds."""

    plant: str
    task: str
    policy: str
    mean: float
    std: float
    episodes: int
    randomize: float = 0.0  # the relative half-width of every mass, length, stiffness and damping; 0: nominal


def evaluate(plant: str, task: str, which: str = "baseline", seeds=SEEDS, randomize: float = 0.0) -> Score:
    """The per-step reward of ``which`` ("baseline", "zero" or "random") on ``task``, one episode per seed
    (the task's random initial state, its drawn parameters and the random policy all seeded by it).
    ``randomize``: the task's ``randomize`` width for every mass, inertia, length, stiffness and damping
    (0: the nominal plant); the baseline is designed on the nominal plant either way."""
    if which not in POLICIES:
        raise InputError(f"policy must be one of {', '.join(POLICIES)}, got {which!r}")
    means = []
    for seed in seeds:
        kwargs = {"random": seed, **({"randomize": randomize} if randomize else {})}
        env = suite.load(plant, task, task_kwargs=kwargs)
        if which == "baseline":
            act = policy(plant, task, env)
        elif which == "zero":
            act = zero_policy(env)
        else:
            act = random_policy(env, seed)
        means.append(episode(env, act).mean())
    return Score(plant, task, which, float(np.mean(means)), float(np.std(means)), len(means), float(randomize))


def _evaluate_job(job) -> Score:
    return evaluate(*job)


def compare(tasks=None, seeds=SEEDS, randomize: float = 0.0, processes: int = 1) -> list[Score]:
    """Every policy of POLICIES on every task (default: all of dynmodels.suite.ALL_TASKS), on the nominal
    plant and, with ``randomize``, again with every mass, length, stiffness and damping drawn +-width.
    ``processes`` > 1: the evaluations spread over that many fresh processes (each is deterministic, so the
    scores are the same bit for bit)."""
    widths = (0.0, randomize) if randomize else (0.0,)
    jobs = [(d, t, which, tuple(seeds), w) for d, t in (tasks or suite.ALL_TASKS) for w in widths
            for which in POLICIES]
    if processes <= 1:
        return [_evaluate_job(job) for job in jobs]
    import multiprocessing
    from concurrent.futures import ProcessPoolExecutor

    # spawn: a forked child of a process holding MuJoCo's thread pool and a GL context is not safe
    with ProcessPoolExecutor(processes, mp_context=multiprocessing.get_context("spawn")) as pool:
        return list(pool.map(_evaluate_job, jobs))


def as_dicts(scores: list[Score]) -> list[dict]:
    return [asdict(s) for s in scores]


def table(scores: list[Score]) -> str:
    """The scores as an aligned text table (``dynmodels baselines``).

    Parameters
    ----------
    scores : list of Score
        From ``evaluate`` or ``compare``.

    Returns
    -------
    str
        One row a task, named as ``task_name`` spells it (``cartpole-balance``, what ``--tasks`` takes),
        and one more for a randomised evaluation (``cartpole-balance +-20 %``): each policy's mean
        per-step reward +- its spread over seeds, and the larger of the zero and random policies' scores
        as a fraction of the baseline's.

    Examples
    --------
    >>> print(table([Score("pendulum", "swingup", "baseline", 0.8, 0.01, 10)]))  # doctest: +NORMALIZE_WHITESPACE
    task              baseline        zero  random  best other / baseline
    ----------------  --------------  ----  ------  ---------------------
    pendulum-swingup  0.800 +- 0.010  -     -       -
    """
    rows = [("task", "baseline", "zero", "random", "best other / baseline")]
    by_task: dict[tuple[str, str, float], dict[str, Score]] = {}
    for s in scores:
        by_task.setdefault((s.plant, s.task, s.randomize), {})[s.policy] = s
    for (plant, task, width), got in by_task.items():
        cells = [f"{got[w].mean:.3f} +- {got[w].std:.3f}" if w in got else "-" for w in POLICIES]
        others = [got[w].mean for w in ("zero", "random") if w in got]
        ratio = f"{max(others) / got['baseline'].mean:.2f}" if others and "baseline" in got else "-"
        name = task_name(plant, task) + (f" +-{100 * width:g} %" if width else "")
        rows.append((name, *cells, ratio))
    widths = [max(len(r[i]) for r in rows) for i in range(len(rows[0]))]
    lines = ["  ".join(c.ljust(w) for c, w in zip(r, widths)).rstrip() for r in rows]
    lines.insert(1, "  ".join("-" * w for w in widths))
    return "\n".join(lines)
