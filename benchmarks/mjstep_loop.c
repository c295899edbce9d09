// The engine's limit for benchmarks/run.py: a bare C mj_step loop on a compiled model.
//
//   mjstep_loop [--plugin-dir DIR] [--plugin LIB] MODEL.mjb INIT.bin NSTEP REPEATS
//
// --plugin-dir: mj_loadAllPluginLibraries(DIR) (MuJoCo's bundled plugins, as the Python bindings load
// them); --plugin: mj_loadPluginLibrary(LIB) (dynmodels' own plugin library), both before mj_loadModel.
// INIT.bin holds raw doubles: the ctrl vector (nu) held at every step, then K >= 1 initial states (rows)
// of mj_stateSize(m, mjSTATE_FULLPHYSICS) doubles each. Each repeat steps every row NSTEP times: the
// data set to the row's state (mj_setState, a cold qacc_warmstart, as mujoco.rollout starts a row), then
// NSTEP mj_step calls (ctrl copied in before each step, as mujoco.rollout does, and the full-physics
// state recorded after each, as a trajectory must be), timed with clock_gettime(CLOCK_MONOTONIC) over
// all K rows. One row is a single trajectory; K rows are a batch's work on one core. mjcb_time is left
// NULL (C's default: no profiling timer).
// Prints one JSON object: the best and all repeats' steps per second (K NSTEP steps a repeat) and the
// state after the last row's NSTEP steps.

#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include <mujoco/mujoco.h>

static double now(void) {
  struct timespec ts;
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

static int usage(void) {
  fprintf(stderr, "usage: mjstep_loop [--plugin-dir DIR] [--plugin LIB] MODEL.mjb INIT.bin NSTEP REPEATS\n");
  return 2;
}

int main(int argc, char** argv) {
  const char* plugin_dir = NULL;
  const char* plugin_lib = NULL;
  int i = 1;
  while (i < argc && strncmp(argv[i], "--", 2) == 0) {
    if (i + 1 >= argc) return usage();
    if (strcmp(argv[i], "--plugin-dir") == 0) {
      plugin_dir = argv[i + 1];
    } else if (strcmp(argv[i], "--plugin") == 0) {
      plugin_lib = argv[i + 1];
    } else {
      return usage();
    }
    i += 2;
  }
  if (argc - i != 4) return usage();
  const char* model_path = argv[i];
  const char* init_path = argv[i + 1];
  long nstep = atol(argv[i + 2]);
  int repeats = atoi(argv[i + 3]);
  if (nstep < 1 || repeats < 1) return usage();

  if (plugin_dir) mj_loadAllPluginLibraries(plugin_dir, NULL);
  if (plugin_lib) mj_loadPluginLibrary(plugin_lib);

  mjModel* m = mj_loadModel(model_path, NULL);
  if (!m) {
    fprintf(stderr, "mjstep_loop: could not load %s\n", model_path);
    return 1;
  }
  mjData* d = mj_makeData(m);
  int nstate = mj_stateSize(m, mjSTATE_FULLPHYSICS);
  int nu = m->nu;
  // the file's size gives K: nu + K nstate doubles
  FILE* f = fopen(init_path, "rb");
  if (!f) {
    fprintf(stderr, "mjstep_loop: could not open %s\n", init_path);
    return 1;
  }
  fseek(f, 0, SEEK_END);
  long bytes = ftell(f);
  rewind(f);
  size_t ndouble = (size_t)bytes / sizeof(mjtNum);
  if (bytes % (long)sizeof(mjtNum) || ndouble < (size_t)(nu + nstate) || (ndouble - (size_t)nu) % (size_t)nstate) {
    fprintf(stderr, "mjstep_loop: %s holds %ld bytes, expected nu + K nstate doubles (nu = %d, nstate = %d, K >= 1)\n",
            init_path, bytes, nu, nstate);
    fclose(f);
    return 1;
  }
  long nrow = (long)((ndouble - (size_t)nu) / (size_t)nstate);
  mjtNum* init = (mjtNum*)malloc(sizeof(mjtNum) * ndouble);
  size_t got = fread(init, sizeof(mjtNum), ndouble, f);
  fclose(f);
  if (!init || got != ndouble) {
    fprintf(stderr, "mjstep_loop: could not read %s\n", init_path);
    return 1;
  }
  const mjtNum* ctrl = init;
  const mjtNum* rows = init + nu;

  double* rates = (double*)malloc(sizeof(double) * (size_t)repeats);
  // the trajectories: the full-physics state after every step of every row, as any program that returns
  // them records them
  size_t nrecord = (size_t)nrow * (size_t)nstep;
  mjtNum* states = (mjtNum*)malloc(sizeof(mjtNum) * (size_t)nstate * nrecord);
  if (!states) {
    fprintf(stderr, "mjstep_loop: no memory for %zu states of %d numbers\n", nrecord, nstate);
    return 1;
  }
  memset(states, 0, sizeof(mjtNum) * (size_t)nstate * nrecord);  // touched once, before any timing
  double best = 0;
  for (int r = 0; r < repeats; r++) {
    mj_resetData(m, d);
    double t0 = now();
    mjtNum* out = states;
    for (long row = 0; row < nrow; row++) {
      mj_setState(m, d, rows + (size_t)row * (size_t)nstate, mjSTATE_FULLPHYSICS);
      memset(d->qacc_warmstart, 0, sizeof(mjtNum) * (size_t)m->nv);
      for (long k = 0; k < nstep; k++) {
        memcpy(d->ctrl, ctrl, sizeof(mjtNum) * (size_t)nu);
        mj_step(m, d);
        mj_getState(m, d, out, mjSTATE_FULLPHYSICS);
        out += nstate;
      }
    }
    double elapsed = now() - t0;
    rates[r] = (double)nrecord / elapsed;
    if (rates[r] > best) best = rates[r];
  }

  mjtNum* final_state = (mjtNum*)malloc(sizeof(mjtNum) * (size_t)nstate);
  mj_getState(m, d, final_state, mjSTATE_FULLPHYSICS);
  printf("{\"mj_version\": \"%s\", \"nstep\": %ld, \"steps_per_s\": %.6g, \"repeats\": [", mj_versionString(), nstep,
         best);
  for (int r = 0; r < repeats; r++) printf("%s%.6g", r ? ", " : "", rates[r]);
  printf("], \"final_state\": [");
  for (int k = 0; k < nstate; k++) printf("%s%.17g", k ? ", " : "", final_state[k]);
  printf("]}\n");

  free(final_state);
  free(rates);
  free(states);
  free(init);
  mj_deleteData(d);
  mj_deleteModel(m);
  return 0;
}
