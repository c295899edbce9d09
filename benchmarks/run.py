"""dynmodels' speed against MuJoCo's own limits, measured in one run (issue 10): `make bench`.

Prints a table of ratios with the issue's goals beside them and writes benchmarks/results.json
(atomically). It reports and never asserts: the machine may be shared and noisy, so every number is
the best of several interleaved repeats. What each number means: benchmarks/README.md.
"""

from __future__ import annotations

import argparse
import ctypes
import hashlib
import json
import os
import platform
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

# Headless as dynmodels makes it (dynmodels/__init__.py), before mujoco is imported here first (to read
# its timer before dynmodels loads): mujoco picks its GL backend at import, and the render part needs EGL.
if not os.environ.get("DISPLAY") and "MUJOCO_GL" not in os.environ:
    os.environ["MUJOCO_GL"] = "egl"
    os.environ.setdefault("PYOPENGL_PLATFORM", "egl")

import mujoco  # noqa: E402
import numpy as np  # noqa: E402
from mujoco import rollout  # noqa: E402

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent
BUILD = ROOT / "build" / "bench"  # build/ is ignored by git (.gitignore)
SOURCE = HERE / "mjstep_loop.c"
RESULTS = HERE / "results.json"
MUJOCO_DIR = Path(mujoco.__file__).resolve().parent
FULL = mujoco.mjtState.mjSTATE_FULLPHYSICS

# The goals of issue 10; a ratio is "meets" or "below goal", never an error.
GOAL_SINGLE = 0.95  # simulate(u=array) steps/s >= 0.95 x the C mj_step loop's
GOAL_FIXED = 1.2  # a 100-step simulate <= 1.2 x a persistent Rollout.rollout of the same 100 steps
GOAL_FEEDBACK = 1.5  # simulate(u=callable) <= 1.5 x a bare Python mj_step loop calling the same callable
GOAL_BATCH = 0.8  # simulate(x0=(256, n)) state-steps/s >= 0.8 x cores x the C mj_step loop's steps/s
GOAL_IMPORT = 1.3  # import dynmodels <= 1.3 x import mujoco (fresh interpreters)
GOAL_HELP_S = 1.0  # dynmodels --help under 1 s

FIXED_STEPS = 100
FEEDBACK_STEPS = 500
TIMER_STEPS = 500
BATCH, BATCH_STEPS = 256, 1000
# Parts in their own files beside this one, each with run() -> dict and report(dict) -> str.
EXTRA_PARTS = ("reference_batch", "sweep", "render", "reset", "identify", "mjx_batch")


def extra_part(name: str):
    """benchmarks/<name>.py as a module."""
    import importlib

    if str(HERE) not in sys.path:
        sys.path.insert(0, str(HERE))
    return importlib.import_module(name)



# --------------------------------------------------------------------------------------------------
# The bindings' time callback, read and written through ctypes on the libmujoco the bindings loaded.

def libmujoco_path() -> Path:
    found = sorted(MUJOCO_DIR.glob("libmujoco.so*"))
    if not found:
        sys.exit(f"bench: no libmujoco.so* beside the mujoco package in {MUJOCO_DIR}")
    exact = MUJOCO_DIR / f"libmujoco.so.{mujoco.__version__}"
    return exact if exact in found else found[0]


_MJCB_TIME = ctypes.c_void_p.in_dll(ctypes.CDLL(str(libmujoco_path())), "mjcb_time")
BINDINGS_TIMER = _MJCB_TIME.value  # as `import mujoco` left it (read before dynmodels is imported)


def timer_state(value: int | None = None) -> str:
    value = _MJCB_TIME.value if value is None else value
    if not value:
        return "NULL"
    return "bindings' timer" if value == BINDINGS_TIMER else f"other (0x{value:x})"


# --------------------------------------------------------------------------------------------------
# The C loop: compiled once per (source, compiler, mujoco) and cached under build/bench/.

