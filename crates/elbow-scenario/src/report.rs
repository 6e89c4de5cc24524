//! One report of a run: `summary.json`, the human summary and a sweep row are three views of
//! the same [`RunReport`], so they cannot disagree.

use crate::scenario::Scenario;
use crate::text::{no_negative_zero, num, sig};
use elbow::kinematics::jacobian;
use elbow::sim::{Divergence, Outcome, Run, RunSummary, Sample, SimConfig};
use elbow::{dynamics, Arm, Integrator, Vec2};
use serde::Serialize;
use std::fmt::Write as _;

/// `summary.json`'s `final_state` (and `initial_state`).
#[derive(Debug, Clone, Serialize)]
pub struct StateReport {
    /// Time (s).
    pub t: f64,
    /// Joint angles, in the report's angle unit and `q2` convention.
    pub q: Vec2,
    /// Joint rates, in that unit per second.
    pub qd: Vec2,
    /// Tip position (m).
    pub tip: Vec2,
}

/// The units a person asked for (`--deg`, `--absolute`): `summary.json`'s states and the
/// text follow them; the CSV stays SI, radians, relative `q2`.
#[derive(Debug, Clone, Copy, Default)]
pub struct Units {
    /// Angles in degrees (else radians).
    pub deg: bool,
    /// `q2` as link 2's absolute angle (else relative to link 1).
    pub absolute: bool,
}

impl Units {
    /// A configuration (rad, relative) in these units.
    fn q(&self, mut q: Vec2) -> Vec2 {
        if self.absolute {
            q = elbow::angles::to_absolute(q);
        }
        if self.deg {
            q = q.map(f64::to_degrees);
        }
        q
    }

    /// Angles (rad, relative) and rates in these units.
    fn state(&self, s: &Sample) -> StateReport {
        let (mut q, mut qd) = (s.state.q, s.state.qd);
        if self.absolute {
            q = elbow::angles::to_absolute(q);
            qd = [qd[0], qd[0] + qd[1]];
        }
        if self.deg {
            q = q.map(f64::to_degrees);
            qd = qd.map(f64::to_degrees);
        }
        StateReport {
            t: s.t,
            q,
            qd,
            tip: s.tip,
        }
    }
    fn angle_unit(&self) -> &'static str {
        if self.deg {
            "deg"
        } else {
            "rad"
        }
    }
}

#[derive(Debug, Clone, Serialize)]
/// `summary.json`'s `tracking_error`: joint and tip errors against the controller's reference; `null` where there is none.
pub struct TrackingReport {
    /// Largest joint error norm over the run (rad).
    pub joint_max: Option<f64>,
    /// Joint error norm at the end (rad).
    pub joint_final: Option<f64>,
    /// Largest tip error (m).
    pub tip_max: Option<f64>,
    /// Tip error at the end (m).
    pub tip_final: Option<f64>,
    /// Root mean square of the joint error over the run (rad).
    pub joint_rms: Option<f64>,
    /// Root mean square of the tip error (m).
    pub tip_rms: Option<f64>,
    /// The 2 % settling time of the error the controller steers (the tip's when it has a
    /// tip reference, else the joints') (s).
    pub settling_time: Option<f64>,
    /// The overshoot of that error, past the reference along its initial direction
    /// (a fraction of the initial error).
    pub overshoot: Option<f64>,
}

/// The energy account (J): `balance_error = final − initial − (actuator_work +
/// contact_work + friction_work)`, the work terms integrated with the step's own quadrature.
#[derive(Debug, Clone, Serialize)]
pub struct EnergyReport {
    /// Mechanical energy `T + V` at the start (J).
    pub initial: f64,
    /// Mechanical energy at the end (J).
    pub r#final: f64,
    /// Work done by the motors (J).
    pub actuator_work: f64,
    /// Work done by contact forces (J).
    pub contact_work: f64,
    /// Work done by joint friction (J, <= 0).
    pub friction_work: f64,
    /// `final - initial - (actuator_work + contact_work + friction_work)` (J).
    pub balance_error: f64,
    /// For a controller that stores energy (a virtual spring): the closed loop's energy
    /// `T + V + stored`, which an undamped spring conserves.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub closed_loop: Option<ClosedLoopReport>,
    /// Present only when `|balance_error|` exceeds [`EnergyReport::BALANCE_TOLERANCE`] of the
    /// run's energy scale: the step is too coarse for the run (a stiff wall, say), and a step
    /// that would meet it.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub step_too_coarse: Option<CoarseStepReport>,
}

