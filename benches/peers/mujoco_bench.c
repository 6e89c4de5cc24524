// MuJoCo timings on elbow's exported MJCF, the same operations `elbow bench` times.
// Built and run by run.sh.
#include <mujoco/mujoco.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <time.h>

#define N 4096
static double qs[N][2], vs[N][2], taus[N][2];

static double now_ns(void) {
  struct timespec t;
  clock_gettime(CLOCK_MONOTONIC, &t);
  return t.tv_sec * 1e9 + t.tv_nsec;
}

static int cmp(const void* a, const void* b) {
  double x = *(const double*)a, y = *(const double*)b;
  return (x > y) - (x < y);
}

static void load(mjData* d, int i) {
  d->qpos[0] = qs[i][0]; d->qpos[1] = qs[i][1];
  d->qvel[0] = vs[i][0]; d->qvel[1] = vs[i][1];
  d->ctrl[0] = taus[i][0]; d->ctrl[1] = taus[i][1];
}

#define TIME(name, reps, body)                                     \
  double name;                                                     \
  {                                                                \
    double r[7];                                                   \
    for (int k = 0; k < 7; ++k) {                                  \
      double t0 = now_ns();                                        \
      for (int i = 0; i < reps; ++i) { load(d, i % N); body; }     \
      r[k] = (now_ns() - t0) / reps;                               \
    }                                                              \
    qsort(r, 7, sizeof r[0], cmp);                                 \
    name = r[3];                                                   \
  }

int main(int argc, char** argv) {
  char err[1000];
  mjModel* m = mj_loadXML(argv[1], NULL, err, sizeof err);
  if (!m) { fprintf(stderr, "%s\n", err); return 1; }
  mjData* d = mj_makeData(m);
  srand(7);
  for (int i = 0; i < N; ++i) {
    for (int j = 0; j < 2; ++j) {
      qs[i][j] = 3.0 * (2.0 * rand() / RAND_MAX - 1);
      vs[i][j] = 4.0 * (2.0 * rand() / RAND_MAX - 1);
      taus[i][j] = 10.0 * (2.0 * rand() / RAND_MAX - 1);
    }
  }
  int tip = mj_name2id(m, mjOBJ_SITE, "tip");
  double jacp[6], M[4], sink = 0;
  const int reps = 200000;
  TIME(fk, reps, { mj_kinematics(m, d); sink += d->site_xpos[3 * tip]; });
  TIME(jac, reps, { mj_kinematics(m, d); mj_comPos(m, d); mj_jacSite(m, d, jacp, NULL, tip); sink += jacp[0]; });
  TIME(mm, reps, { mj_kinematics(m, d); mj_comPos(m, d); mj_crb(m, d); mj_fullM(m, d, M); sink += M[1]; });
  TIME(id, reps, { mj_kinematics(m, d); mj_comPos(m, d); mj_comVel(m, d); mj_rne(m, d, 0, d->qfrc_inverse); sink += d->qfrc_inverse[0]; });
  TIME(fd, reps, { mj_forward(m, d); sink += d->qacc[0]; });
  m->opt.integrator = mjINT_RK4;
  TIME(rk4, reps, { mj_step(m, d); sink += d->qpos[0]; });
  m->opt.integrator = mjINT_EULER;
  TIME(euler, reps, { mj_step(m, d); sink += d->qpos[0]; });
  printf("{\"fk\":%.1f,\"jacobian\":%.1f,\"mass_matrix\":%.1f,\"inverse_dynamics\":%.1f,\"forward_dynamics\":%.1f,\"step_rk4\":%.1f,\"step_semi_implicit_euler\":%.1f,\"sink\":%g}\n",
         fk, jac, mm, id, fd, rk4, euler, sink);
  mj_deleteData(d);
  mj_deleteModel(m);
  return 0;
}
