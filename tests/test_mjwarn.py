"""MuJoCo's own warnings (dynmodels.mjwarn): without a handler MuJoCo prints them and appends to a
MUJOCO_LOG.TXT; under dynmodels they reach neither stdout/stderr nor the log, but the error of the run
they stop (simulate, render) or the handler of the block that captures them, thread by thread."""

import subprocess
import sys
import textwrap
import threading

import mujoco
import numpy as np
import pytest

from dynmodels import mjwarn

PENDULUM_XML = """<mujoco><worldbody><body><joint name="h" type="hinge" axis="0 1 0"/>
<geom type="capsule" fromto="0 0 0 0 0 -1" size=".05" mass="1"/></body></worldbody>
<actuator><motor joint="h"/></actuator></mujoco>"""


def leftovers(folder):
    return sorted(p.name for p in folder.iterdir())


def run_python(code, cwd, timeout=120):
    return subprocess.run([sys.executable, "-c", textwrap.dedent(code)], cwd=cwd, capture_output=True,
                          text=True, timeout=timeout)


def test_mujoco_prints_and_logs_warnings_without_a_handler(tmp_path):
    """The control experiment: MuJoCo's own handler (4.0.1 and 4.2.0) writes 'WARNING: ...' (to stderr, measured)
    and appends to MUJOCO_LOG.TXT in the current directory."""
    done = run_python(f"""
        import mujoco, numpy as np
        m = mujoco.MjModel.from_xml_string({PENDULUM_XML!r})
        d = mujoco.MjData(m)
        d.qpos[0] = np.nan
        mujoco.mj_step(m, d)
        """, tmp_path)
    assert done.returncode == 0, done.stderr
    assert "WARNING: Nan, Inf or huge value in QPOS" in done.stdout + done.stderr
    assert (tmp_path / "MUJOCO_LOG.TXT").is_file()


def test_capture_keeps_warnings_off_stdout_and_the_log(tmp_path):
    done = run_python(f"""
        import mujoco, numpy as np
        from dynmodels import mjwarn
        m = mujoco.MjModel.from_xml_string({PENDULUM_XML!r})
        d = mujoco.MjData(m)
        with mjwarn.capture() as log:
            d.qpos[0] = np.nan
            mujoco.mj_step(m, d)
            d2 = mujoco.MjData(m)
            d2.ctrl[0] = 1e300
            mujoco.mj_step(m, d2)
        assert mujoco.get_mju_user_warning() is None
        import sys
        sys.stderr.write(repr(log.messages))
        """, tmp_path)
    assert done.returncode == 0, done.stderr
    assert done.stdout == "" and "WARNING" not in done.stderr
    assert eval(done.stderr) == ("Nan, Inf or huge value in QPOS at DOF 0. The simulation is unstable. "
                                 "Time = 0.0000.",
                                 "Nan, Inf or huge value in CTRL at ACTUATOR 0. The simulation is unstable. "
                                 "Time = 0.0000.")
    assert leftovers(tmp_path) == []


def test_capture_nests_and_restores_the_previous_handler():
    m = mujoco.MjModel.from_xml_string(PENDULUM_XML)
    mine = []
    mujoco.set_mju_user_warning(mine.append)
    try:
        with mjwarn.capture() as outer:
            with mjwarn.capture() as inner:
                d = mujoco.MjData(m)
                d.qpos[0] = np.nan
                mujoco.mj_step(m, d)
            assert mujoco.get_mju_user_warning() != mine.append  # still capturing
            d = mujoco.MjData(m)
            d.qvel[0] = np.inf
            mujoco.mj_step(m, d)
        assert mujoco.get_mju_user_warning() == mine.append and mine == []
        assert len(inner.messages) == 1 and "QPOS" in inner.messages[0]
        assert len(outer.messages) == 2 and "QVEL" in outer.messages[1]
    finally:
        mujoco.set_mju_user_warning(None)


def test_rollout_threads_call_the_handler_without_deadlock(tmp_path):
    """mujoco.rollout on 4 MjData runs its steps on a thread pool; the handler is called from those
    worker threads (the raw probe records their ids) and capture collects every message."""
    done = run_python(f"""
        import sys, threading
        import mujoco, numpy as np
        from mujoco import rollout
        from dynmodels import mjwarn
        m = mujoco.MjModel.from_xml_string({PENDULUM_XML!r})
        n = 4
        s0 = np.zeros((n, mujoco.mj_stateSize(m, mujoco.mjtState.mjSTATE_FULLPHYSICS)))
        s0[:, 1] = np.nan
        ctrl = np.zeros((n, 20, 1))
        threads = []
        mujoco.set_mju_user_warning(lambda msg: threads.append(threading.get_ident()))
        rollout.rollout(m, [mujoco.MjData(m) for _ in range(n)], s0, ctrl, nstep=20)
        mujoco.set_mju_user_warning(None)
        with mjwarn.capture() as log:
            rollout.rollout(m, [mujoco.MjData(m) for _ in range(n)], s0, ctrl, nstep=20)
        main = threading.get_ident()
        sys.stderr.write(repr((len(threads), sum(t != main for t in threads), len(log.messages))))
        """, tmp_path)
    assert done.returncode == 0, done.stderr
    calls, off_main, captured = eval(done.stderr)
    assert calls == 4 and off_main >= 1 and captured == 4  # one warning per MjData
    assert done.stdout == "" and leftovers(tmp_path) == []