/// `energy.step_too_coarse`: the balance a run missed, and the step that would meet it.
#[derive(Debug, Clone, Serialize)]
pub struct CoarseStepReport {
    /// The bound the balance error missed (J): [`EnergyReport::BALANCE_TOLERANCE`] times the
    /// energy scale `max(|E0|, |E1 − E0|, |W_motor|, |W_contact|, |W_friction|)`.
    pub tolerance: f64,
    /// A fixed step (s) that would meet it,
    /// `dt · (tolerance / |balance_error|)^(1/p) / 2` rounded down to 1, 2 or 5 × 10^k, with
    /// `p` the integrator's order (1 for the Euler steppers, 4 for RK4; the extra halving
    /// because a stiff contact is resolved only near that step, where the error starts to fall
    /// as `dt^p`). `None` for the adaptive Dormand–Prince, whose `rtol` is what to tighten.
    pub suggested_dt: Option<f64>,
}

/// The closed loop's energy (J) at the start and the end.
#[derive(Debug, Clone, Serialize)]
pub struct ClosedLoopReport {
    /// At the start (J).
    pub initial: f64,
    /// At the end (J).
    pub r#final: f64,
}

#[derive(Debug, Clone, Serialize)]
/// `summary.json`'s `contact`: the tip on the wall at the end, against statics.
pub struct ContactReport {
    /// The force of the tip on the wall at the end (N).
    pub force: Vec2,
    /// The commanded force (N), for force control.
    pub command: Option<Vec2>,
    /// The joint torques at the end (N m).
    pub tau: Vec2,
    /// `J^T F + g(q)` at the end (N m): what the torques should be at rest.
    pub statics_tau: Vec2,
    /// `|tau - statics_tau| / |statics_tau|`.
    pub statics_relative_error: f64,
    #[serde(skip_serializing_if = "Option::is_none")]
    /// `|F - F_command| / |F_command|`, for force control.
    pub force_relative_error: Option<f64>,
    /// The largest contact force over the run (N).
    pub peak_force: f64,
}

/// `summary.json`'s `balance`: when a regulated arm (lqr, swing_up) reached its equilibrium
/// and from when it held it, at rest, to the end (`elbow::sim::Balance`).
#[derive(Debug, Clone, Serialize)]
pub struct BalanceReport {
    /// The equilibrium `q` in the summary's angle units and `q2` convention.
    pub target: Vec2,
    /// Balanced means every wrapped joint-angle error below this (rad) ...
    pub angle_tolerance_rad: f64,
    /// ... and every joint rate below this (rad/s).
    pub rate_tolerance_rad_s: f64,
    /// The first instant it was balanced (s), or `null`.
    pub reached_at: Option<f64>,
    /// The instant from which it stayed balanced to the end (s), or `null` when it was not
    /// balanced at the end: the time to reach and hold the equilibrium.
    pub held_from: Option<f64>,
}

/// `summary.json`'s `replay`: the simulated state against the replayed log
/// (`elbow::control::replay`), per joint, in radians and rad/s whatever the units.
#[derive(Debug, Clone, Serialize)]
pub struct ReplayReport {
    /// Samples in the log.
    pub log_samples: usize,
    /// The log's span (s).
    pub log_duration: f64,
    /// The time the errors cover (s).
    pub time: f64,
    /// Root mean square of `q − q_log` per joint over the run (rad).
    pub rms_q: Vec2,
    /// Largest `|q − q_log|` per joint (rad).
    pub max_q: Vec2,
    /// `q − q_log` at the end (rad).
    pub final_q: Vec2,
    /// Root mean square of `q̇ − q̇_log` per joint (rad/s).
    pub rms_qd: Vec2,
    /// Largest `|q̇ − q̇_log|` per joint (rad/s).
    pub max_qd: Vec2,
    /// `q̇ − q̇_log` at the end (rad/s).
    pub final_qd: Vec2,
}