def build_loop() -> Path:
    cc = os.environ.get("CC") or shutil.which("cc")
    if not cc:
        sys.exit("bench: no C compiler (`cc`) on PATH; set CC")
    lib = libmujoco_path()
    include = MUJOCO_DIR / "include"
    cmd = [cc, "-O2", "-std=gnu11", "-Wall", f"-I{include}", str(SOURCE), "-L", str(lib.parent), f"-l:{lib.name}",
           f"-Wl,-rpath,{lib.parent}"]
    key = hashlib.sha256(SOURCE.read_bytes() + "\0".join(cmd).encode()).hexdigest()[:12]
    exe = BUILD / f"mjstep_loop-{key}"
    if not exe.is_file():
        BUILD.mkdir(parents=True, exist_ok=True)
        tmp = exe.with_name(exe.name + f".tmp{os.getpid()}")
        print(f"bench: compiling {SOURCE.relative_to(ROOT)} -> {exe.relative_to(ROOT)}", flush=True)
        subprocess.run([*cmd, "-o", str(tmp)], check=True)
        os.replace(tmp, exe)
    return exe


def loop_command(exe: Path, files: dict, nstep: int, repeats: int) -> list[str]:
    cmd = [str(exe)]
    if files["plugins"]:
        if (MUJOCO_DIR / "plugin").is_dir():
            cmd += ["--plugin-dir", str(MUJOCO_DIR / "plugin")]
        cmd += ["--plugin", files["plugins"]]
    return cmd + [files["model"], files["init"], str(nstep), str(repeats)]


def run_loop(exe: Path, files: dict, nstep: int, repeats: int) -> dict:
    cmd = loop_command(exe, files, nstep, repeats)
    done = subprocess.run(cmd, capture_output=True, text=True)
    if done.returncode:
        raise RuntimeError(f"{' '.join(cmd)} failed ({done.returncode}): {done.stderr.strip()}")
    return json.loads(done.stdout)


# --------------------------------------------------------------------------------------------------
# One plant's model, state and held control, as simulate() sees them.

class Case:
    def __init__(self, dynmodels, name: str, tmp: Path):
        self.name = name
        self.tmp = tmp
        self.plant = p = dynmodels.load(name)
        self.model = m = p.model
        self.dt = float(m.opt.timestep)
        self.u0 = np.zeros(m.nu)  # held at every step; zero input is in every plant's input range
        self.state0 = self.full_states(p.x0[None])[0]
        uses_plugins = bool(getattr(p, "uses_plugins", False) or m.nplugin)
        self.files = {"model": str(tmp / f"{name}.mjb"), "init": self.write_init("init", self.state0),
                      "plugins": str(dynmodels.plugins.library_path()) if uses_plugins else None}
        mujoco.mj_saveModel(m, self.files["model"], None)

    def full_states(self, X: np.ndarray) -> np.ndarray:
        """Full-physics state rows (K, nstate) of book states X (K, n), with the held control."""
        m = self.model
        d = mujoco.MjData(m)
        qpos, qvel, act = self.plant.to_mujoco(X)
        rows = np.empty((len(X), mujoco.mj_stateSize(m, FULL)))
        for k in range(len(X)):
            mujoco.mj_resetData(m, d)
            d.qpos[:], d.qvel[:], d.act[:], d.ctrl[:] = qpos[k], qvel[k], act[k], self.u0
            mujoco.mj_getState(m, d, rows[k], FULL)
        return rows

    def write_init(self, tag: str, rows: np.ndarray) -> str:
        """The C loop's INIT file: the held ctrl, then the initial state rows."""
        path = self.tmp / f"{self.name}.{tag}"
        np.concatenate([self.u0, np.ravel(rows)]).astype("<f8").tofile(path)
        return str(path)

    def with_init(self, init: str) -> dict:
        return {**self.files, "init": init}

    def held(self, n: int) -> np.ndarray:
        return np.tile(self.u0, (n, 1))

    def book_state(self, row: np.ndarray) -> np.ndarray:
        """The book state of a full-physics state row (time, qpos, qvel, act, ...)."""
        m = self.model
        qpos = row[1:1 + m.nq]
        qvel = row[1 + m.nq:1 + m.nq + m.nv]
        act = row[1 + m.nq + m.nv:1 + m.nq + m.nv + m.na]
        return self.plant.from_mujoco(qpos, qvel, act)


def timed(fn) -> tuple[float, object]:
    t = time.perf_counter()
    out = fn()
    return time.perf_counter() - t, out


