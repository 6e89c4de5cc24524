#!/usr/bin/env python3
"""One swing-up problem solved by `elbow plan`, crocoddyl and Drake's DirectCollocation:
final cost and solve time, every plan scored by one common evaluator.

Run from the repository root in the peers' environment (`bash benches/peers/run_optim.sh`
makes it, builds benches/peers/crocoddyl_plan.cpp and runs this):
    python validation/peers_plan.py --elbow target/release/elbow --crocoddyl BIN [--skip-drake]

The problem (elbow's, `crates/elbow/src/plan/problem.rs`): DFKI's acrobot as its URDF holds it
(link 2's negative inertia about its COM raised to 1e-12, `peers_derivatives.dfki_as_exported`),
exported with `elbow export urdf` and loaded by Pinocchio (crocoddyl) and by Drake's
MultibodyPlant; hanging at rest to upright, 3 s in N = 300 knots of dt = 0.01 s, the elbow's
torque within ±6 N·m, the shoulder passive (exactly 0), cost
    J = Σ_{k<N} dt (e_kᵀ Q e_k + τ_kᵀ R τ_k) + e_Nᵀ Q_f e_N,   e = x − goal, angles wrapped,
Q = diag(1, 1, 0.1, 0.1), R = 0.1 I, Q_f = diag(1000, 1000, 100, 100), no terminal constraint.

- elbow: `elbow plan` (RK4 shooting, box-DDP), from zero torques, with `[solver] regularisation =
  "crocoddyl"` (crocoddyl's regularisation scheme; the row every time ratio is taken against) and
  with elbow's default `"control"` (which ends in another local minimum); and once more warm-started
  (`--init`) from the torques of crocoddyl's lowest-cost plan, to see whether elbow's solver
  also stops there (the same stationary point of the same problem).
- crocoddyl: the same discrete problem exactly (crocoddyl_plan.cpp: RK4 through Pinocchio's
  ABA, the state cost at the knots, a one-input actuation), from zero torques, with
  SolverBoxFDDP and SolverBoxDDP started from their rollout (`init rollout`, elbow's start), and
  SolverBoxFDDP from the start state at every knot (`init x0`, crocoddyl's default: infeasible,
  its gaps closed as it goes).
- Drake: DirectCollocation is Hermite–Simpson collocation of the continuous dynamics (cubic
  states, piecewise-linear torque), so its problem is the continuous one on the same 301 knots
  with the same knot-sum cost and the same box; fixed steps (min = max = dt).

The common evaluator (`replayed`): each plan's knot torques replayed from the start through
elbow's RK4 (zero-order hold, as elbow's problem defines them) and scored with elbow's J, so an
unclosed gap (FDDP) or a different discretisation (collocation) cannot hide. For Drake's
piecewise-linear torque also `replayed_foh`: the same replay with 20 RK4 substeps per knot and
the torque interpolated. Solve times: the median of `--repeats` solves (crocoddyl timed in its
C++ program around `solve()`, elbow by plan.json's `solve_time_s`, Drake around `Solve()`).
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


def problem_toml(arm_file, max_iterations, regularisation="crocoddyl"):
    """The problem file; `regularisation` the solver's scheme ("crocoddyl": crocoddyl's own, which
    finds crocoddyl's minimum; "control": elbow's default)."""
    f = lambda v: "[" + ", ".join(repr(float(x)) for x in v) + "]"
    return (f'arm = "{arm_file}"\ndt = {DT}\nduration = {DURATION}\nintegrator = "rk4"\n'
            f"[start]\nq = {f(START[:2])}\nqd = [0.0, 0.0]\n[goal]\nq = {f(GOAL[:2])}\nqd = [0.0, 0.0]\n"
            f"[cost]\nstate = {f(Q)}\ntorque = {f(R)}\nfinal = {f(QF)}\n"
            f'[solver]\nmax_iterations = {max_iterations}\nregularisation = "{regularisation}"\n')


def wrapped_error(x):
    e = np.array(x, dtype=float) - GOAL
    e[:2] = (e[:2] + math.pi) % (2 * math.pi) - math.pi
    return e


def knot_cost(xs, us):
    """elbow's J of states `xs` (N+1, 4) and torques `us` (N, 2)."""
    run_cost = sum(DT * (float(Q @ wrapped_error(x) ** 2) + float(R @ np.asarray(u) ** 2)) for x, u in zip(xs, us))
    return run_cost + float(QF @ wrapped_error(xs[-1]) ** 2)


