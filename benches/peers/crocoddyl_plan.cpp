// crocoddyl on elbow's swing-up problem, exactly: built and run by validation/peers_plan.py
// (through benches/peers/run_optim.sh) against the pip wheel's headers and library.
//
// elbow's problem is x_{k+1} = RK4(x_k, τ_k, dt), J = Σ_{k<N} dt (e_kᵀ Q e_k + τ_kᵀ R τ_k)
// + e_Nᵀ Q_f e_N, |τ_2| ≤ limit, τ_1 = 0. crocoddyl's IntegratedActionModelRK integrates the
// running cost by RK4's quadrature over the stages, not at the knot. So:
//   * the differential model's cost is the torque term only, constant over a step (τ held),
//     which RK4's quadrature integrates exactly (dt/6 (1 + 2 + 2 + 1) τᵀRτ = dt τᵀRτ);
//   * KnotRK4 adds the state term dt e_kᵀ Q e_k at the knot x_k, with its gradient and
//     Hessian (exact here: the difference of SO(2) angles has a unit Jacobian);
//   * ElbowOnly is a one-input actuation (τ = [0, u]): the shoulder is exactly zero.
// The torque box is the action model's u_lb/u_ub, used by SolverBoxFDDP and SolverBoxDDP.
//
// usage: crocoddyl_plan ARM.urdf PROBLEM.txt SOLVER MAXITER REPEATS INIT [verbose]
//   PROBLEM.txt: whitespace-separated numbers gravity dt N limit start(4) goal(4) Q(4) R(2) Qf(4) and
//   then N initial torques of the elbow (the warm start).
//   SOLVER: boxfddp | boxddp | fddp | ddp. INIT: the initial states, `rollout` of the torques,
//   `x0` (the start everywhere) or `line` (start to goal).
// Prints one JSON object: cost, iterations, converged, solve_time_s (each repeat), xs, us.
#include <crocoddyl/core/costs/cost-sum.hpp>
#include <crocoddyl/core/costs/residual.hpp>
#include <crocoddyl/core/activations/weighted-quadratic.hpp>
#include <crocoddyl/core/integrator/rk.hpp>
#include <crocoddyl/core/optctrl/shooting.hpp>
#include <crocoddyl/core/residuals/control.hpp>
#include <crocoddyl/core/solvers/box-ddp.hpp>
#include <crocoddyl/core/solvers/box-fddp.hpp>
#include <crocoddyl/core/solvers/ddp.hpp>
#include <crocoddyl/core/solvers/fddp.hpp>
#include <crocoddyl/core/utils/callbacks.hpp>
#include <crocoddyl/multibody/actions/free-fwddyn.hpp>
#include <crocoddyl/multibody/residuals/state.hpp>
#include <crocoddyl/multibody/states/multibody.hpp>
#include <pinocchio/parsers/urdf.hpp>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <memory>
#include <string>
#include <vector>

using Eigen::MatrixXd;
using Eigen::VectorXd;
namespace cr = crocoddyl;

// τ = [0, u]: the elbow alone is driven.
class ElbowOnly : public cr::ActuationModelAbstract {
 public:
  explicit ElbowOnly(std::shared_ptr<cr::StateMultibody> state) : cr::ActuationModelAbstract(state, 1) {}
  void calc(const std::shared_ptr<cr::ActuationDataAbstract>& d, const Eigen::Ref<const VectorXd>&,
            const Eigen::Ref<const VectorXd>& u) override {
    d->tau << 0.0, u[0];
  }
  void calcDiff(const std::shared_ptr<cr::ActuationDataAbstract>&, const Eigen::Ref<const VectorXd>&,
                const Eigen::Ref<const VectorXd>&) override {}  // dtau_du is constant (createData)
  void commands(const std::shared_ptr<cr::ActuationDataAbstract>& d, const Eigen::Ref<const VectorXd>&,
                const Eigen::Ref<const VectorXd>& tau) override {
    d->u << tau[1];
  }
  void torqueTransform(const std::shared_ptr<cr::ActuationDataAbstract>&, const Eigen::Ref<const VectorXd>&,
                       const Eigen::Ref<const VectorXd>&) override {}  // Mtau is constant (createData)
  std::shared_ptr<cr::ActuationDataAbstract> createData() override {
    auto d = std::make_shared<cr::ActuationDataAbstract>(this);
    d->dtau_du(1, 0) = 1.0;
    d->Mtau(0, 1) = 1.0;
    d->tau_set[0] = false;
    return d;
  }
  // Required by crocoddyl's scalar casts; never called here.
  std::shared_ptr<cr::ActuationModelBase> cloneAsDouble() const override { return nullptr; }
  std::shared_ptr<cr::ActuationModelBase> cloneAsFloat() const override { return nullptr; }
};

