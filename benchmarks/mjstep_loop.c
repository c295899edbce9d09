// The engine's limit for benchmarks/run.py: a bare C mj_step loop on a compiled model.
//
//   mjstep_loop [--plugin-dir DIR] [--plugin LIB] MODEL.mjb INIT.bin NSTEP REPEATS
//
// --plugin-dir: mj_loadAllPluginLibraries(DIR) (MuJoCo's bundled plugins, as the Python bindings load
// them); --plugin: mj_loadPluginLibrary(LIB) (dynmodels' own plugin library), both before mj_loadModel.
// INIT.bin holds raw doubles: the ctrl vector (nu) held at every step, then the initial state
// (mj_stateSize(m, mjSTATE_FULLPHYSICS) doubles). Each repeat resets the data to that state and times
// NSTEP mj_step calls (ctrl copied in before each step, as mujoco.rollout does, and the full-physics
// state recorded after each, as a trajectory must be) with clock_gettime(CLOCK_MONOTONIC). mjcb_time is left NULL (C's default: no profiling timer).
// Prints one JSON object: the best and all repeats' steps per second and the state after NSTEP steps.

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
  mjtNum* init = (mjtNum*)malloc(sizeof(mjtNum) * (size_t)(nu + nstate + 1));
  FILE* f = fopen(init_path, "rb");
  if (!f) {
    fprintf(stderr, "mjstep_loop: could not open %s\n", init_path);
    return 1;
  }
  size_t got = fread(init, sizeof(mjtNum), (size_t)(nu + nstate + 1), f);
  fclose(f);
  if (got != (size_t)(nu + nstate)) {
    fprintf(stderr, "mjstep_loop: %s holds %zu doubles, expected nu + nstate = %d + %d\n", init_path, got, nu,
            nstate);
    return 1;
  }
  const mjtNum* ctrl = init;
  const mjtNum* state = init + nu;

  double* rates = (double*)malloc(sizeof(double) * (size_t)repeats);
  // the trajectory: the full-physics state after every step, as any program that returns one records it
  mjtNum* states = (mjtNum*)malloc(sizeof(mjtNum) * (size_t)nstate * (size_t)nstep);
  if (!states) {
    fprintf(stderr, "mjstep_loop: no memory for %ld states of %d numbers\n", nstep, nstate);
    return 1;
  }
  double best = 0;
  for (int r = 0; r < repeats; r++) {
    mj_resetData(m, d);
    mj_setState(m, d, state, mjSTATE_FULLPHYSICS);
    double t0 = now();
    for (long k = 0; k < nstep; k++) {
      memcpy(d->ctrl, ctrl, sizeof(mjtNum) * (size_t)nu);
      mj_step(m, d);
      mj_getState(m, d, states + (size_t)k * (size_t)nstate, mjSTATE_FULLPHYSICS);
    }
    double elapsed = now() - t0;
    rates[r] = (double)nstep / elapsed;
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