def replay(arm, us, substeps=1, u_next=None):
    """States from START under torques `us` through elbow's RK4; with `substeps` > 1 each knot
    interval is split and the torque interpolated linearly towards `u_next[k]` (first-order hold)."""
    xs = [START.copy()]
    for k, u in enumerate(us):
        x = xs[-1]
        for s in range(substeps):
            w = (s + 0.5) / substeps
            uk = u if u_next is None else (1 - w) * np.asarray(u) + w * np.asarray(u_next[k])
            x = elbow.step(arm, x, np.asarray(uk, dtype=float), DT / substeps)
        xs.append(np.asarray(x))
    return np.array(xs)


def score(arm, r):
    """The common evaluator's numbers for result `r` (which holds `us`, and maybe `xs`)."""
    us = np.asarray(r["us"])
    xs = replay(arm, us)
    r["replayed"], r["final_error_replayed"] = knot_cost(xs, us), float(np.linalg.norm(wrapped_error(xs[-1])))
    r["shoulder_max_abs"] = float(np.max(np.abs(us[:, 0])))
    r["elbow_max_abs"] = float(np.max(np.abs(us[:, 1])))
    if "xs" in r:   # the solver's own states: largest defect of one elbow RK4 step (gaps)
        own = np.asarray(r["xs"])
        r["max_defect"] = float(max(np.max(np.abs(wrapped_error(elbow.step(arm, own[k], us[k], DT)) - wrapped_error(own[k + 1])))
                                    for k in range(N)))


def solve_elbow(binary, tmp, repeats, init_us=None, tag="plan", problem="problem.toml"):
    """`elbow plan` `repeats` times; `init_us` (N, 2) a warm start through `--init`."""
    init = []
    if init_us is not None:
        rows = np.column_stack([np.arange(N) * DT, np.zeros((N, 4)), init_us])
        np.savetxt(tmp / f"{tag}-init.csv", rows, delimiter=",", header="t,q1,q2,qd1,qd2,tau1,tau2", comments="")
        init = ["--init", str(tmp / f"{tag}-init.csv")]
    times, report = [], None
    for i in range(repeats):
        out = subprocess.run([binary, "plan", str(tmp / problem), "--out", str(tmp / f"{tag}{i}"), "--json", *init],
                             capture_output=True, text=True)
        report = json.loads(out.stdout)
        times.append(report["solve_time_s"])
    rows = np.loadtxt(tmp / f"{tag}0" / "trajectory.csv", delimiter=",", skiprows=1)
    return {"cost": report["cost"], "iterations": report["iterations"], "converged": report["converged"],
            "solve_time_s": statistics.median(times), "times_s": times,
            "us": rows[:-1, 5:7], "xs": rows[:, 1:5]}


def solve_crocoddyl(program, urdf, gravity, tmp, solver, init, repeats, max_iterations):
    numbers = [gravity, DT, N, LIMIT, *START, *GOAL, *Q, *R, *QF] + [0.0] * N   # warm start: zero torques
    (tmp / "crocoddyl.txt").write_text(" ".join(repr(float(v)) for v in numbers))
    out = subprocess.run([program, str(urdf), str(tmp / "crocoddyl.txt"), solver, str(max_iterations), str(repeats), init],
                         check=True, capture_output=True, text=True)
    r = json.loads(out.stdout)
    us = np.column_stack([np.zeros(N), r["us"]])
    return {"cost": r["cost"], "iterations": r["iterations"], "converged": r["converged"],
            "solve_time_s": statistics.median(r["solve_time_s"]), "times_s": r["solve_time_s"],
            "us": us, "xs": np.array(r["xs"])}


def drake_plant(urdf, gravity):
    from pydrake.all import MultibodyPlant, Parser
    plant = MultibodyPlant(0.0)
    Parser(plant).AddModels(str(urdf))
    plant.WeldFrames(plant.world_frame(), plant.GetFrameByName("base"))
    plant.AddJointActuator("elbow", plant.GetJointByName("joint2"))
    plant.mutable_gravity_field().set_gravity_vector([0.0, 0.0, -gravity])
    plant.Finalize()
    return plant


def drake_agreement(plant, arm, states=50, seed=3):
    """Largest |q̈_Drake − q̈_elbow| over random states (rad/s²): the same arm on both sides."""
    rng = np.random.default_rng(seed)
    context, worst = plant.CreateDefaultContext(), 0.0
    for _ in range(states):
        x, tau = rng.uniform(-3, 3, 4), rng.uniform(-6, 6)
        plant.SetPositionsAndVelocities(context, x)
        plant.get_actuation_input_port().FixValue(context, [tau])
        qdd = plant.EvalTimeDerivatives(context).CopyToVector()[2:]
        mine = elbow.forward_dynamics(arm, x[:2], x[2:], np.array([0.0, tau]))
        worst = max(worst, float(np.max(np.abs(qdd - np.asarray(mine)))))
    return worst