def test_capture_is_thread_safe():
    m = mujoco.MjModel.from_xml_string(PENDULUM_XML)
    logs, errors = [], []

    def work():
        try:
            for _ in range(20):
                with mjwarn.capture() as log:
                    d = mujoco.MjData(m)
                    d.qpos[0] = np.nan
                    mujoco.mj_step(m, d)
                logs.append(log)
        except BaseException as err:  # pragma: no cover - reported below
            errors.append(err)

    threads = [threading.Thread(target=work) for _ in range(4)]
    for t in threads:
        t.start()
    for t in threads:
        t.join(60)
    assert not errors and len(logs) == 80
    assert all(any("QPOS" in msg for msg in log.messages) for log in logs)  # its own warning, at least
    assert mujoco.get_mju_user_warning() is None


def test_describe():
    assert mjwarn.describe([]) == ""
    text = mjwarn.describe(["a  b", "a b", "c", "d", "e"], limit=2)
    assert text == 'MuJoCo said: "a b" (2 times); "c"; and 2 other warning(s)'


def test_render_puts_mujocos_warning_in_the_error(tmp_path):
    """render.frames steps in Python: a huge input makes MuJoCo warn (BADCTRL); the warning's text is in
    the SimulationError and nothing reaches stdout, stderr or MUJOCO_LOG.TXT."""
    done = run_python("""
        import numpy as np, dynmodels
        from dynmodels import render
        p = dynmodels.load("pendulum")
        u = np.zeros((50, 1)); u[20] = 1e300
        try:
            render.frames(p, seconds=0.5, u=u, fps=10, size=(32, 32))
        except dynmodels.SimulationError as err:
            raise SystemExit("raised: " + str(err))
        """, tmp_path, timeout=300)
    assert done.stdout == "" and "WARNING" not in done.stderr.replace("raised:", "")
    assert done.stderr.startswith("raised: pendulum: MuJoCo mjWARN_BADCTRL"), done.stderr
    assert 'MuJoCo said: "Nan, Inf or huge value in CTRL at ACTUATOR 0.' in done.stderr
    assert leftovers(tmp_path) == []


def test_an_unstable_run_is_a_silent_simulation_error(tmp_path):
    """The issue's case: an RK4 step beyond the stability limit raises SimulationError, printing nothing
    and writing no MUJOCO_LOG.TXT in the current directory."""
    done = run_python("""
        import dynmodels
        try:
            dynmodels.load("mass_spring_damper").simulate(dt=0.5, t_final=3.0)
        except dynmodels.SimulationError as err:
            raise SystemExit(3)
        """, tmp_path)
    assert done.returncode == 3, done.stderr
    assert done.stdout == "" and done.stderr == ""
    assert leftovers(tmp_path) == []


@pytest.mark.parametrize("feedback", [False, True], ids=["rollout", "feedback"])
def test_a_mujoco_warning_in_simulate_is_silent_and_in_the_error(tmp_path, feedback):
    """A huge input passes the step check but makes MuJoCo warn (BADCTRL), on rollout's path and on the
    feedback path: SimulationError carries MuJoCo's text; stdout, stderr and the cwd stay clean."""
    done = run_python(f"""
        import numpy as np, dynmodels
        p = dynmodels.load("pendulum")
        u = np.zeros((100, 1)); u[50] = 1e300
        if {feedback}:
            u = lambda t, x: [1e300] if t > 0.5 else [0.0]
        try:
            p.simulate(t_final=1.0, u=u)
        except dynmodels.SimulationError as err:
            raise SystemExit("raised: " + str(err))
        """, tmp_path)
    assert done.stderr.startswith("raised: pendulum: MuJoCo mjWARN_BADCTRL"), done.stderr
    assert "WARNING" not in done.stderr and done.stdout == ""
    assert "Nan, Inf or huge value in CTRL" in done.stderr
    assert leftovers(tmp_path) == []


def test_current_is_the_innermost_open_block_of_the_thread():
    assert mjwarn.current() is None
    with mjwarn.capture() as outer:
        assert mjwarn.current() is outer
        with mjwarn.capture() as inner:
            assert mjwarn.current() is inner
            seen = []
            t = threading.Thread(target=lambda: seen.append(mjwarn.current()))
            t.start()
            t.join()
            assert seen == [None]  # another thread has no open block
        assert mjwarn.current() is outer
    assert mjwarn.current() is None
