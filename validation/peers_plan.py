#!/usr/bin/env python3
"""One swing-up problem solved by `elbow plan`, crocoddyl's box-FDDP and Drake's
DirectCollocation: final cost and solve time.

Run from the repository root in the peers' environment (`bash benches/peers/run_optim.sh`
makes it and runs this):
    python validation/peers_plan.py [--elbow target/release/elbow] [--repeats 5] [--json]

The problem: DFKI's acrobot as its URDF holds it (link 2's negative inertia about its COM
raised to 1e-12, `peers_derivatives.dfki_as_exported`), exported with `elbow export urdf` and
loaded by Pinocchio (crocoddyl) and by Drake's MultibodyPlant; hanging at rest to upright,
3 s in 300 knots of 0.01 s, the elbow's torque within ±6 N·m, the shoulder passive (exactly 0),
cost `Σ dt (eᵀ Q e + τᵀ R τ) + e_Nᵀ Q_f e_N` with Q = diag(1, 1, 0.1, 0.1), R = 0.1 I,
Q_f = diag(1000, 1000, 100, 100), no terminal constraint, every solver from zero torques.

Each solver minimises that cost in its own discretisation: elbow at the knots through RK4;
crocoddyl through RK4 as well (Pinocchio's ABA), but with the running cost integrated by RK4's
quadrature over the stages; Drake by Hermite–Simpson collocation with the running cost by the
trapezoid rule. So each plan's torques are also replayed through elbow's RK4 and scored with
elbow's cost (`cost_replayed`): for crocoddyl that is the same dynamics, for Drake's
first-order-hold inputs a zero-order-hold replay of an unstable system, which drifts.
Solve times are the median of `--repeats` solves (Python call overhead included for the peers,
`solve_time_s` of plan.json for elbow).
"""
import argparse
import json
import math
import pathlib
import statistics
import subprocess
import sys
import tempfile
import time

import numpy as np

HERE = pathlib.Path(__file__).resolve().parent
sys.path = [p for p in sys.path if pathlib.Path(p or ".").resolve() != HERE]
import elbow  # noqa: E402

sys.path.append(str(HERE))
from peers_derivatives import dfki_as_exported, run  # noqa: E402

DT, DURATION = 0.01, 3.0
N = round(DURATION / DT)
Q, R, QF = np.array([1.0, 1.0, 0.1, 0.1]), np.array([0.1, 0.1]), np.array([1000.0, 1000.0, 100.0, 100.0])
START, GOAL = np.array([-math.pi / 2, 0.0, 0.0, 0.0]), np.array([math.pi / 2, 0.0, 0.0, 0.0])
LIMIT = 6.0


def problem_toml(arm_file):
    f = lambda v: "[" + ", ".join(repr(float(x)) for x in v) + "]"
    return (f'arm = "{arm_file}"\ndt = {DT}\nduration = {DURATION}\nintegrator = "rk4"\n'
            f"[start]\nq = {f(START[:2])}\nqd = [0.0, 0.0]\n[goal]\nq = {f(GOAL[:2])}\nqd = [0.0, 0.0]\n"
            f"[cost]\nstate = {f(Q)}\ntorque = {f(R)}\nfinal = {f(QF)}\n"
            "[solver]\nmax_iterations = 500\n")


def wrap(a):
    return (a + math.pi) % (2 * math.pi) - math.pi


def elbow_cost(arm, us):
    """elbow's objective of the torques `us` (N, 2), replayed through elbow's RK4."""
    x, J = START.copy(), 0.0
    for u in us:
        e = x - GOAL
        e[:2] = [wrap(e[0]), wrap(e[1])]
        J += DT * (float(Q @ e**2) + float(R @ np.asarray(u) ** 2))
        x = elbow.step(arm, x, u, DT)
    e = x - GOAL
    e[:2] = [wrap(e[0]), wrap(e[1])]
    return J + float(QF @ e**2), float(np.linalg.norm(e))


def solve_elbow(binary, tmp, repeats):
    times, report = [], None
    for i in range(repeats):
        out = subprocess.run([binary, "plan", str(tmp / "problem.toml"), "--out", str(tmp / f"plan{i}"), "--json"],
                             capture_output=True, text=True)
        report = json.loads(out.stdout)
        times.append(report["solve_time_s"])
    rows = np.loadtxt(tmp / "plan0" / "trajectory.csv", delimiter=",", skiprows=1)
    return {"cost": report["cost"], "iterations": report["iterations"], "converged": report["converged"],
            "final_error": report["final_error"], "solve_time_s": statistics.median(times),
            "torques": rows[:-1, 5:7]}


def solve_crocoddyl(urdf, gravity, repeats):
    import crocoddyl
    import pinocchio as pin
    model = pin.buildModelFromUrdf(str(urdf))
    model.gravity.linear = np.array([0.0, 0.0, -gravity])
    state = crocoddyl.StateMultibody(model)
    actuation = crocoddyl.ActuationModelFull(state)
    to_pin = lambda s: np.array([math.cos(s[0]), math.sin(s[0]), math.cos(s[1]), math.sin(s[1]), s[2], s[3]])
    x_goal, x0 = to_pin(GOAL), to_pin(START)

    def costs(wx, wu):
        c = crocoddyl.CostModelSum(state, actuation.nu)
        # ActivationModelWeightedQuad is ½ Σ w r²: w = 2 × elbow's weight.
        c.addCost("x", crocoddyl.CostModelResidual(state, crocoddyl.ActivationModelWeightedQuad(2 * wx),
                                                   crocoddyl.ResidualModelState(state, x_goal, actuation.nu)), 1.0)
        if wu is not None:
            c.addCost("u", crocoddyl.CostModelResidual(state, crocoddyl.ActivationModelWeightedQuad(2 * wu),
                                                       crocoddyl.ResidualModelControl(state, actuation.nu)), 1.0)
        return c

    def dam(c):
        return crocoddyl.DifferentialActionModelFreeFwdDynamics(state, actuation, c)

    running = crocoddyl.IntegratedActionModelRK(dam(costs(Q, R)), crocoddyl.RKType.four, DT)
    running.u_lb, running.u_ub = np.array([0.0, -LIMIT]), np.array([0.0, LIMIT])
    terminal = crocoddyl.IntegratedActionModelRK(dam(costs(QF, None)), crocoddyl.RKType.four, 0.0)
    times, solver = [], None
    for _ in range(repeats):
        problem = crocoddyl.ShootingProblem(x0, [running] * N, terminal)
        solver = crocoddyl.SolverBoxFDDP(problem)
        t0 = time.perf_counter()
        converged = solver.solve([], [], 500)
        times.append(time.perf_counter() - t0)
    return {"cost": float(solver.cost), "iterations": int(solver.iter), "converged": bool(converged),
            "solve_time_s": statistics.median(times), "torques": np.array(solver.us)}