impl ReplayReport {
    fn of(e: &elbow::control::replay::ReplayError) -> ReplayReport {
        ReplayReport {
            log_samples: e.log_samples,
            log_duration: e.log_duration,
            time: e.time,
            rms_q: e.rms_q(),
            max_q: e.max_q,
            final_q: e.final_q,
            rms_qd: e.rms_qd(),
            max_qd: e.max_qd,
            final_qd: e.final_qd,
        }
    }
}

/// `summary.json`'s `mpc`: the solve times of an on-line optimiser against its period.
#[derive(Debug, Clone, Serialize)]
pub struct MpcReport {
    /// Solves so far (the first, cold one included).
    pub solves: usize,
    /// The period each solve has (s): the re-plan period.
    pub control_period_s: f64,
    /// The longest solve (s).
    pub worst_solve_s: f64,
    /// The mean solve (s).
    pub mean_solve_s: f64,
    /// `worst_solve_s / control_period_s`: below 1 is faster than real time.
    pub worst_real_time_factor: f64,
    /// `mean_solve_s / control_period_s`.
    pub mean_real_time_factor: f64,
}

impl MpcReport {
    /// The report of solve times `t` against `period` (s).
    pub fn of(t: &elbow::control::mpc::SolveTiming, period: f64) -> MpcReport {
        MpcReport {
            solves: t.solves,
            control_period_s: period,
            worst_solve_s: t.worst_s,
            mean_solve_s: t.mean_s(),
            worst_real_time_factor: t.worst_s / period,
            mean_real_time_factor: t.mean_s() / period,
        }
    }
}

/// Everything a run reports (the shape of `summary.json`, a contract: docs/cli.md).
#[derive(Debug, Clone, Serialize)]
pub struct RunReport {
    /// The scenario's name.
    pub scenario: String,
    /// `completed`, `diverged`, `controller_failed` or `interrupted` (`running` for a
    /// report of a simulation that has not ended: Python's `Simulation.summary()`).
    pub status: &'static str,
    /// Why it did not complete; `null` when it did.
    pub message: Option<String>,
    /// The controller's kind.
    pub controller: String,
    /// The integrator's name.
    pub integrator: &'static str,
    /// Step (s).
    pub dt: f64,
    /// Steps taken.
    pub steps: u64,
    /// Samples recorded (the CSV's rows).
    pub rows: u64,
    /// The unit of `initial_state` and `final_state`'s `q` (and per second, `qd`).
    pub angle_unit: &'static str,
    /// `relative` (link 2 from link 1) or `absolute` (link 2 from +x).
    pub q2: &'static str,
    /// The state at `t = 0`.
    pub initial_state: StateReport,
    /// The state at the end.
    pub final_state: StateReport,
    /// How well a reference was tracked.
    pub tracking_error: TrackingReport,
    /// The energy account.
    pub energy: EnergyReport,
    /// The contact at the end, for a scenario with a wall; `null` otherwise.
    pub contact: Option<ContactReport>,
    /// When a `swing_up` controller first handed over to its LQR (s); `null` otherwise.
    pub switched_at: Option<f64>,
    /// For regulators about an equilibrium; `null` otherwise.
    pub balance: Option<BalanceReport>,
    /// For a replay of a log's torques: the state errors against the log (absent otherwise).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub replay: Option<ReplayReport>,
    /// For an on-line optimiser (`mpc`): its solve times against the control period;
    /// absent otherwise.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub mpc: Option<MpcReport>,
    /// For a scenario with `[output] realaigym`: the leaderboard's score of the run and its
    /// criteria (the shape of `elbow score --json`); absent otherwise.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub realaigym: Option<crate::realaigym::RealaigymReport>,
    /// Wall time of the run (s).
    pub run_time_s: f64,
    /// Peak resident memory of the process (MB), where the system tells it.
    pub peak_memory_mb: Option<f64>,
}

