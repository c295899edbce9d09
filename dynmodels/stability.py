"""The largest stable step of MuJoCo's integrators at a state, from the linearization there.

A run whose step is beyond its integrator's stability limit does not fail: it returns numbers that grow
without bound or ring, and no MuJoCo warning fires until they overflow. So every MuJoCo run is checked
before it starts. The model is linearized at (x0, u0) in MuJoCo's own coordinates (qpos, qvel, act):
the continuous Jacobian A of (qvel, qacc, act_dot) by central differences of ``mj_forward``, whose
eigenvalues are the modes. One step of size h maps a mode to

- RK4 (MuJoCo's classic 4-stage Runge-Kutta on the whole state): R(h lambda) with
  R(z) = 1 + z + z^2/2 + z^3/6 + z^4/24 (exact for the linearization);
- Euler (semi-implicit, with implicit joint damping), implicit and implicitfast: the eigenvalues of
  the discrete transition matrix that MuJoCo's own ``mjd_transitionFD`` measures on one step at h.

A step is unstable when a mode that does not grow physically (Re lambda <= 0) is amplified by more than
1 + ``GROWTH_TOL`` per step; modes that grow by themselves (the inverted pendulum) are physics, not
the integrator's doing. For the transition matrix, whose eigenvalues cannot be paired with the
continuous ones reliably, that is: no more eigenvalues beyond 1 + ``GROWTH_TOL`` than modes that grow.
The largest stable step is found by bisection on h.
"""

from __future__ import annotations

import copy
import ctypes
import math
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass

import mujoco
import numpy as np

from . import plugins

GROWTH_TOL = 1e-6  # per step: far above the Jacobians' difference error (~1e-9), far below real growth
_EPS = 1e-6  # relative central-difference step


@dataclass(frozen=True)
class Mode:
    """One eigenvalue of the continuous linearization and the coordinates it mostly moves."""

    eigenvalue: complex
    coordinates: tuple[str, ...]

    def describe(self) -> str:
        lam = self.eigenvalue
        if abs(lam.imag) > 1e-9 * abs(lam):
            what = (f"lambda = {lam.real:.4g} +- {abs(lam.imag):.4g}j 1/s ({abs(lam.imag):.4g} rad/s, "
                    f"period {2 * math.pi / abs(lam.imag):.3g} s)")
        else:
            what = f"lambda = {lam.real:.4g} 1/s (time constant {1 / abs(lam.real):.3g} s)" if lam.real else \
                "lambda = 0"
        return f"{what}, mostly in the {', '.join(self.coordinates)}"


def coordinate_names(m) -> list[str]:
    """Names of MuJoCo's tangent coordinates (dq, qvel, act), from the joints and actuators."""
    def dof(i):
        j = m.dof_jntid[i]
        return m.joint(j).name or f"dof {i}"
    acts = [i for i in range(m.nu) if m.actuator_actnum[i] > 0]
    act_names = []
    for i in acts:
        act_names += [f"activation of {m.actuator(i).name or f'actuator {i}'}"] * int(m.actuator_actnum[i])
    return ([f"position of {dof(i)}" for i in range(m.nv)] + [f"velocity of {dof(i)}" for i in range(m.nv)]
            + act_names)


def jacobian(m, d, qpos, qvel, act, ctrl) -> np.ndarray:
    """The continuous Jacobian of (qvel, qacc, act_dot) w.r.t. (dq, qvel, act), by central differences of
    ``mj_forward`` on the scratch data ``d`` (which it overwrites)."""
    return jacobians(m, d, *(np.asarray(a, float)[None] for a in (qpos, qvel, act, ctrl)))[0]


