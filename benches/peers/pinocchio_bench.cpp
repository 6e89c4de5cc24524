// Pinocchio timings on elbow's exported URDF: the same operations `elbow bench` times, over
// the same kind of pre-drawn random states. Built and run by run.sh.
#include <pinocchio/algorithm/aba.hpp>
#include <pinocchio/algorithm/crba.hpp>
#include <pinocchio/algorithm/frames.hpp>
#include <pinocchio/algorithm/jacobian.hpp>
#include <pinocchio/algorithm/joint-configuration.hpp>
#include <pinocchio/algorithm/kinematics.hpp>
#include <pinocchio/algorithm/rnea.hpp>
#include <pinocchio/parsers/urdf.hpp>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <random>
#include <vector>

using namespace pinocchio;

template <class F> double time_ns(int n, F f) {
  std::vector<double> rounds;
  for (int r = 0; r < 7; ++r) {
    auto t0 = std::chrono::steady_clock::now();
    for (int i = 0; i < n; ++i) f(i);
    auto t1 = std::chrono::steady_clock::now();
    rounds.push_back(std::chrono::duration<double, std::nano>(t1 - t0).count() / n);
  }
  std::sort(rounds.begin(), rounds.end());
  return rounds[3];
}

int main(int argc, char** argv) {
  Model model;
  pinocchio::urdf::buildModel(argv[1], model);
  model.gravity.linear() << 0, 0, -9.81;
  Data data(model);
  const int N = 4096, reps = 200000;
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> u(-1, 1);
  std::vector<Eigen::VectorXd> q(N), v(N), tau(N);
  for (int i = 0; i < N; ++i) {
    Eigen::Vector2d a(3 * u(rng), 3 * u(rng));
    q[i] = Eigen::VectorXd(model.nq);
    q[i] << std::cos(a[0]), std::sin(a[0]), std::cos(a[1]), std::sin(a[1]);  // continuous joints
    v[i] = Eigen::Vector2d(4 * u(rng), 4 * u(rng));
    tau[i] = Eigen::Vector2d(10 * u(rng), 10 * u(rng));
  }
  const FrameIndex tip = model.getFrameId("tip");
  double sink = 0;
  Data::Matrix6x J(6, model.nv);
  double fk = time_ns(reps, [&](int i) { framesForwardKinematics(model, data, q[i % N]); sink += data.oMf[tip].translation()[0]; });
  double jac = time_ns(reps, [&](int i) { J.setZero(); computeFrameJacobian(model, data, q[i % N], tip, LOCAL_WORLD_ALIGNED, J); sink += J(0, 0); });
  double mm = time_ns(reps, [&](int i) { crba(model, data, q[i % N]); sink += data.M(0, 1); });
  double id = time_ns(reps, [&](int i) { rnea(model, data, q[i % N], v[i % N], tau[i % N]); sink += data.tau[0]; });
  double fd = time_ns(reps, [&](int i) { aba(model, data, q[i % N], v[i % N], tau[i % N]); sink += data.ddq[0]; });
  const double dt = 1e-3;
  Eigen::VectorXd qn(model.nq), vn(model.nv), k1(model.nv), k2(model.nv), k3(model.nv), k4(model.nv), a1(model.nv), a2(model.nv), a3(model.nv), a4(model.nv);
  double rk4 = time_ns(reps / 4, [&](int i) {
    const auto& q0 = q[i % N]; const auto& v0 = v[i % N]; const auto& t = tau[i % N];
    a1 = aba(model, data, q0, v0, t); k1 = v0;
    integrate(model, q0, (0.5 * dt) * k1, qn); vn = v0 + 0.5 * dt * a1; a2 = aba(model, data, qn, vn, t); k2 = vn;
    integrate(model, q0, (0.5 * dt) * k2, qn); vn = v0 + 0.5 * dt * a2; a3 = aba(model, data, qn, vn, t); k3 = vn;
    integrate(model, q0, dt * k3, qn); vn = v0 + dt * a3; a4 = aba(model, data, qn, vn, t); k4 = vn;
    integrate(model, q0, (dt / 6) * (k1 + 2 * k2 + 2 * k3 + k4), qn);
    sink += qn[0] + (v0 + (dt / 6) * (a1 + 2 * a2 + 2 * a3 + a4))[0];
  });
  double sie = time_ns(reps, [&](int i) {
    vn = v[i % N] + dt * aba(model, data, q[i % N], v[i % N], tau[i % N]);
    integrate(model, q[i % N], dt * vn, qn);
    sink += qn[0];
  });
  std::printf("{\"fk\":%.1f,\"jacobian\":%.1f,\"mass_matrix\":%.1f,\"inverse_dynamics\":%.1f,\"forward_dynamics\":%.1f,\"step_rk4\":%.1f,\"step_semi_implicit_euler\":%.1f,\"sink\":%g}\n",
              fk, jac, mm, id, fd, rk4, sie, sink);
}