def best_per_call(contenders: dict, rounds: int, calls: int) -> dict:
    """Best seconds per call of each contender, interleaved: round after round, each runs ``calls`` times."""
    best = dict.fromkeys(contenders, float("inf"))
    for fn in contenders.values():
        fn()  # warm-up: first-call caches (dynmodels' step check) are not the fixed cost of a call
    for _ in range(rounds):
        for name, fn in contenders.items():
            t = time.perf_counter()
            for _ in range(calls):
                fn()
            best[name] = min(best[name], (time.perf_counter() - t) / calls)
    return best


# --------------------------------------------------------------------------------------------------
# 1. Single trajectories against the C loop.

def bench_single(case: Case, exe: Path, target_s: float, rounds: int) -> dict:
    probe = run_loop(exe, case.files, 500, 1)
    nstep = int(min(max(probe["steps_per_s"] * target_s, 1000), 500_000))
    u = case.held(nstep)
    t_final = nstep * case.dt
    c_best = sim_best = 0.0
    traj = c = None
    for _ in range(rounds):
        c = run_loop(exe, case.files, nstep, 2)
        c_best = max(c_best, c["steps_per_s"])
        for _ in range(2):  # as many samples as the C loop's 2 repeats
            elapsed, traj = timed(lambda: case.plant.simulate(t_final=t_final, u=u))
            sim_best = max(sim_best, nstep / elapsed)
    same = float(np.max(np.abs(traj.x[-1] - case.book_state(np.asarray(c["final_state"])))))
    return {"plant": case.name, "nstep": nstep, "dt": case.dt, "integrator": int(case.model.opt.integrator),
            "plugins": case.files["plugins"] is not None, "simulate_steps_per_s": sim_best,
            "c_loop_steps_per_s": c_best, "ratio": sim_best / c_best, "goal": f">= {GOAL_SINGLE}",
            "meets": sim_best / c_best >= GOAL_SINGLE, "final_state_max_abs_diff": same}


# --------------------------------------------------------------------------------------------------
# 2. Fixed cost: a short simulate against a persistent Rollout; feedback against a bare Python loop.

def bench_fixed(case: Case, rounds: int) -> dict:
    m, u = case.model, case.held(FIXED_STEPS)
    t_final = FIXED_STEPS * case.dt
    runner = rollout.Rollout(nthread=0)
    data = mujoco.MjData(m)
    init, control = case.state0[None], u[None]
    try:
        best = best_per_call({
            "simulate": lambda: case.plant.simulate(t_final=t_final, u=u),
            "rollout": lambda: runner.rollout(m, data, init, control, nstep=FIXED_STEPS),
        }, 5 * rounds, calls=1)
    finally:
        runner.close()
    ratio = best["simulate"] / best["rollout"]
    return {"plant": case.name, "nstep": FIXED_STEPS, "simulate_ms": 1e3 * best["simulate"],
            "rollout_ms": 1e3 * best["rollout"], "ratio": ratio, "goal": f"<= {GOAL_FIXED}",
            "meets": ratio <= GOAL_FIXED}


def bench_feedback(case: Case, rounds: int) -> dict:
    m, p, u0 = case.model, case.plant, case.u0
    t_final = FEEDBACK_STEPS * case.dt
    data = mujoco.MjData(m)

    def policy(t, x):
        return u0

    def bare():
        mujoco.mj_setState(m, data, case.state0, FULL)
        x = p.x0
        for _ in range(FEEDBACK_STEPS):
            data.ctrl[:] = policy(data.time, x)
            mujoco.mj_step(m, data)
            x = p.from_mujoco(data.qpos, data.qvel, data.act)  # the book state the callable takes
        return x

    best = best_per_call({"simulate": lambda: p.simulate(t_final=t_final, u=policy), "bare": bare},
                         3 * rounds, calls=1)
    ratio = best["simulate"] / best["bare"]
    return {"plant": case.name, "nstep": FEEDBACK_STEPS, "simulate_ms": 1e3 * best["simulate"],
            "bare_loop_ms": 1e3 * best["bare"], "ratio": ratio, "goal": f"<= {GOAL_FEEDBACK}",
            "meets": ratio <= GOAL_FEEDBACK}


# --------------------------------------------------------------------------------------------------
# 2c. Batches: simulate(x0=(B, n)) on the rollout thread pool against cores x the C loop.