// RK4 step whose running state cost is elbow's knot term dt e(x_k)ᵀ Q e(x_k).
class KnotRK4 : public cr::IntegratedActionModelRK {
 public:
  KnotRK4(std::shared_ptr<cr::DifferentialActionModelAbstract> dam, double dt, VectorXd goal, VectorXd q)
      : cr::IntegratedActionModelRK(dam, cr::RKType::four, dt), goal_(goal), w_(2.0 * dt * q) {}
  using cr::IntegratedActionModelRK::calc;
  using cr::IntegratedActionModelRK::calcDiff;
  void calc(const std::shared_ptr<cr::ActionDataAbstract>& d, const Eigen::Ref<const VectorXd>& x,
            const Eigen::Ref<const VectorXd>& u) override {
    cr::IntegratedActionModelRK::calc(d, x, u);
    Eigen::Vector4d e;
    state_->diff(goal_, x, e);
    d->cost += 0.5 * e.dot(w_.cwiseProduct(e));
  }
  void calcDiff(const std::shared_ptr<cr::ActionDataAbstract>& d, const Eigen::Ref<const VectorXd>& x,
                const Eigen::Ref<const VectorXd>& u) override {
    cr::IntegratedActionModelRK::calcDiff(d, x, u);
    Eigen::Vector4d e;
    Eigen::Matrix4d j = Eigen::Matrix4d::Zero();  // Jdiff writes only the blocks it computes
    state_->diff(goal_, x, e);
    state_->Jdiff(goal_, x, j, j, cr::second);
    d->Lx.noalias() += j.transpose() * w_.cwiseProduct(e);
    d->Lxx.noalias() += j.transpose() * w_.asDiagonal() * j;
  }

 private:
  VectorXd goal_, w_;
};

static VectorXd to_crocoddyl(const pinocchio::Model& m, const double* s) {
  VectorXd x(m.nq + m.nv);
  if (m.nq == 4) {  // continuous joints: (cos, sin) per joint
    x << std::cos(s[0]), std::sin(s[0]), std::cos(s[1]), std::sin(s[1]), s[2], s[3];
  } else {
    x << s[0], s[1], s[2], s[3];
  }
  return x;
}

static std::shared_ptr<cr::SolverAbstract> make_solver(const std::string& name,
                                                       std::shared_ptr<cr::ShootingProblem> p) {
  if (name == "boxfddp") return std::make_shared<cr::SolverBoxFDDP>(p);
  if (name == "boxddp") return std::make_shared<cr::SolverBoxDDP>(p);
  if (name == "fddp") return std::make_shared<cr::SolverFDDP>(p);
  if (name == "ddp") return std::make_shared<cr::SolverDDP>(p);
  return nullptr;
}

