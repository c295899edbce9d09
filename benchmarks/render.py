"""Render speed (issue 11): frames per second of ``dynmodels.render.frames`` at 640x480, with and without
the ghost of the book's ODE (and the overlay), for a few MuJoCo plants; best of interleaved rounds.

    .venv/bin/python benchmarks/render.py [--rounds 2]

Called by benchmarks/run.py (``run`` and ``report``); it reports and never asserts.
"""

from __future__ import annotations

import argparse
import os
import sys
import time

PLANTS = ("pendulum", "cartpole", "quarter_car", "vehicle")
SIZE, FPS, SECONDS = (640, 480), 30.0, 2.0


def run(rounds: int = 2) -> dict:
    import dynmodels
    from dynmodels import check, render

    rows = []
    for name in PLANTS:
        p = dynmodels.load(name)
        cs = check.spec(p)
        u = cs.input(p.grid(render.run_seconds(p, SECONDS))) if p.inputs else None
        kinds = {"plain": dict(ghost=False, overlay=False), "overlay": dict(ghost=False, overlay=True),
                 "ghost + overlay": dict(ghost=True, overlay=True)}
        best = dict.fromkeys(kinds, 0.0)
        frames = 0
        for _ in range(rounds):
            for kind, kw in kinds.items():
                t = time.perf_counter()
                images = render.frames(p, x0=cs.x0(), seconds=SECONDS, u=u, fps=FPS, size=SIZE, **kw)
                frames = len(images)
                best[kind] = max(best[kind], frames / (time.perf_counter() - t))
        rows.append({"plant": name, "frames": frames, **{f"{k}_fps": v for k, v in best.items()}})
    return {"size": list(SIZE), "fps": FPS, "seconds": SECONDS, "rounds": rounds,
            "loadavg": " ".join(f"{x:.2f}" for x in os.getloadavg()), "rows": rows}


def report(res: dict) -> str:
    w, h = res["size"]
    lines = [f"render speed: frames rendered per second at {w}x{h} ({res['seconds']:g} s of video at "
             f"{res['fps']:g} fps, the run and the book's ODE included; best of {res['rounds']}; load "
             f"{res['loadavg']})",
             f"{'plant':12s} {'frames':>6s} {'plain':>8s} {'overlay':>8s} {'ghost+overlay':>14s}"]
    for r in res["rows"]:
        lines.append(f"{r['plant']:12s} {r['frames']:6d} {r['plain_fps']:8.1f} {r['overlay_fps']:8.1f} "
                     f"{r['ghost + overlay_fps']:14.1f}")
    return "\n".join(lines)


if __name__ == "__main__":
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--rounds", type=int, default=2)
    print(report(run(ap.parse_args().rounds)))
    sys.exit(0)