def run_loops_at_once(exe: Path, files: list, nstep: int, repeats: int) -> float:
    """The summed steps/s of C loops run at the same time, one process for each of ``files``: the
    engine's own rate on every core together (what the cores give when all of them step MuJoCo)."""
    cmds = [loop_command(exe, f, nstep, repeats) for f in files]
    procs = [subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True) for cmd in cmds]
    total = 0.0
    for cmd, proc in zip(cmds, procs):
        out, err = proc.communicate()
        if proc.returncode:
            raise RuntimeError(f"{' '.join(cmd)} failed ({proc.returncode}): {err.strip()}")
        total += json.loads(out)["steps_per_s"]
    return total


def bench_batch(case: Case, exe: Path, rounds: int) -> dict:
    """The batch against the C loop doing the same work: the C loop steps the batch's own starts, 1000
    steps each, all of them on one core (not a share: where there are constraints a step's cost depends
    on the state, and the cart-pole's second half of these starts steps 15 % slower than its first).
    C at once: one C process per core, each on its share of the starts."""
    from dynmodels import check, sim

    p = case.plant
    box = np.asarray(check.spec(p).state_box, float)
    X0 = p.x0 + 0.2 * box * np.random.default_rng(0).uniform(-1, 1, (BATCH, len(p.states)))
    t_final = BATCH_STEPS * case.dt
    cores = sim.cores()
    rows = case.full_states(X0)
    every = case.with_init(case.write_init("batch", rows))
    shares = [case.with_init(case.write_init(f"share{i}", rows[share]))
              for i, share in enumerate(np.array_split(np.arange(BATCH), cores))]
    c_best = all_best = sim_best = 0.0
    traj = c = None
    for _ in range(rounds):  # taking turns: one C loop, the C loop on every core at once, simulate
        c = run_loop(exe, every, BATCH_STEPS, 1)
        c_best = max(c_best, c["steps_per_s"])
        all_best = max(all_best, run_loops_at_once(exe, shares, BATCH_STEPS, 1))
        elapsed, traj = timed(lambda: p.simulate(x0=X0, t_final=t_final))
        sim_best = max(sim_best, BATCH * BATCH_STEPS / elapsed)
    same = float(np.max(np.abs(traj.x[-1, -1] - case.book_state(np.asarray(c["final_state"])))))
    ratio = sim_best / (cores * c_best)
    return {"plant": case.name, "batch": BATCH, "nstep": BATCH_STEPS, "cores": cores,
            "simulate_steps_per_s": sim_best, "c_loop_steps_per_s": c_best, "ratio": ratio,
            "c_loops_at_once_steps_per_s": all_best, "ratio_at_once": sim_best / all_best,
            "goal": f">= {GOAL_BATCH}", "meets": ratio >= GOAL_BATCH, "final_state_max_abs_diff": same}


# --------------------------------------------------------------------------------------------------
# 3. Import time, fresh interpreters.

def bench_import(repeats: int) -> dict:
    """Fresh interpreters, interleaved, best of ``repeats``. The goal compares like with like: dynmodels
    sets MUJOCO_GL=egl where there is no display (headless rendering), and with it `import mujoco` itself
    loads PyOpenGL's EGL module, so the ratio is against `import mujoco` in that same environment; the
    plain `import mujoco` (MUJOCO_GL unset) is reported beside it. dynmodels' bytecode is compiled first,
    as a pip install of the wheel leaves it (and as mujoco's is): an editable install run with
    PYTHONDONTWRITEBYTECODE=1 would otherwise compile dynmodels' sources again at every import (~0.1 s)."""
    import compileall

    compileall.compile_dir(str(ROOT / "dynmodels"), quiet=1)
    headless = not os.environ.get("DISPLAY") and "MUJOCO_GL" not in os.environ
    plain = {k: v for k, v in os.environ.items() if k not in ("MUJOCO_GL", "PYOPENGL_PLATFORM")}
    same = {**plain, "MUJOCO_GL": "egl", "PYOPENGL_PLATFORM": "egl"} if headless else dict(os.environ)
    cases = {"python": ("pass", plain), "mujoco_plain": ("import mujoco", plain), "mujoco": ("import mujoco", same),
             "dynmodels": ("import dynmodels", plain),
             "help": ("import sys; sys.argv = ['dynmodels', '--help']; from dynmodels.cli import main\n"
                      "try:\n    main()\nexcept SystemExit:\n    pass", plain)}
    best = dict.fromkeys(cases, float("inf"))
    for _ in range(repeats):
        for name, (stmt, env) in cases.items():
            t = time.perf_counter()
            subprocess.run([sys.executable, "-c", stmt], check=True, cwd=ROOT, env=env, stdout=subprocess.DEVNULL)
            best[name] = min(best[name], time.perf_counter() - t)
    mj, dm, cli = best["mujoco"], best["dynmodels"], best["help"]
    return {"python_s": best["python"], "mujoco_plain_s": best["mujoco_plain"], "mujoco_s": mj,
            "mujoco_gl": same.get("MUJOCO_GL", ""), "dynmodels_s": dm, "ratio": dm / mj,
            "dynmodels_beyond_mujoco_s": dm - mj, "help_s": cli, "goal": f"<= {GOAL_IMPORT}",
            "meets": dm / mj <= GOAL_IMPORT, "help_goal": f"< {GOAL_HELP_S} s", "help_meets": cli < GOAL_HELP_S}


