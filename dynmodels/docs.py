"""What the registry says about each plant, as data (``describe``), as the aligned text of
``dynmodels info NAME`` (``text``) and as the reference page docs/plants.md (``markdown``).

Every fact comes from the plant class, its compiled default model (cameras, integrator, step) and the
dm_control suite's registration (tasks), so the docs cannot go stale: ``make generated`` (which ``make
test`` and ``make docs`` run first) rewrites docs/plants.md (``python -m dynmodels.docs docs/plants.md``)
and docs/conventions.md's table, and tests/test_docs.py fails, naming the command, when a committed page
differs from what the registry generates now. A MuJoCo plant without a dm_control domain is listed with
its reason (``dynmodels.suite.without_domain``).
"""

from __future__ import annotations

import inspect
import sys
from pathlib import Path

import mujoco
import numpy as np

from .errors import InputError
from .params import BOOK, RANGES
from .plant import MujocoPlant, OdePlant
from .plants import plant_class, registry

# The ranges of dynmodels.params in a table's few characters; another range is shown as params says it.
_RANGE_SHORT = {"positive": "> 0", "nonnegative": ">= 0", "real": "any", "count": "whole, >= 1"}
_CAMERA_MODE = "mjCAMLIGHT_"

HEADER = "# The plants, parameter by parameter"


def plural(n: int, noun: str, nouns: str | None = None) -> str:
    """'1 check', '2 checks' (``nouns``: an irregular plural)."""
    return f"{n} {noun if n == 1 else (nouns or noun + 's')}"


def number(value: float) -> str:
    """A number as a person reads it: 12 significant digits, no trailing zeros (11314, 1e-06, 0.1)."""
    return f"{float(value):.12g}"


def with_unit(value: float, unit: str) -> str:
    """'0.6' for a dimensionless unit ("1"), else '1.2 N m s/rad'."""
    return number(value) if unit in ("", "1") else f"{number(value)} {unit}"


def range_text(key: str) -> str:
    return _RANGE_SHORT.get(key) or RANGES[key][1]


def _tasks(cls) -> tuple[list[dict], str | None]:
    """The dm_control tasks of a plant (name, tags, default time limit), or none and why."""
    if not issubclass(cls, MujocoPlant):
        return [], "integrated by scipy, not MuJoCo, so it has no dm_control domain"
    from . import suite  # dm_control: imported only when asked

    if cls.name not in suite.DOMAINS:  # allowed: listed with its reason (NO_DOMAIN's, or "no ... yet")
        return [], suite.without_domain()[cls.name]
    from .suite import base

    tasks = []
    for task, constructor in sorted(suite.DOMAINS[cls.name].SUITE.items()):
        limit = inspect.signature(constructor).parameters.get("time_limit")
        env = constructor()
        # an action is a plant input, or (the governor's trim) the task's own, its unit in Task.units
        units = {**env.task.units, **{i: cls.conventions[i][0] for i in cls.inputs}}
        tasks.append({
            "name": task,
            "tags": [tag for tag, pairs in suite.TASKS_BY_TAG.items() if (cls.name, task) in pairs],
            "time_limit": None if limit is None or limit.default is inspect.Parameter.empty else limit.default,
            "load": f'dynmodels.suite.load("{cls.name}", "{task}")',
            # what obs_noise and action_noise are in: the observations' units, the action's full scale
            "observations": {k: list(v) for k, v in env.task.observation_units(env.physics).items()},
            "actions": [{"input": a, "scale": float(x), "unit": units[a]}
                        for a, x in zip(env.task.actions, env.task.scale)],
            "randomized": list(base.randomized_parameters(cls)),
        })
    return tasks, None