/// How a run ended, in words, with no non-finite number in them (the library's text of a
/// non-finite state prints the state, `NaN`).
pub fn outcome_text(o: &Outcome) -> String {
    match o {
        Outcome::Diverged {
            time,
            cause: Divergence::NonFinite { .. },
        } => format!(
            "simulation diverged at t = {time} s: the state became non-finite; reduce dt or the gains"
        ),
        other => other.to_string(),
    }
}

/// `|a − b| / max(|b|, tiny)` for vectors.
fn relative(a: Vec2, b: Vec2) -> f64 {
    (a[0] - b[0]).hypot(a[1] - b[1]) / b[0].hypot(b[1]).max(1e-300)
}

/// What a report says about a run's set-up: a [`Scenario`]'s ([`Scenario::facts`]), or a
/// running simulation's with its scenario's labels.
#[derive(Clone, Copy)]
pub struct Facts<'a> {
    /// The scenario's name.
    pub scenario: &'a str,
    /// The controller's kind (`ControllerKind::name`), or another label for it.
    pub controller: &'a str,
    /// The arm (the contact block's statics are computed on it).
    pub arm: &'a Arm,
    /// The run's settings (integrator, `dt`).
    pub config: &'a SimConfig,
    /// Whether the scenario has a wall (then the report has a contact block).
    pub has_wall: bool,
    /// The commanded contact force (N), for force control.
    pub force_command: Option<Vec2>,
    /// When a `swing_up` controller handed over to its LQR (s).
    pub switched_at: Option<f64>,
}

impl Scenario {
    /// What a report says about this scenario's set-up.
    pub fn facts(&self) -> Facts<'_> {
        Facts {
            scenario: &self.name,
            controller: self.controller_kind.name(),
            arm: &self.arm,
            config: &self.config,
            has_wall: self.wall.is_some(),
            force_command: self.force_command,
            switched_at: self.controller.switched_at(),
        }
    }
}

impl RunReport {
    /// The report of `run` of scenario `sc`, which took `run_time` seconds of wall time.
    pub fn new(sc: &Scenario, run: &Run, run_time: f64, units: Units) -> RunReport {
        let mut report = RunReport::of(
            &sc.facts(),
            &run.summary,
            Some(&run.outcome),
            run_time,
            units,
        );
        report.replay = sc.controller.replay_error().map(|e| ReplayReport::of(&e));
        let timing = sc.controller.solve_timing();
        report.mpc = timing.map(|(t, period)| MpcReport::of(&t, period));
        report
    }

    /// The report of a run with set-up `f`, summary `s` and `outcome` (`None`: still
    /// running), which took `run_time` seconds of wall time.
    pub fn of(
        f: &Facts<'_>,
        s: &RunSummary,
        outcome: Option<&Outcome>,
        run_time: f64,
        units: Units,
    ) -> RunReport {
        RunReport {
            scenario: f.scenario.to_string(),
            status: outcome.map_or("running", Outcome::status),
            message: match outcome {
                None | Some(Outcome::Completed) => None,
                Some(other) => Some(outcome_text(other)),
            },
            controller: f.controller.to_string(),
            integrator: f.config.integrator.name(),
            dt: f.config.dt,
            steps: s.steps,
            rows: s.rows,
            angle_unit: units.angle_unit(),
            q2: if units.absolute {
                "absolute"
            } else {
                "relative"
            },
            initial_state: units.state(&s.initial),
            final_state: units.state(&s.last),
            tracking_error: TrackingReport::of(s),
            energy: EnergyReport::of(s, f.config),
            contact: f.has_wall.then(|| ContactReport::of(f, s)),
            switched_at: f.switched_at,
            balance: s.balance.map(|b| BalanceReport {
                target: units.q(b.target),
                angle_tolerance_rad: elbow::sim::Balance::ANGLE_TOLERANCE,
                rate_tolerance_rad_s: elbow::sim::Balance::RATE_TOLERANCE,
                reached_at: b.reached_at,
                held_from: b.held_from,
            }),
            replay: None,
            mpc: None,
            realaigym: None,
            run_time_s: run_time,
            peak_memory_mb: None,
        }
    }