def solve_drake(urdf, gravity, repeats):
    from pydrake.all import (DirectCollocation, MultibodyPlant, Parser, PiecewisePolynomial, SnoptSolver,
                             IpoptSolver)
    plant = MultibodyPlant(0.0)
    Parser(plant).AddModels(str(urdf))
    plant.WeldFrames(plant.world_frame(), plant.GetFrameByName("base"))
    plant.AddJointActuator("elbow", plant.GetJointByName("joint2"))
    plant.mutable_gravity_field().set_gravity_vector([0.0, 0.0, -gravity])
    plant.Finalize()
    solver = SnoptSolver() if SnoptSolver().available() else IpoptSolver()
    times, result, dircol = [], None, None
    for _ in range(repeats):
        context = plant.CreateDefaultContext()
        dircol = DirectCollocation(plant, context, num_time_samples=N + 1, minimum_time_step=DT,
                                   maximum_time_step=DT,
                                   input_port_index=plant.get_actuation_input_port().get_index())
        prog = dircol.prog()
        dircol.AddEqualTimeIntervalsConstraints()
        u, x = dircol.input(), dircol.state()
        dircol.AddConstraintToAllKnotPoints(u[0] <= LIMIT)
        dircol.AddConstraintToAllKnotPoints(u[0] >= -LIMIT)
        prog.AddBoundingBoxConstraint(START, START, dircol.initial_state())
        e = x - GOAL
        dircol.AddRunningCost(sum(Q[i] * e[i] ** 2 for i in range(4)) + R[1] * u[0] ** 2)
        ef = dircol.final_state() - GOAL
        dircol.AddFinalCost(sum(QF[i] * ef[i] ** 2 for i in range(4)))
        dircol.SetInitialTrajectory(PiecewisePolynomial(),
                                    PiecewisePolynomial.FirstOrderHold([0.0, DURATION], np.column_stack([START, START])))
        t0 = time.perf_counter()
        result = solver.Solve(prog)
        times.append(time.perf_counter() - t0)
    u_traj = dircol.ReconstructInputTrajectory(result)
    us = np.array([[0.0, float(u_traj.value(k * DT)[0, 0])] for k in range(N)])
    xf = dircol.ReconstructStateTrajectory(result).value(DURATION).ravel()
    return {"cost": float(result.get_optimal_cost()), "converged": bool(result.is_success()),
            "solver": result.get_solver_id().name(), "solve_time_s": statistics.median(times),
            "final_error": float(np.linalg.norm(xf - GOAL)), "torques": us}


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--elbow", default="target/release/elbow")
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--json", action="store_true")
    ap.add_argument("--skip-drake", action="store_true",
                    help="leave Drake out (its solve took over 10 minutes on the loaded 2-core VM)")
    opts = ap.parse_args()
    tmp = pathlib.Path(tempfile.mkdtemp(prefix="elbow-peers-plan-"))
    arm_file = dfki_as_exported(opts.elbow, tmp)
    (tmp / "problem.toml").write_text(problem_toml(arm_file.name))
    urdf = tmp / "arm.urdf"
    run(opts.elbow, "export", "urdf", "--arm", str(arm_file), "--out", str(urdf))
    gravity = json.loads(run(opts.elbow, "info", "--arm", str(arm_file), "--json"))["gravity"]
    arm = elbow.Arm.from_file(arm_file)
    results = {"elbow": solve_elbow(opts.elbow, tmp, opts.repeats),
               "crocoddyl_box_fddp": solve_crocoddyl(urdf, gravity, opts.repeats)}
    if not opts.skip_drake:
        results["drake_direct_collocation"] = solve_drake(urdf, gravity, max(1, opts.repeats // 5))
    for r in results.values():
        r["cost_replayed"], r["final_error_replayed"] = elbow_cost(arm, r.pop("torques"))
    base = results["elbow"]
    for name, r in results.items():
        r["time_ratio_vs_elbow"] = r["solve_time_s"] / base["solve_time_s"]
    if opts.json:
        print(json.dumps(results))
        return 0
    print(f"{'solver':<26}{'own cost':>10}{'elbow cost':>12}{'final err':>11}{'iters':>7}{'solve ms':>10}{'x elbow':>9}")
    for name, r in results.items():
        print(f"{name:<26}{r['cost']:>10.4f}{r['cost_replayed']:>12.4f}{r['final_error_replayed']:>11.2e}"
              f"{r.get('iterations', '-'):>7}{r['solve_time_s'] * 1e3:>10.1f}{r['time_ratio_vs_elbow']:>8.1f}x")
    return 0


if __name__ == "__main__":
    sys.exit(main())