def describe(name: str) -> dict:
    """Everything ``dynmodels info NAME`` shows, as plain data (JSON-ready). An unknown name raises
    UnknownPlantError with the closest names."""
    cls = plant_class(name)
    plant = cls()  # the default parametrisation: its compiled model has the cameras and the step
    info = {
        "plant": cls.name,
        "title": cls.title,
        "section": cls.section,
        "equations": cls.equations,
        "kind": "mujoco" if isinstance(plant, MujocoPlant) else "scipy" if isinstance(plant, OdePlant) else "python",
        "class": f"{type(plant).__module__}.{type(plant).__qualname__}",
        "states": list(cls.states),
        "inputs": list(cls.inputs),
        "outputs": None if cls.outputs is None else list(cls.outputs),
        "truth_model": plant.has_truth_model,
        "parameters": [{"name": p.name, "default": p.default, "unit": p.unit, "range": p.range,
                        "range_text": RANGES[p.range][1], "doc": p.doc, "source": p.source}
                       for p in cls.parameters],
        "presets": {k: dict(v) for k, v in cls.presets.items()},
        "cameras": [],
        "figures": dict(cls.figures),
        "x0": [float(v) for v in np.asarray(plant.x0, dtype=float)],
        "t_final": float(cls.t_final),
        "dt": float(plant.dt),
    }
    if isinstance(plant, MujocoPlant):
        m = plant.model
        info["mjcf"] = cls.mjcf or f"{cls.name}.xml"
        info["plugins"] = bool(cls.uses_plugins)
        info["integrator"] = mujoco.mjtIntegrator(int(m.opt.integrator)).name.removeprefix("mjINT_")
        info["cameras"] = [{"name": mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_CAMERA, i),
                            "mode": mujoco.mjtCamLight(int(m.cam_mode[i])).name.removeprefix(_CAMERA_MODE).lower()}
                           for i in range(m.ncam)]
    elif isinstance(plant, OdePlant):
        info["solver"] = dict(plant.solver)
        info["reference"] = "the closed form" if plant.has_closed_form else "scipy DOP853 at rtol = atol = 1e-12"
    info["tasks"], info["tasks_note"] = _tasks(cls)
    return info


# --- plain text: `dynmodels info NAME` -------------------------------------------------------------
def _kind(info: dict) -> str:
    if info["kind"] == "mujoco":
        plugins = " (with the dynmodels plugin library)" if info["plugins"] else ""
        return f"MuJoCo plant, mjcf/{info['mjcf']}{plugins}; integrator {info['integrator']}"
    if info["kind"] == "scipy":
        s = info["solver"]
        tol = ", ".join(f"{k} = {number(v)}" for k, v in s.items() if k != "method")
        return f"scipy OdePlant: simulate by {s['method']} ({tol}); reference: {info['reference']}"
    return info["class"]


def _table(rows: list[tuple[str, ...]], head: tuple[str, ...] | None = None, indent: str = "  ") -> list[str]:
    """Rows aligned in columns (the last one ragged), with ``head`` and a rule above them."""
    rows = ([head] if head else []) + rows
    widths = [max(len(r[i]) for r in rows) for i in range(len(rows[0]))]
    if head:
        rows.insert(1, tuple("-" * w for w in widths))
    return [(indent + "  ".join(c.ljust(w) for c, w in zip(r, widths))).rstrip() for r in rows]


def _preset_values(info: dict, values: dict) -> str:
    units = {p["name"]: p["unit"] for p in info["parameters"]}
    return ", ".join(f"{k} = {with_unit(v, units[k])}" for k, v in values.items())


def _time_limit(task: dict) -> str:
    return "" if task["time_limit"] is None else f"{number(task['time_limit'])} s"


def _task_line(task: dict) -> tuple[str, ...]:
    return task["name"], ", ".join(task["tags"]) or "-", _time_limit(task) or "-", task["load"]


def text(info: dict) -> str:
    """The aligned text of ``dynmodels info NAME`` for ``describe(NAME)``."""
    head = [("book", info["section"]),
            ("equations", info["equations"]),
            ("kind", _kind(info)),
            ("states", ", ".join(info["states"])),
            ("inputs", ", ".join(info["inputs"]) or "none")]
    if info["outputs"] is not None:
        head.append(("outputs", ", ".join(info["outputs"])))
    if info["truth_model"]:
        head.append(("truth model", "f_truth: the MuJoCo model's exact equations, beside the book's f"))
    head += [("x0", ", ".join(number(v) for v in info["x0"])),
             ("t_final", f"{number(info['t_final'])} s"),
             ("dt", f"{number(info['dt'])} s")]
    lines = [f"{info['plant']}: {info['title']}", *_table([(k, v) for k, v in head], indent="")]

    params = info["parameters"]
    lines += ["", f"parameters ({len(params)}; source \"{BOOK}\": the book's value)"]
    lines += _table([(p["name"], number(p["default"]), p["unit"], range_text(p["range"]), p["doc"], p["source"])
                     for p in params], ("name", "default", "unit", "range", "what", "source"))

    presets = info["presets"]
    lines += ["", f"presets ({len(presets)})" if presets else "presets: none"]
    lines += _table([(k, _preset_values(info, v)) for k, v in presets.items()]) if presets else []

    cams = info["cameras"]
    if cams:
        lines += ["", f"cameras ({len(cams)}; `dynmodels render --camera NAME`)"]
        lines += _table([(c["name"], c["mode"]) for c in cams], ("name", "mode"))
    else:
        lines += ["", "cameras: none (not a MuJoCo model; `dynmodels render` draws an animated plot)"]

    tasks = info["tasks"]
    if tasks:
        lines += ["", f"dm_control tasks ({len(tasks)})"]
        lines += _table([_task_line(t) for t in tasks], ("task", "tags", "time limit", "load"))
        lines += [f"  {t['name']}: {task_robustness(t)}".replace("`", "") for t in tasks]
    else:
        lines += ["", f"dm_control tasks: none ({info['tasks_note']})"]

    figs = info["figures"]
    if figs:
        lines += ["", f"figures ({len(figs)}; `dynmodels plot FIGURE -o OUT.png`)"]
        lines += _table(list(figs.items()))
    else:
        lines += ["", "figures: none"]
    return "\n".join(lines) + "\n"