# --------------------------------------------------------------------------------------------------
# 4. The bindings' mjcb_time: the cost per step of the profiling timer the bindings install.

def bench_timer(case: Case, rounds: int, python_loop: bool) -> dict:
    m = case.model
    data = mujoco.MjData(m)
    runner = rollout.Rollout(nthread=0)
    control = case.held(TIMER_STEPS)[None]
    init = case.state0[None]
    states = np.empty((1, TIMER_STEPS, case.state0.size))
    sensors = np.empty((1, TIMER_STEPS, m.nsensordata))

    def in_rollout():
        runner.rollout(m, data, init, control, nstep=TIMER_STEPS, state=states, sensordata=sensors)

    def in_python():
        mujoco.mj_setState(m, data, case.state0, FULL)
        for _ in range(TIMER_STEPS):
            mujoco.mj_step(m, data)

    kinds = {"rollout": in_rollout, **({"python": in_python} if python_loop else {})}
    found = _MJCB_TIME.value
    best = {(k, s): float("inf") for k in kinds for s in ("timer", "null")}
    try:
        for _ in range(rounds):
            for k, fn in kinds.items():
                for s, value in (("timer", BINDINGS_TIMER), ("null", None)):
                    _MJCB_TIME.value = value
                    elapsed, _ = timed(fn)
                    best[k, s] = min(best[k, s], elapsed / TIMER_STEPS)
    finally:
        _MJCB_TIME.value = found
        runner.close()
    out = {"plant": case.name, "nstep": TIMER_STEPS}
    for k in kinds:
        out[k] = {"timer_us": 1e6 * best[k, "timer"], "null_us": 1e6 * best[k, "null"],
                  "cost_us": 1e6 * (best[k, "timer"] - best[k, "null"]),
                  "slowdown": best[k, "timer"] / best[k, "null"]}
    return out


# --------------------------------------------------------------------------------------------------
# The table and the results file.

def verdict(meets: bool) -> str:
    return "meets" if meets else "below goal"


def table(rows: list[list[str]], head: list[str]) -> str:
    widths = [max(len(r[i]) for r in [head, *rows]) for i in range(len(head))]

    def line(r):
        return "  ".join(c.rjust(w) if i else c.ljust(w) for i, (c, w) in enumerate(zip(r, widths)))

    return "\n".join([line(head), line(["-" * w for w in widths]), *map(line, rows)])