int main(int argc, char** argv) {
  if (argc < 7) {
    std::fprintf(stderr, "usage: %s ARM.urdf PROBLEM.txt SOLVER MAXITER REPEATS rollout|x0|line [verbose]\n", argv[0]);
    return 2;
  }
  std::ifstream in(argv[2]);
  double dt, n_f, limit, g, start[4], goal[4], q[4], r[2], qf[4];
  in >> g >> dt >> n_f >> limit;
  for (double* a : {start, goal, q}) in >> a[0] >> a[1] >> a[2] >> a[3];
  in >> r[0] >> r[1] >> qf[0] >> qf[1] >> qf[2] >> qf[3];
  const std::size_t n = static_cast<std::size_t>(n_f);
  std::vector<VectorXd> us(n, VectorXd::Zero(1));
  for (auto& u : us) in >> u[0];
  if (!in) {
    std::fprintf(stderr, "%s: cannot read the problem\n", argv[2]);
    return 2;
  }

  auto model = std::make_shared<pinocchio::Model>();
  pinocchio::urdf::buildModel(argv[1], *model);
  model->gravity.linear() << 0, 0, -g;
  auto state = std::make_shared<cr::StateMultibody>(model);
  auto act = std::make_shared<ElbowOnly>(state);
  const VectorXd x0 = to_crocoddyl(*model, start), xg = to_crocoddyl(*model, goal);

  // ActivationModelWeightedQuad is ½ Σ w r²: w = 2 × elbow's weight.
  auto torque_cost = std::make_shared<cr::CostModelSum>(state, 1);
  torque_cost->addCost("u",
                       std::make_shared<cr::CostModelResidual>(
                           state, std::make_shared<cr::ActivationModelWeightedQuad>(VectorXd::Constant(1, 2 * r[1])),
                           std::make_shared<cr::ResidualModelControl>(state, 1)),
                       1.0);
  auto final_cost = std::make_shared<cr::CostModelSum>(state, 1);
  final_cost->addCost("x",
                      std::make_shared<cr::CostModelResidual>(
                          state, std::make_shared<cr::ActivationModelWeightedQuad>(2 * Eigen::Map<Eigen::Vector4d>(qf)),
                          std::make_shared<cr::ResidualModelState>(state, xg, 1)),
                      1.0);
  auto running = std::make_shared<KnotRK4>(
      std::make_shared<cr::DifferentialActionModelFreeFwdDynamics>(state, act, torque_cost), dt, xg,
      Eigen::Map<Eigen::Vector4d>(q));
  running->set_u_lb(VectorXd::Constant(1, -limit));
  running->set_u_ub(VectorXd::Constant(1, limit));
  auto terminal = std::make_shared<cr::IntegratedActionModelRK>(
      std::make_shared<cr::DifferentialActionModelFreeFwdDynamics>(state, act, final_cost), cr::RKType::four, 0.0);
  std::vector<std::shared_ptr<cr::ActionModelAbstract>> models(n, running);
  auto problem = std::make_shared<cr::ShootingProblem>(x0, models, terminal);

  problem->set_nthreads(1);  // one thread, as elbow's solver (and the machine is shared)
  // The initial states: `rollout` of the initial torques (feasible, elbow's start), `x0`
  // everywhere (crocoddyl's default when none are given) or the straight `line` from start to
  // goal (both infeasible: FDDP closes the gaps).
  const std::string init = argv[6];
  std::vector<VectorXd> xs(n + 1, x0);
  if (init == "rollout") {
    problem->rollout(us, xs);
  } else if (init == "line") {
    for (std::size_t k = 0; k <= n; ++k) {
      double s_k[4], w = double(k) / double(n);
      for (int i = 0; i < 4; ++i) s_k[i] = (1 - w) * start[i] + w * goal[i];
      xs[k] = to_crocoddyl(*model, s_k);
    }
  } else if (init != "x0") {
    std::fprintf(stderr, "unknown initial states %s (rollout, x0 or line)\n", init.c_str());
    return 2;
  }
  const std::size_t maxiter = std::stoul(argv[4]);
  const int repeats = std::stoi(argv[5]);
  std::vector<double> times;
  std::shared_ptr<cr::SolverAbstract> solver;
  bool converged = false;
  for (int i = 0; i < repeats; ++i) {
    solver = make_solver(argv[3], problem);
    if (!solver) {
      std::fprintf(stderr, "unknown solver %s\n", argv[3]);
      return 2;
    }
    if (argc > 7) solver->setCallbacks({std::make_shared<cr::CallbackVerbose>()});
    auto t0 = std::chrono::steady_clock::now();
    converged = solver->solve(xs, us, maxiter, init == "rollout");
    times.push_back(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
  }
  std::printf("{\"cost\":%.17g,\"iterations\":%zu,\"converged\":%s,\"solve_time_s\":[", solver->get_cost(),
              solver->get_iter(), converged ? "true" : "false");
  for (std::size_t i = 0; i < times.size(); ++i) std::printf("%s%.9g", i ? "," : "", times[i]);
  std::printf("],\"us\":[");
  for (std::size_t k = 0; k < n; ++k) std::printf("%s%.17g", k ? "," : "", solver->get_us()[k][0]);
  std::printf("],\"xs\":[");
  for (std::size_t k = 0; k <= n; ++k) {
    const VectorXd& x = solver->get_xs()[k];
    const double q1 = model->nq == 4 ? std::atan2(x[1], x[0]) : x[0];
    const double q2 = model->nq == 4 ? std::atan2(x[3], x[2]) : x[1];
    const int v = model->nq;
    std::printf("%s[%.17g,%.17g,%.17g,%.17g]", k ? "," : "", q1, q2, x[v], x[v + 1]);
  }
  std::printf("]}\n");
  return 0;
}