# --- markdown: docs/plants.md ----------------------------------------------------------------------
def _cell(value: str) -> str:
    return str(value).replace("|", "\\|").replace("\n", " ")


def _md_table(head: tuple[str, ...], rows) -> list[str]:
    return ["| " + " | ".join(head) + " |", "| " + " | ".join("---" for _ in head) + " |",
            *("| " + " | ".join(_cell(c) for c in r) + " |" for r in rows)]


def _task_note(task: dict) -> str:
    limit = _time_limit(task)
    return ", ".join([*task["tags"], *([f"time limit {limit}"] if limit else [])]) or "untagged"


def _units(units: list[str]) -> str:
    return units[0] if len(set(units)) == 1 else f"({', '.join(units)})"


def task_robustness(task: dict) -> str:
    """The units an ``obs_noise`` and an ``action_noise`` are in, and what ``randomize=<width>`` draws."""
    obs = ", ".join(f"`{k}` {_units(v)}" for k, v in task["observations"].items())
    act = ", ".join(f"`{a['input']}` = {number(a['scale'])} {a['unit']} at action +-1" for a in task["actions"])
    drawn = ", ".join(f"`{p}`" for p in task["randomized"]) or "none"
    return f"observations {obs}; action (normalised, [-1, 1]): {act}; `randomize=<width>` draws {drawn}"


def _md_plant(info: dict) -> list[str]:
    name = info["plant"]
    kind = _kind(info)
    if info["kind"] == "mujoco":
        kind = kind.replace(f"mjcf/{info['mjcf']}", f"[mjcf/{info['mjcf']}](../mjcf/{info['mjcf']})")
    out = [f"## `{name}`", "", f"{info['title'][:1].upper()}{info['title'][1:]}: {info['section']}, "
           f"{info['equations']}. {kind}.", ""]
    facts = [("states", ", ".join(f"`{s}`" for s in info["states"])),
             ("inputs", ", ".join(f"`{s}`" for s in info["inputs"]) or "none")]
    if info["outputs"] is not None:
        facts.append(("outputs", ", ".join(f"`{s}`" for s in info["outputs"])))
    if info["truth_model"]:
        facts.append(("truth model", "`f_truth`, the MuJoCo model's exact equations, beside the book's `f`"))
    facts += [("default run", f"x0 = ({', '.join(number(v) for v in info['x0'])}), t_final = "
                              f"{number(info['t_final'])} s, dt = {number(info['dt'])} s")]
    out += [f"- **{k}**: {v}" for k, v in facts] + [""]
    out += _md_table(("parameter", "default", "unit", "range", "what", "source"),
                     [(f"`{p['name']}`", number(p["default"]), p["unit"], range_text(p["range"]), p["doc"],
                       p["source"]) for p in info["parameters"]])
    presets = info["presets"]
    out += ["", "**Presets**: " + ("; ".join(f"`{k}` ({_preset_values(info, v)})" for k, v in presets.items())
                                   if presets else "none") + "."]
    cams = info["cameras"]
    out += ["", "**Cameras**: " + (", ".join(f"`{c['name']}` ({c['mode']})" for c in cams) if cams else
                                   "none (not a MuJoCo model; `dynmodels render` draws an animated plot)") + "."]
    tasks = info["tasks"]
    if tasks:
        out += ["", "**dm_control tasks**: " + "; ".join(f"`{t['name']}` ({_task_note(t)}): `{t['load']}`"
                                                         for t in tasks) + "."]
        out += ["", "**Noise and randomisation** (`task_kwargs` `obs_noise` in the observations' units, "
                "`action_noise` in the normalised action's): "
                + "; ".join(f"`{t['name']}`: {task_robustness(t)}" for t in tasks) + "."]
    else:
        out += ["", f"**dm_control tasks**: none ({info['tasks_note']})."]
    figs = info["figures"]
    out += ["", "**Figures**: " + ("; ".join(f"`{k}`: {v}" for k, v in figs.items()) if figs else "none") + "."]
    return out + [""]