def drake_program(plant, init):
    from pydrake.all import DirectCollocation, PiecewisePolynomial
    context = plant.CreateDefaultContext()
    dircol = DirectCollocation(plant, context, num_time_samples=N + 1, minimum_time_step=DT, maximum_time_step=DT,
                               input_port_index=plant.get_actuation_input_port().get_index())
    prog = dircol.prog()
    dircol.AddEqualTimeIntervalsConstraints()
    dircol.AddConstraintToAllKnotPoints(dircol.input()[0] <= LIMIT)
    dircol.AddConstraintToAllKnotPoints(dircol.input()[0] >= -LIMIT)
    prog.AddBoundingBoxConstraint(START, START, dircol.initial_state())
    for k in range(N):   # elbow's knot sum (DirectCollocation's AddRunningCost would be the trapezoid rule)
        prog.AddQuadraticErrorCost(np.diag(DT * Q), GOAL, dircol.state(k))
        prog.AddQuadraticErrorCost(np.diag([DT * R[1]]), [0.0], dircol.input(k))
    prog.AddQuadraticErrorCost(np.diag(QF), GOAL, dircol.final_state())
    times = np.arange(N + 1) * DT
    if init == "elbow":
        xs, us = init_plan
        dircol.SetInitialTrajectory(PiecewisePolynomial.FirstOrderHold(times, np.vstack([us[:, 1:], us[-1:, 1:]]).T),
                                    PiecewisePolynomial.CubicShapePreserving(times, xs.T))
    else:   # the straight line from start to goal, zero torque
        dircol.SetInitialTrajectory(PiecewisePolynomial(),
                                    PiecewisePolynomial.FirstOrderHold([0.0, DURATION], np.column_stack([START, GOAL])))
    return dircol, prog


init_plan = None   # elbow's (xs, us), for Drake's "elbow" initial trajectory


def solve_drake(plant, solver_name, init, repeats, time_limit):
    from pydrake.all import IpoptSolver, SnoptSolver, SolverOptions
    solver = SnoptSolver() if solver_name == "snopt" else IpoptSolver()
    options = SolverOptions()
    if solver_name == "snopt":
        options.SetOption(solver.solver_id(), "Major iterations limit", 3000)
        options.SetOption(solver.solver_id(), "Iterations limit", 10**7)
        options.SetOption(solver.solver_id(), "Time limit", float(time_limit))
    else:
        options.SetOption(solver.solver_id(), "max_wall_time", float(time_limit))
        options.SetOption(solver.solver_id(), "max_iter", 3000)
        options.SetOption(solver.solver_id(), "print_level", 0)
    times, result, dircol = [], None, None
    for _ in range(repeats):
        dircol, prog = drake_program(plant, init)
        t0 = time.perf_counter()
        result = solver.Solve(prog, None, options)
        times.append(time.perf_counter() - t0)
    details = result.get_solver_details()
    status = getattr(details, "info", None) if solver_name == "snopt" else getattr(details, "status", None)
    u_traj = dircol.ReconstructInputTrajectory(result)
    knots = [float(u_traj.value(k * DT)[0, 0]) for k in range(N + 1)]
    xs = np.array([result.GetSolution(dircol.state(k)) for k in range(N + 1)])
    us = np.column_stack([np.zeros(N + 1), knots])
    return {"cost": float(result.get_optimal_cost()), "converged": bool(result.is_success()), "xs_own": xs,
            "status": str(status), "solve_time_s": statistics.median(times), "times_s": times,
            "us": us[:N], "u_next": us[1:], "knot_cost_own_states": knot_cost(xs, us[:N]),
            "final_error_own": float(np.linalg.norm(wrapped_error(xs[-1])))}


def foh_defect(arm, xs, us, u_next, substeps=20):
    """Largest gap between a knot state and the previous knot's state carried over one interval
    by elbow's RK4 (`substeps` substeps, the torque interpolated): collocation's local error."""
    worst = 0.0
    for k in range(N):
        x = xs[k]
        for s in range(substeps):
            w = (s + 0.5) / substeps
            x = elbow.step(arm, x, (1 - w) * us[k] + w * u_next[k], DT / substeps)
        worst = max(worst, float(np.max(np.abs(wrapped_error(x) - wrapped_error(xs[k + 1])))))
    return worst


def finish(arm, results):
    for r in results.values():
        if "replayed" not in r:
            score(arm, r)
            r["time_ratio_vs_elbow"] = r["solve_time_s"] / results["elbow plan"]["solve_time_s"]


