// Pinocchio's analytic ABA derivatives on elbow's exported URDF, per call: what
// `elbow bench`'s `dynamics_derivatives` computes (q̈ with ∂q̈/∂q, ∂q̈/∂q̇ and M⁻¹ = ∂q̈/∂τ).
// Over 4096 pre-drawn random states, median of 7 rounds, as pinocchio_bench.cpp. Built and run
// by run_optim.sh. Prints {"dynamics_derivatives": ns, "forward_dynamics": ns, "sink": ...}.
#include <pinocchio/algorithm/aba-derivatives.hpp>
#include <pinocchio/algorithm/aba.hpp>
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
  if (argc < 3) {
    std::fprintf(stderr, "usage: %s ARM.urdf GRAVITY\n", argv[0]);
    return 2;
  }
  Model model;
  pinocchio::urdf::buildModel(argv[1], model);
  model.gravity.linear() << 0, 0, -std::atof(argv[2]);
  Data data(model);
  const int N = 4096, reps = 100000;
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> u(-1, 1);
  std::vector<Eigen::VectorXd> q(N), v(N), tau(N);
  for (int i = 0; i < N; ++i) {
    Eigen::Vector2d a(3 * u(rng), 3 * u(rng));
    q[i] = Eigen::VectorXd(model.nq);
    if (model.nq == 4) {
      q[i] << std::cos(a[0]), std::sin(a[0]), std::cos(a[1]), std::sin(a[1]);  // continuous joints
    } else {
      q[i] = a;
    }
    v[i] = Eigen::Vector2d(4 * u(rng), 4 * u(rng));
    tau[i] = Eigen::Vector2d(10 * u(rng), 10 * u(rng));
  }
  double sink = 0;
  double fd = time_ns(reps, [&](int i) { aba(model, data, q[i % N], v[i % N], tau[i % N]); sink += data.ddq[0]; });
  double dd = time_ns(reps, [&](int i) {
    computeABADerivatives(model, data, q[i % N], v[i % N], tau[i % N]);
    sink += data.ddq[0] + data.ddq_dq(1, 0) + data.ddq_dv(0, 1) + data.Minv(0, 1);
  });
  std::printf("{\"forward_dynamics\":%.1f,\"dynamics_derivatives\":%.1f,\"sink\":%g}\n", fd, dd, sink);
}