def report(res: dict) -> str:
    out = [f"dynmodels benchmarks: mujoco {res['machine']['mujoco']}, {res['machine']['cpus']} CPUs, load average "
           f"{res['machine']['loadavg_before']} before / {res['machine']['loadavg_after']} after "
           f"(a shared machine: numbers are best-of-repeats and still noisy)",
           f"mjcb_time: {res['mjcb_time']['after_import_mujoco']} after `import mujoco`, "
           f"{res['mjcb_time']['after_import_dynmodels']} after `import dynmodels`", ""]
    out.append("1. simulate(u=array) vs C mj_step loop (same compiled model, state, held ctrl), steps/s")
    out.append(table([[r["plant"], f"{r['nstep']}", f"{r['simulate_steps_per_s']:,.0f}",
                       f"{r['c_loop_steps_per_s']:,.0f}", f"{r['ratio']:.3f}x", r["goal"],
                       verdict(r["meets"]), f"{r['final_state_max_abs_diff']:.1e}"]
                      for r in res["single"]],
                     ["plant", "steps", "simulate", "C loop", "ratio", "goal", "", "|dx_final|"]))
    out += ["", f"2a. {FIXED_STEPS}-step simulate vs persistent mujoco.rollout.Rollout.rollout, ms per call"]
    out.append(table([[r["plant"], f"{r['simulate_ms']:.3f}", f"{r['rollout_ms']:.3f}", f"{r['ratio']:.2f}x",
                       r["goal"], verdict(r["meets"])] for r in res["fixed_cost"]],
                     ["plant", "simulate", "Rollout", "ratio", "goal", ""]))
    out += ["", f"2b. feedback: simulate(u=callable) vs bare Python mj_step loop, {FEEDBACK_STEPS} steps, ms"]
    out.append(table([[r["plant"], f"{r['simulate_ms']:.2f}", f"{r['bare_loop_ms']:.2f}", f"{r['ratio']:.2f}x",
                       r["goal"], verdict(r["meets"])] for r in res["feedback"]],
                     ["plant", "simulate", "bare loop", "ratio", "goal", ""]))
    out += ["", f"2c. batch: simulate(x0=({BATCH}, n)) over {BATCH_STEPS} steps vs cores x C loop, state-steps/s"]
    out.append(table([[r["plant"], f"{r['cores']}", f"{r['simulate_steps_per_s']:,.0f}",
                       f"{r['cores'] * r['c_loop_steps_per_s']:,.0f}", f"{r['ratio']:.2f}x", r["goal"],
                       verdict(r["meets"]), f"{r['c_loops_at_once_steps_per_s']:,.0f}",
                       f"{r['ratio_at_once']:.2f}x", f"{r['final_state_max_abs_diff']:.1e}"] for r in res["batch"]],
                     ["plant", "cores", "simulate", "cores x C", "ratio", "goal", "", "C at once", "ratio",
                      "|dx_final|"]))
    out.append(f"(C: the C loop stepping the batch's own {BATCH} starts x {BATCH_STEPS} steps on one core; C at "
               "once: one C loop per core, each on its share of the starts, all running together, summed: what "
               "this machine's cores give when every one steps MuJoCo; no goal)")
    imp = res["import"]
    out += ["", "3. start-up, fresh interpreter, best wall time",
            table([["python -c pass", f"{imp['python_s']:.3f} s", "", "", ""],
                   ["import mujoco (MUJOCO_GL unset)", f"{imp['mujoco_plain_s']:.3f} s", "", "", ""],
                   [f"import mujoco (MUJOCO_GL={imp['mujoco_gl'] or 'as set'})", f"{imp['mujoco_s']:.3f} s", "1.00x",
                    "", ""],
                   ["import dynmodels", f"{imp['dynmodels_s']:.3f} s", f"{imp['ratio']:.2f}x", imp["goal"],
                    verdict(imp["meets"])],
                   ["dynmodels --help", f"{imp['help_s']:.3f} s", "", imp["help_goal"], verdict(imp["help_meets"])]],
                  ["", "wall", "vs mujoco", "goal", ""])]
    out += ["", f"4. the bindings' mjcb_time vs NULL, us per step ({TIMER_STEPS} steps; no goal in the issue)"]
    rows = []
    for r in res["timer"]:
        for k in ("rollout", "python"):
            if k in r:
                v = r[k]
                rows.append([r["plant"], "Rollout" if k == "rollout" else "Python mj_step", f"{v['timer_us']:.2f}",
                             f"{v['null_us']:.2f}", f"{v['cost_us']:+.2f}", f"{v['slowdown']:.2f}x"])
    out.append(table(rows, ["plant", "loop", "timer", "NULL", "cost", "slowdown"]))
    for part in EXTRA_PARTS:
        if part in res:
            out += ["", f"{part}: FAILED, {res[part]['error']}" if "error" in res[part]
                    else extra_part(part).report(res[part])]
    groups = (("single", res["single"]), ("fixed cost", res["fixed_cost"]), ("feedback", res["feedback"]),
              ("batch", res["batch"]))
    out += ["", "summary: " + "; ".join(f"{what} {sum(r['meets'] for r in rs)}/{len(rs)} meet" for what, rs in groups)
            + f"; import {verdict(imp['meets'])}; --help {verdict(imp['help_meets'])}"]
    return "\n".join(out)