def print_table(results, flush=False):
    print(f"{'solver':<34}{'own cost':>11}{'replayed':>11}{'final err':>10}{'iters':>6}{'solve ms':>11}{'/ elbow':>9}")
    for name, r in results.items():
        print(f"{name:<34}{r['cost']:>11.4f}{r['replayed']:>11.4f}{r['final_error_replayed']:>10.2e}"
              f"{str(r.get('iterations', '-')):>6}{r['solve_time_s'] * 1e3:>11.1f}{r['time_ratio_vs_elbow']:>8.1f}x")
    for name, r in results.items():
        extra = {k: r[k] for k in ("converged", "status", "max_defect", "shoulder_max_abs", "elbow_max_abs",
                                   "replayed_foh", "max_defect_foh", "knot_cost_own_states", "final_error_own", "times_s") if k in r}
        print(f"  {name}: " + ", ".join(f"{k}={v:.4g}" if isinstance(v, float) else f"{k}={v}" for k, v in extra.items()))
    print(flush=flush)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--elbow", default="target/release/elbow")
    ap.add_argument("--crocoddyl", required=True, help="the built benches/peers/crocoddyl_plan.cpp")
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--max-iterations", type=int, default=1000, help="elbow's and crocoddyl's iteration limit")
    ap.add_argument("--json", action="store_true")
    ap.add_argument("--skip-drake", action="store_true")
    ap.add_argument("--drake-solvers", default="snopt:line,snopt:elbow,ipopt:line",
                    help="comma-separated SOLVER:INIT, SOLVER snopt|ipopt, INIT line|elbow")
    ap.add_argument("--drake-time-limit", type=float, default=300.0, help="seconds per Drake solve")
    ap.add_argument("--drake-repeats", type=int, default=1)
    opts = ap.parse_args()
    tmp = pathlib.Path(tempfile.mkdtemp(prefix="elbow-peers-plan-"))
    arm_file = dfki_as_exported(opts.elbow, tmp)
    (tmp / "problem.toml").write_text(problem_toml(arm_file.name, opts.max_iterations))
    (tmp / "problem-control.toml").write_text(problem_toml(arm_file.name, opts.max_iterations, "control"))
    urdf = tmp / "arm.urdf"
    run(opts.elbow, "export", "urdf", "--arm", str(arm_file), "--out", str(urdf))
    gravity = json.loads(run(opts.elbow, "info", "--arm", str(arm_file), "--json"))["gravity"]
    arm = elbow.Arm.from_file(arm_file)
    results = {"elbow plan": solve_elbow(opts.elbow, tmp, opts.repeats),
               "elbow plan, regularisation control": solve_elbow(opts.elbow, tmp, opts.repeats, tag="control",
                                                                 problem="problem-control.toml")}
    global init_plan
    init_plan = (results["elbow plan"]["xs"], results["elbow plan"]["us"])
    for solver, init in (("boxfddp", "rollout"), ("boxddp", "rollout"), ("boxfddp", "x0")):
        results[f"crocoddyl {solver}, init {init}"] = solve_crocoddyl(opts.crocoddyl, urdf, gravity, tmp, solver, init,
                                                                      opts.repeats, opts.max_iterations)
    best = min((r for k, r in results.items() if k.startswith("crocoddyl")), key=lambda r: r["cost"])
    results["elbow plan, init crocoddyl's best"] = solve_elbow(opts.elbow, tmp, opts.repeats, best["us"], "warm")
    agreement = None
    if not opts.skip_drake and not opts.json:   # the shooting solvers' table first (Drake takes minutes)
        finish(arm, results)
        print_table(results, flush=True)
    if not opts.skip_drake:
        plant = drake_plant(urdf, gravity)
        agreement = drake_agreement(plant, arm)
        for spec in opts.drake_solvers.split(","):
            solver, init = spec.split(":")
            r = solve_drake(plant, solver, init, opts.drake_repeats, opts.drake_time_limit)
            u_next = r.pop("u_next")
            r["replayed_foh"] = knot_cost(replay(arm, r["us"], substeps=20, u_next=u_next), r["us"])
            r["max_defect_foh"] = foh_defect(arm, r.pop("xs_own"), r["us"], u_next)
            results[f"drake dircol {solver}, init {init}"] = r
    finish(arm, results)
    if opts.json:
        print(json.dumps({k: {a: b for a, b in r.items() if a not in ("us", "xs")} for k, r in results.items()}))
        return 0
    if agreement is not None:
        print(f"Drake's q̈ against elbow's, 50 random states: largest difference {agreement:.2e} rad/s²")
    print_table(results)
    return 0


if __name__ == "__main__":
    sys.exit(main())
