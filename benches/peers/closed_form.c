// The hand-written closed-form reference in C: the same equations elbow uses, libm's sin and
// cos, -O3 -march=native. Arm parameters come from the command line (elbow info --json).
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <time.h>

#define N 4096
typedef struct { double a, b, d, p1, g1, g2, l1, l2, b1, b2; } K;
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

static inline void fd(const K* k, const double* q, const double* w, const double* tau, double* out) {
  double s2 = sin(q[1]), c2 = cos(q[1]), c1 = cos(q[0]), c12 = cos(q[0] + q[1]);
  double h = k->b * s2, bc = k->b * c2, t2g = k->g2 * c12;
  double r1 = tau[0] + h * (2 * w[0] * w[1] + w[1] * w[1]) - k->g1 * c1 - t2g - k->b1 * w[0];
  double r2 = tau[1] - h * w[0] * w[0] - t2g - k->b2 * w[1];
  double m11 = k->a + 2 * bc, m12 = k->d + bc, inv = 1 / (k->p1 * k->d - bc * bc);
  out[0] = (k->d * r1 - m12 * r2) * inv;
  out[1] = (m11 * r2 - m12 * r1) * inv;
}

static inline void rk4(const K* k, double* x, const double* tau, double dt) {
  double k1[4], k2[4], k3[4], k4[4], y[4], a[2];
  fd(k, x, x + 2, tau, a); k1[0] = x[2]; k1[1] = x[3]; k1[2] = a[0]; k1[3] = a[1];
  for (int i = 0; i < 4; ++i) y[i] = x[i] + 0.5 * dt * k1[i];
  fd(k, y, y + 2, tau, a); k2[0] = y[2]; k2[1] = y[3]; k2[2] = a[0]; k2[3] = a[1];
  for (int i = 0; i < 4; ++i) y[i] = x[i] + 0.5 * dt * k2[i];
  fd(k, y, y + 2, tau, a); k3[0] = y[2]; k3[1] = y[3]; k3[2] = a[0]; k3[3] = a[1];
  for (int i = 0; i < 4; ++i) y[i] = x[i] + dt * k3[i];
  fd(k, y, y + 2, tau, a); k4[0] = y[2]; k4[1] = y[3]; k4[2] = a[0]; k4[3] = a[1];
  for (int i = 0; i < 4; ++i) x[i] += dt / 6 * (k1[i] + 2 * k2[i] + 2 * k3[i] + k4[i]);
}

#define TIME(name, ...)                                         \
  double name;                                                  \
  {                                                             \
    double r[7];                                                \
    for (int rr = 0; rr < 7; ++rr) {                            \
      double t0 = now_ns();                                     \
      for (int p = 0; p < 50; ++p)                              \
        for (int i = 0; i < N; ++i) { __VA_ARGS__; }            \
      r[rr] = (now_ns() - t0) / (50.0 * N);                     \
    }                                                           \
    qsort(r, 7, sizeof r[0], cmp);                              \
    name = r[3];                                                \
  }

int main(int argc, char** argv) {
  // m1 m2 l1 l2 lc1 lc2 I1 I2 g b1 b2
  double p[11];
  for (int i = 0; i < 11; ++i) p[i] = atof(argv[i + 1]);
  K k = {p[6] + p[7] + p[0] * p[4] * p[4] + p[1] * (p[2] * p[2] + p[5] * p[5]), p[1] * p[2] * p[5], p[7] + p[1] * p[5] * p[5],
         p[6] + p[0] * p[4] * p[4] + p[1] * p[2] * p[2], p[8] * (p[0] * p[4] + p[1] * p[2]), p[8] * p[1] * p[5], p[2], p[3], p[9], p[10]};
  srand(7);
  for (int i = 0; i < N; ++i)
    for (int j = 0; j < 2; ++j) {
      qs[i][j] = 3.0 * (2.0 * rand() / RAND_MAX - 1);
      vs[i][j] = 4.0 * (2.0 * rand() / RAND_MAX - 1);
      taus[i][j] = 10.0 * (2.0 * rand() / RAND_MAX - 1);
    }
  volatile double sink = 0;
  double acc = 0, out[2];
  TIME(t_fk, { acc += k.l1 * cos(qs[i][0]) + k.l2 * cos(qs[i][0] + qs[i][1]) + k.l1 * sin(qs[i][0]) + k.l2 * sin(qs[i][0] + qs[i][1]); });
  TIME(t_mm, { double c2 = cos(qs[i][1]); acc += k.a + 2 * k.b * c2 + k.d + k.b * c2; });
  TIME(t_fd, { fd(&k, qs[i], vs[i], taus[i], out); acc += out[0]; });
  TIME(t_rk4, { double x[4] = {qs[i][0], qs[i][1], vs[i][0], vs[i][1]}; rk4(&k, x, taus[i], 1e-3); acc += x[0]; });
  sink = acc;
  printf("{\"fk\":%.1f,\"mass_matrix\":%.1f,\"forward_dynamics\":%.1f,\"step_rk4\":%.1f,\"sink\":%g}\n", t_fk, t_mm, t_fd, t_rk4, (double)sink);
  return 0;
}