def write_atomically(path: Path, res: dict) -> None:
    fd, tmp = tempfile.mkstemp(prefix=path.name + ".", suffix=".tmp", dir=path.parent)
    try:
        with os.fdopen(fd, "w") as f:
            json.dump(res, f, indent=1)
            f.write("\n")
        os.replace(tmp, path)
    except BaseException:
        os.unlink(tmp)
        raise


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--plants", nargs="*", help="only these MuJoCo plants (default: every one)")
    ap.add_argument("--target-s", type=float, default=0.2, help="seconds of one C-loop repeat (default 0.2)")
    # 10, not 6: with 6, this VM's drifting speed put a different plant or two below a goal in each run
    # (2026-12-20: 3 runs, single 10/9/8 of 10, batch 8/8/9), the signature of too few samples
    ap.add_argument("--rounds", type=int, default=10, help="interleaved rounds of the C loop and simulate; the "
                    "short measures run 5x (fixed cost), 3x (feedback), 3x (timer) as many (default 10)")
    ap.add_argument("--out", type=Path, default=RESULTS, help=f"results file (default {RESULTS.relative_to(ROOT)})")
    ap.add_argument("--skip", nargs="*", choices=sorted(EXTRA_PARTS), help="leave out these parts")
    args = ap.parse_args(argv)

    after_mujoco = timer_state()
    import dynmodels  # after reading mjcb_time as the bindings left it
    import dynmodels.plugins

    machine = {"python": sys.version.split()[0], "mujoco": mujoco.__version__, "platform": platform.platform(),
               "cpus": os.cpu_count(), "loadavg_before": " ".join(f"{x:.2f}" for x in os.getloadavg())}
    res = {"machine": machine, "mjcb_time": {"after_import_mujoco": after_mujoco,
                                             "after_import_dynmodels": timer_state()},
           "goals": {"single_min_ratio": GOAL_SINGLE, "fixed_max_ratio": GOAL_FIXED,
                     "feedback_max_ratio": GOAL_FEEDBACK}}
    names = [n for n in dynmodels.names() if issubclass(dynmodels.plants.plant_class(n), dynmodels.MujocoPlant)]
    if args.plants:
        unknown = sorted(set(args.plants) - set(names))
        if unknown:
            ap.error(f"not MuJoCo plants: {', '.join(unknown)} (MuJoCo plants: {', '.join(names)})")
        names = [n for n in names if n in args.plants]
    exe = build_loop()
    started = time.perf_counter()
    with tempfile.TemporaryDirectory(prefix="dynmodels-bench-") as tmp:
        cases = [Case(dynmodels, n, Path(tmp)) for n in names]
        res["mjcb_time"]["during_runs"] = timer_state()
        res["single"], res["fixed_cost"], res["feedback"], res["batch"], res["timer"] = [], [], [], [], []
        for case in cases:
            print(f"bench: {case.name}", flush=True)
            res["single"].append(bench_single(case, exe, args.target_s, args.rounds))
            res["fixed_cost"].append(bench_fixed(case, args.rounds))
            res["feedback"].append(bench_feedback(case, args.rounds))
            res["batch"].append(bench_batch(case, exe, args.rounds))
            res["timer"].append(bench_timer(case, 3 * args.rounds, python_loop=case.name == "pendulum"))
    failed = []
    for part in EXTRA_PARTS:
        if args.skip and part in args.skip:
            continue
        print(f"bench: {part} (benchmarks/{part}.py)", flush=True)
        try:
            res[part] = extra_part(part).run()
        except Exception as err:  # the other parts' numbers are still written; the exit status says it failed
            failed.append(part)
            res[part] = {"error": f"{type(err).__name__}: {err}"}
            print(f"bench: {part} FAILED: {res[part]['error']}", flush=True)
    print("bench: import times", flush=True)
    res["import"] = bench_import(repeats=8)
    machine["loadavg_after"] = " ".join(f"{x:.2f}" for x in os.getloadavg())
    machine["seconds"] = round(time.perf_counter() - started, 1)
    text = report(res)
    print("\n" + text)
    write_atomically(args.out, res)
    print(f"\nbench: wrote {args.out}")
    if failed:
        print(f"bench: {', '.join(failed)} FAILED (above)")
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