def jacobians(m, d, qpos, qvel, act, ctrl, helpers=()) -> np.ndarray:
    """``jacobian`` at K states at once: rows (K, nq), (K, nv), (K, na), (K, nu) -> (K, n, n). Each state's
    differences start from a reset ``d`` (no warm start left from the state before), so each Jacobian
    has the bits a single ``jacobian`` call gives it. The perturbed states are made for all K up front and
    the loop holds only the mj_forward calls and the copies in and out. ``helpers``: more MjData of
    ``m``, each for one more thread evaluating a share of the states (a batch's check, on the cores of
    the rollout pool)."""
    nv, na = m.nv, m.na
    n = 2 * nv + na
    K = len(qpos)
    z = np.concatenate([np.zeros((K, nv)), qvel, act], axis=1)
    scale = np.concatenate([np.abs(qpos) if m.nq == nv else np.ones((K, nv)), np.abs(z[:, nv:])], axis=1)
    h = _EPS * np.maximum(1.0, scale)  # (K, n)
    # zz[k, i, 0]: z[k] with coordinate i moved up by h; zz[k, i, 1]: then down by 2h (the same arithmetic
    # as one state's loop: (z + h) - 2h, not z - h)
    zz = np.repeat(np.repeat(z[:, None, None, :], n, axis=1), 2, axis=2)
    i = np.arange(n)
    up = z[:, i, ] + h
    zz[:, i, 0, i] = up
    zz[:, i, 1, i] = up - 2 * h
    dq, v, a = zz[..., :nv], zz[..., nv:2 * nv], zz[..., 2 * nv:]
    # each perturbed state as one row of (qpos, qvel, act), set by one mj_setState call in the loop;
    # qpos = qpos0 moved by dq through mj_integratePos (for hinge and slide joints it adds dq, the bits of
    # numpy's +, done here for all rows at once)
    simple = m.nq == nv and bool(np.isin(m.jnt_type, (mujoco.mjtJoint.mjJNT_HINGE, mujoco.mjtJoint.mjJNT_SLIDE)).all())
    rows = np.empty((K, n, 2, m.nq + nv + na))
    if simple:
        rows[..., :m.nq] = qpos[:, None, None, :] + dq
    else:
        for k, j, side in np.ndindex(K, n, 2):
            rows[k, j, side, :m.nq] = qpos[k]
            mujoco.mj_integratePos(m, rows[k, j, side, :m.nq], dq[k, j, side], 1.0)
    rows[..., m.nq:m.nq + nv], rows[..., m.nq + nv:] = v, a
    rates = np.empty((K, n, 2, nv + na))
    ctrl = np.ascontiguousarray(ctrl, dtype=float).reshape(K, m.nu)
    fn = plugins.forward_rates()
    if fn is not None:  # the same loop in C (dynmodels/plugins/jacobian.c), on len(helpers) + 1 threads
        ptr = ctypes.POINTER(ctypes.c_double)

        def evaluate(data, a, b):  # states a..b-1; ctypes lets go of the GIL for the call
            if fn(m._address, data._address, b - a, 2 * n, rows[a:b].ctypes.data_as(ptr),
                  ctrl[a:b].ctypes.data_as(ptr), rates[a:b].ctypes.data_as(ptr)):
                raise ValueError("dm_forward_rates refused its arguments")

        datas = [d, *helpers][:max(1, K // 32)]  # a thread is worth it for 32 states or more
        edges = np.linspace(0, K, len(datas) + 1).astype(int)
        if len(datas) == 1:
            evaluate(d, 0, K)
        else:
            with ThreadPoolExecutor(len(datas) - 1) as pool:
                done = [pool.submit(evaluate, data, a, b) for data, a, b in zip(datas[1:], edges[1:-1], edges[2:])]
                evaluate(d, edges[0], edges[1])
                for job in done:
                    job.result()
    else:
        spec = int(mujoco.mjtState.mjSTATE_QPOS | mujoco.mjtState.mjSTATE_QVEL | mujoco.mjtState.mjSTATE_ACT)
        forward, set_state, reset = mujoco.mj_forward, mujoco.mj_setState, mujoco.mj_resetData
        ct, qacc, act_dot = d.ctrl, d.qacc, d.act_dot  # views, looked up once
        for k in range(K):
            reset(m, d)  # no warm start left from earlier calls: the same answer every time
            ct[:] = ctrl[k]
            for row, rate in zip(rows[k].reshape(2 * n, -1), rates[k].reshape(2 * n, -1)):
                set_state(m, d, row, spec)
                forward(m, d)
                rate[:nv] = qacc
                if na:
                    rate[nv:] = act_dot
    A = np.zeros((K, n, n))
    A[:, :nv, nv:2 * nv] = np.eye(nv)  # d(dq)/dt = qvel exactly
    A[:, nv:, :] = np.swapaxes((rates[:, :, 0] - rates[:, :, 1]) / (2 * h[:, :, None]), 1, 2)
    return A


def stable_at(m, d, qpos, qvel, act, ctrl, h: float, helpers=()) -> np.ndarray:
    """(K,) bool: whether a step h of ``m``'s integrator is stable (as ``StepLimit.stable``) at each of K
    states, with finite derivatives there. RK4 (the models' default) is decided from all K Jacobians at
    once; the other integrators take one ``StepLimit`` each."""
    if m.opt.integrator != mujoco.mjtIntegrator.mjINT_RK4:
        out = np.empty(len(qpos), bool)
        for k in range(len(qpos)):
            limit = StepLimit(m, d, qpos[k], qvel[k], act[k], ctrl[k])
            out[k] = limit.finite and limit.stable(h)
        return out
    A = jacobians(m, d, qpos, qvel, act, ctrl, helpers)
    finite = np.isfinite(A).all(axis=(1, 2))
    lam = np.linalg.eigvals(np.where(finite[:, None, None], A, 0.0))
    scale = np.maximum(1.0, np.abs(lam).max(axis=1, initial=0.0))
    growing = lam.real > 1e-6 * scale[:, None]
    mu = np.where(growing, 0.0, np.abs(_rk4(h * lam)))
    return finite & (mu.max(axis=1, initial=0.0) - 1.0 <= GROWTH_TOL)


def _rk4(z):
    return 1 + z + z**2 / 2 + z**3 / 6 + z**4 / 24


class StepLimit:
    """The stability of one MuJoCo model ``m`` (its integrator) at one state and input, for steps h.

    ``d`` is scratch data of ``m`` for the Jacobian (mj_forward does not depend on the step or the
    integrator, so any model of the same physics serves)."""

    def __init__(self, m, d, qpos, qvel, act, ctrl):
        self.model = m
        self.state = (np.array(qpos, float), np.array(qvel, float), np.array(act, float), np.array(ctrl, float))
        A = jacobian(m, d, *self.state)
        self.finite = bool(np.isfinite(A).all())
        self.A = A if self.finite else np.zeros_like(A)  # no modes to speak of: the caller says so
        self.eigenvalues = np.linalg.eigvals(self.A)
        lam = self.eigenvalues
        scale = max(1.0, float(np.abs(lam).max(initial=0.0)))
        # modes that grow by themselves (the inverted pendulum, the flung theta-r load): physics, whose
        # growth the integrator need not bound; every other mode must not grow
        self.growing = lam.real > 1e-6 * scale
        self.rk4 = m.opt.integrator == mujoco.mjtIntegrator.mjINT_RK4
        self._transition_model = None

    @property
    def fastest(self) -> Mode | None:
        """The mode of largest |lambda| and the coordinates it mostly moves."""
        lam, vectors = np.linalg.eig(self.A)
        if not len(lam):
            return None
        k = int(np.argmax(np.abs(lam)))
        v = np.abs(vectors[:, k])
        names = coordinate_names(self.model)
        return Mode(complex(lam[k]), tuple(names[i] for i in np.flatnonzero(v >= 0.5 * v.max())))

    def amplification(self, h: float) -> float:
        """How much the fastest-growing mode that should not grow grows in one step h, as the factor's
        excess over 1: > 0 means unstable. For RK4 the modes are the eigenvalues (R(h lambda)); for the
        other integrators, the transition matrix's eigenvalues beyond as many as physically grow."""
        if self.rk4:
            mu = np.abs(_rk4(h * self.eigenvalues[~self.growing]))
            return float(mu.max(initial=0.0) - 1.0)
        mu = np.sort(np.abs(np.linalg.eigvals(self._transition(h))))[::-1]
        k = int(self.growing.sum())
        return float(mu[k] - 1.0) if len(mu) > k else -1.0

    def _transition(self, h: float) -> np.ndarray:
        if self._transition_model is None:
            m = copy.copy(self.model)
            self._transition_model = m, mujoco.MjData(m)
        m, d = self._transition_model
        m.opt.timestep = h
        qpos, qvel, act, ctrl = self.state
        mujoco.mj_resetData(m, d)
        d.qpos[:], d.qvel[:], d.act[:], d.ctrl[:] = qpos, qvel, act, ctrl
        n = 2 * m.nv + m.na
        A = np.zeros((n, n))
        mujoco.mjd_transitionFD(m, d, _EPS, True, A, None, None, None)
        return A

    def stable(self, h: float) -> bool:
        return self.amplification(h) <= GROWTH_TOL

    def largest_stable_step(self, start: float, upto: float = 1e6) -> float:
        """The largest stable h (relative accuracy 1e-6), searched from ``start``; inf if every step up
        to ``upto`` times ``start`` is stable."""
        lo = hi = float(start)
        if self.stable(lo):
            while self.stable(hi):
                lo, hi = hi, 2.0 * hi
                if hi > upto * start:
                    return math.inf
        else:
            while not self.stable(lo):
                hi, lo = lo, lo / 2.0
                if lo < 1e-12 * start:
                    return 0.0
        while hi - lo > 1e-6 * lo:
            mid = 0.5 * (lo + hi)
            lo, hi = (mid, hi) if self.stable(mid) else (lo, mid)
        return lo