    /// The report as a JSON value, with any `-0` written as `0`: the one serialisation of
    /// the report (summary.json, `--json`, Python's summary).
    pub fn to_json(&self) -> serde_json::Value {
        let mut v = serde_json::to_value(self).unwrap_or_default();
        no_negative_zero(&mut v);
        v
    }

    /// `summary.json`'s text: [`RunReport::to_json`], pretty, with a final newline.
    pub fn summary_json(&self) -> String {
        serde_json::to_string_pretty(&self.to_json()).unwrap_or_default() + "\n"
    }

    /// The human summary, a few lines.
    pub fn human(&self, description: Option<&str>) -> String {
        let mut t = String::new();
        self.human_state(&mut t, description);
        self.human_tracking(&mut t);
        self.human_energy(&mut t);
        self.human_contact_and_balance(&mut t);
        if let Some(r) = &self.replay {
            let _ = writeln!(
                t,
                "  against the replayed log: q error rms [{}, {}] rad, max [{}, {}] rad",
                sig(r.rms_q[0]),
                sig(r.rms_q[1]),
                sig(r.max_q[0]),
                sig(r.max_q[1])
            );
        }
        let _ = write!(t, "  {} steps in {:.3} s", self.steps, self.run_time_s);
        t
    }

    /// The first lines: what ran, how it ended, where the arm ended.
    fn human_state(&self, t: &mut String, description: Option<&str>) {
        let f = sig;
        let fs = &self.final_state;
        let _ = writeln!(
            t,
            "{} ({}, {}): {}",
            self.scenario, self.controller, self.integrator, self.status
        );
        if let Some(d) = description {
            let _ = writeln!(t, "  {d}");
        }
        if let Some(m) = &self.message {
            let _ = writeln!(t, "  {m}");
        }
        let _ = writeln!(
            t,
            "  t = {} s, q = [{}, {}] {}{}, tip = ({}, {}) m",
            f(fs.t),
            f(fs.q[0]),
            f(fs.q[1]),
            self.angle_unit,
            if self.q2 == "absolute" {
                " (q2 absolute)"
            } else {
                ""
            },
            f(fs.tip[0]),
            f(fs.tip[1])
        );
    }

    /// The tracking errors, for a controller that tracks something.
    fn human_tracking(&self, t: &mut String) {
        let o = |x: Option<f64>| x.map_or("-".to_string(), sig);
        let te = &self.tracking_error;
        if te.joint_max.is_some() {
            let _ = writeln!(
                t,
                "  joint tracking error: max {} rad, final {} rad",
                o(te.joint_max),
                o(te.joint_final)
            );
        }
        if te.tip_max.is_some() {
            let _ = writeln!(
                t,
                "  tip error: max {} m, final {} m",
                o(te.tip_max),
                o(te.tip_final)
            );
        }
    }

