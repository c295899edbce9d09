// Not a plugin: the inner loop of dynmodels.stability.jacobians, called through ctypes. A batch's step
// check evaluates mj_forward at 2n perturbed states of each of its K states; in Python each evaluation
// costs several microseconds of interpreter time beside MuJoCo's own, here none. The operations are the
// Python loop's, in its order, so every Jacobian keeps its bits.
#include "plugins.h"

// For k < K: reset d, copy ctrl[k] (nu numbers), then for each of the R rows of state k (qpos, qvel, act
// laid out as mjSTATE_QPOS | mjSTATE_QVEL | mjSTATE_ACT) set the state, mj_forward, and write qacc and
// act_dot (nv + na numbers) to rates. Returns 0, or -1 for a bad argument.
int dm_forward_rates(const mjModel* m, mjData* d, int K, int R, const mjtNum* rows, const mjtNum* ctrl,
                     mjtNum* rates) {
  if (!m || !d || K < 0 || R < 0 || (K && R && (!rows || !rates)) || (K && m->nu && !ctrl)) {
    return -1;
  }
  const int spec = mjSTATE_QPOS | mjSTATE_QVEL | mjSTATE_ACT;
  const int nrow = m->nq + m->nv + m->na;
  const int nrate = m->nv + m->na;
  for (int k = 0; k < K; k++) {
    mj_resetData(m, d);  // no warm start left from the state before: the bits of a single Jacobian
    mju_copy(d->ctrl, ctrl + (size_t)k * m->nu, m->nu);
    for (int r = 0; r < R; r++) {
      size_t i = (size_t)k * R + r;
      mj_setState(m, d, rows + i * nrow, spec);
      mj_forward(m, d);
      mju_copy(rates + i * nrate, d->qacc, m->nv);
      mju_copy(rates + i * nrate + m->nv, d->act_dot, m->na);
    }
  }
  return 0;
}