def markdown(names=None) -> str:
    """docs/plants.md: every registered plant (or ``names``), from the registry."""
    infos = [describe(n) for n in (registry() if names is None else names)]
    out = [HEADER, "",
           "Generated from the plant registry by `make docs` (`dynmodels/docs.py`); do not edit it by hand: "
           "tests/test_docs.py fails when it differs from what the registry gives. "
           "`dynmodels info NAME` prints the same for one plant (`--json`: as data). "
           f"A source of \"{BOOK}\" is the book's value; any other says where a chosen value comes from.", ""]
    out += _md_table(("plant", "book", "kind", "parameters", "presets", "cameras", "tasks"),
                     [(f"[`{i['plant']}`](#{i['plant']})", f"{i['section']}, {i['equations']}", i["kind"],
                       str(len(i["parameters"])), ", ".join(i["presets"]) or "—",
                       ", ".join(c["name"] for c in i["cameras"]) or "—",
                       ", ".join(t["name"] for t in i["tasks"]) or "—") for i in infos])
    out.append("")
    for info in infos:
        out += _md_plant(info)
    return "\n".join(out).rstrip("\n") + "\n"


def conventions_rows(names=None) -> list[dict]:
    """The conventions of every registered plant (or ``names``) as rows, a row per state and input in the
    book's order: plant, name, kind ("state" or "input"), unit, zero and sign (``Plant.conventions``),
    and order ("x1", "x2", ... and "u1", ...: its place in the book's state or input vector)."""
    rows = []
    for name in registry() if names is None else names:
        cls = plant_class(name)
        table = getattr(cls, "conventions", {})
        for kind, letter, keys in (("state", "x", cls.states), ("input", "u", cls.inputs)):
            for i, key in enumerate(keys, 1):
                unit, meaning = table.get(key, ("", "(not given)"))
                rows.append({"plant": cls.name, "name": key, "kind": kind, "unit": unit, "zero_and_sign": meaning,
                             "order": f"{letter}{i}"})
    return rows


def conventions_markdown(names=None) -> str:
    """One Markdown table of every plant's states and inputs (or ``names``'), generated from the registry:
    a row per state and input, with its kind, unit, what 0 is and which sign is positive, and its place in
    the book's order (``conventions_rows``). docs/conventions.md includes it.

    Parameters
    ----------
    names : iterable of str, optional
        Plant names; all of them by default.

    Returns
    -------
    str
        The table, ending in a newline.

    Raises
    ------
    UnknownPlantError
        A name that is not a plant.

    Examples
    --------
    >>> print(conventions_markdown(["pendulum"]).splitlines()[2])
    | `pendulum` | `theta` | state | rad | 0 hanging straight down; ... | x1 |
    """
    rows = conventions_rows(names)
    return "\n".join(_md_table(("plant", "name", "kind", "unit", "zero and sign", "book order"),
                               [(f"`{r['plant']}`", f"`{r['name']}`", r["kind"], r["unit"], r["zero_and_sign"],
                                 r["order"]) for r in rows])) + "\n"


def write(path) -> str:
    """Write ``markdown()`` to ``path`` (whole or not at all); returns the text."""
    from .files import write_atomic

    page = markdown()
    write_atomic(path, lambda fh: fh.write(page.encode()), field="docs page")
    return page


CONVENTIONS_START, CONVENTIONS_END = "<!-- generated: conventions-table -->", "<!-- end generated -->"


def with_conventions(page: str) -> str:
    """``page`` (docs/conventions.md) with ``conventions_markdown()`` between its two marker lines."""
    if CONVENTIONS_START not in page or CONVENTIONS_END not in page:
        raise InputError(f"the conventions page must hold the lines {CONVENTIONS_START!r} and {CONVENTIONS_END!r}")
    head, rest = page.split(CONVENTIONS_START, 1)
    tail = rest.split(CONVENTIONS_END, 1)[1]
    return f"{head}{CONVENTIONS_START}\n{conventions_markdown().strip()}\n{CONVENTIONS_END}{tail}"


def main(argv=None) -> int:
    """``python -m dynmodels.docs PATH``: write the page (``make docs``: docs/plants.md);
    ``python -m dynmodels.docs --conventions PATH``: renew the conventions table in PATH."""
    from .files import write_atomic

    argv = sys.argv[1:] if argv is None else argv
    if len(argv) == 2 and argv[0] == "--conventions":
        page = with_conventions(Path(argv[1]).read_text())
        write_atomic(argv[1], lambda fh: fh.write(page.encode()), field="docs page")
    elif len(argv) == 1 and not argv[0].startswith("-"):
        write(argv[0])
    else:
        print("usage: python -m dynmodels.docs PATH   (make docs: docs/plants.md)\n"
              "       python -m dynmodels.docs --conventions PATH   (make docs: docs/conventions.md)", file=sys.stderr)
        return 2
    print(f"wrote {argv[-1]}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