    /// The energy account.
    fn human_energy(&self, t: &mut String) {
        let f = sig;
        let e = &self.energy;
        let passive = e.actuator_work == 0.0 && e.contact_work == 0.0 && e.friction_work == 0.0;
        if passive {
            let _ = writeln!(
                t,
                "  energy: {} J -> {} J (drift {} J: no work is done, so this is the integrator's error)",
                f(e.initial),
                f(e.r#final),
                f(e.r#final - e.initial)
            );
        } else {
            let _ = writeln!(
                t,
                "  energy: {} J -> {} J; work done by motors {} J, contact {} J, friction {} J; balance error {} J",
                f(e.initial),
                f(e.r#final),
                f(e.actuator_work),
                f(e.contact_work),
                f(e.friction_work),
                format_args!("{:.3e}", e.balance_error)
            );
        }
        if let Some(c) = &e.closed_loop {
            let _ = writeln!(
                t,
                "  closed-loop energy (arm + controller's spring): {} J -> {} J",
                f(c.initial),
                f(c.r#final)
            );
        }
        if let Some(c) = &e.step_too_coarse {
            let advice = c.suggested_dt.map_or_else(
                || "tighten rtol".to_string(),
                |h| format!("dt = {} s would meet it", f(h)),
            );
            let _ = writeln!(
                t,
                "  warning: the balance error is above {} J (1e-6 of the energy scale): the step dt = {} s is too coarse for this run; {advice}",
                format_args!("{:.3e}", c.tolerance),
                f(self.dt),
            );
        }
    }

    /// The contact with the wall, the hand-over to the LQR and the balance.
    fn human_contact_and_balance(&self, t: &mut String) {
        let f = sig;
        if let Some(c) = &self.contact {
            let _ = writeln!(
                t,
                "  force of the tip on the wall ({}, {}) N (the wall pushes back with the opposite); tau = ({}, {}) N m vs statics J^T F + g = ({}, {}) N m",
                f(c.force[0]),
                f(c.force[1]),
                f(c.tau[0]),
                f(c.tau[1]),
                f(c.statics_tau[0]),
                f(c.statics_tau[1])
            );
        }
        if let Some(ts) = self.switched_at {
            let _ = writeln!(t, "  handed over to the LQR at t = {} s", f(ts));
        }
        if let Some(b) = &self.balance {
            let at = format!(
                "[{}, {}] {}",
                f(b.target[0]),
                f(b.target[1]),
                self.angle_unit
            );
            let _ = match (b.reached_at, b.held_from) {
                (_, Some(h)) => writeln!(t, "  balanced at {at} from t = {} s to the end", f(h)),
                (Some(r), None) => writeln!(
                    t,
                    "  reached {at} at t = {} s but did not stay balanced to the end",
                    f(r)
                ),
                (None, None) => writeln!(t, "  never balanced at {at}"),
            };
        }
    }

    /// The sweep row's cells after the index and the varied values, in the order of
    /// [`SWEEP_COLUMNS`].
    pub fn row(&self) -> [String; SWEEP_COLUMNS.len()] {
        let n = |x: f64| num(x);
        let o = |x: Option<f64>| x.map_or(String::new(), n);
        let fs = &self.final_state;
        let force = self.contact.as_ref().map_or([0.0, 0.0], |c| c.force);
        [
            self.status.to_string(),
            self.message.as_deref().map_or(String::new(), csv_text),
            n(fs.t),
            n(fs.q[0]),
            n(fs.q[1]),
            n(fs.qd[0]),
            n(fs.qd[1]),
            n(fs.tip[0]),
            n(fs.tip[1]),
            o(self.tracking_error.joint_max),
            o(self.tracking_error.tip_max),
            o(self.tracking_error.tip_final),
            n(self.energy.balance_error),
            n(force[0]),
            n(force[1]),
            o(self.tracking_error.settling_time),
            o(self.tracking_error.overshoot),
            o(self
                .tracking_error
                .tip_rms
                .or(self.tracking_error.joint_rms)),
            o(self.contact.as_ref().map(|c| c.peak_force)),
            o(self.balance.as_ref().and_then(|b| b.held_from)),
            n(self.run_time_s),
        ]
    }
}

/// The sweep CSV's columns after `index` and one per varied key (a contract: docs/sweeps.md).
pub const SWEEP_COLUMNS: [&str; 21] = [
    "status",
    "reason",
    "t_final",
    "q1",
    "q2",
    "qd1",
    "qd2",
    "tip_x",
    "tip_y",
    "joint_error_max",
    "tip_error_max",
    "tip_error_final",
    "energy_balance_error",
    "fx",
    "fy",
    "settling_time",
    "overshoot",
    "error_rms",
    "contact_force_peak",
    "balanced_from",
    "run_time_s",
];

/// Text for one CSV cell: quoted, inner quotes doubled, on one line.
pub fn csv_text(s: &str) -> String {
    let one_line = s.replace(['\n', '\r'], " ");
    format!("\"{}\"", one_line.replace('"', "\"\""))
}

impl TrackingReport {
    fn of(s: &RunSummary) -> TrackingReport {
        TrackingReport {
            joint_max: s.max_joint_error,
            joint_final: s.final_joint_error,
            tip_max: s.max_tip_error,
            tip_final: s.final_tip_error,
            joint_rms: s.joint_error.map(|e| e.rms),
            tip_rms: s.tip_error.map(|e| e.rms),
            settling_time: s.tip_error.or(s.joint_error).map(|e| e.settling_time),
            overshoot: s.tip_error.or(s.joint_error).map(|e| e.overshoot),
        }
    }
}

impl EnergyReport {
    /// The balance every run should meet, relative to its energy scale (the shipped
    /// scenarios meet it at RK4, 1 ms; `tests/energy_account.rs`).
    pub const BALANCE_TOLERANCE: f64 = 1e-6;

    fn of(s: &RunSummary, config: &SimConfig) -> EnergyReport {
        let (last, e0) = (&s.last, s.initial.energy);
        let w = last.work;
        let closed_loop = match (s.initial.controller_energy, last.controller_energy) {
            (Some(a), Some(b)) => Some(ClosedLoopReport {
                initial: e0 + a,
                r#final: last.energy + b,
            }),
            _ => None,
        };
        EnergyReport {
            initial: e0,
            r#final: last.energy,
            actuator_work: w.actuator,
            contact_work: w.external,
            friction_work: w.friction,
            balance_error: last.energy - e0 - w.total(),
            closed_loop,
            step_too_coarse: None,
        }
        .with_step_check(config)
    }

    /// [`EnergyReport::step_too_coarse`] filled in when the balance misses its tolerance.
    fn with_step_check(mut self, config: &SimConfig) -> EnergyReport {
        let scale = [self.actuator_work, self.contact_work, self.friction_work]
            .iter()
            .fold(
                self.initial.abs().max((self.r#final - self.initial).abs()),
                |m, w| m.max(w.abs()),
            );
        let tolerance = Self::BALANCE_TOLERANCE * scale;
        let err = self.balance_error.abs();
        // A non-finite account (a diverged run) is the outcome's to report, not the step's.
        if !(err > tolerance && err.is_finite() && tolerance > 0.0) {
            return self;
        }
        let order = match config.integrator {
            Integrator::Euler | Integrator::SemiImplicitEuler => Some(1.0),
            Integrator::Rk4 => Some(4.0),
            Integrator::DormandPrince45(_) => None,
        };
        let suggested_dt =
            order.map(|p| round_down_125(config.dt * (tolerance / err).powf(1.0 / p) / 2.0));
        self.step_too_coarse = Some(CoarseStepReport {
            tolerance,
            suggested_dt,
        });
        self
    }
}

/// The largest of 1, 2 or 5 × 10^k not above `x > 0`.
fn round_down_125(x: f64) -> f64 {
    let decade = 10f64.powf(x.log10().floor());
    let m = x / decade;
    let lead = if m >= 5.0 {
        5.0
    } else if m >= 2.0 {
        2.0
    } else {
        1.0
    };
    lead * decade
}

impl ContactReport {
    /// The contact at the end: the force, the torques, and the statics they should match.
    fn of(f: &Facts<'_>, s: &RunSummary) -> ContactReport {
        let last = &s.last;
        let (q, force) = (last.state.q, last.contact_force);
        let jt = jacobian(f.arm, q).tr_mul_vec(force);
        let g = dynamics::gravity(f.arm, q);
        let statics = [jt[0] + g[0], jt[1] + g[1]];
        ContactReport {
            force,
            command: f.force_command,
            tau: last.tau,
            statics_tau: statics,
            statics_relative_error: relative(last.tau, statics),
            force_relative_error: f.force_command.map(|fd| relative(force, fd)),
            peak_force: s.peak_contact_force,
        }
    }
}

/// The kind of error a run that ended with `o` is, or `None` for a completed run: a
/// divergence, an interruption, or bad input (a controller that failed on its values).
pub fn outcome_kind(o: &Outcome) -> Option<crate::ErrorKind> {
    match o {
        Outcome::Completed => None,
        Outcome::Diverged { .. } => Some(crate::ErrorKind::Diverged),
        Outcome::ControllerFailed { .. } => Some(crate::ErrorKind::Input),
        Outcome::Interrupted { .. } => Some(crate::ErrorKind::Interrupted),
    }
}
