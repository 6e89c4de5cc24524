//! The standard figures of a run, built from its samples.

use crate::plot::{Chart, Overlay, Series};
use crate::theme::PALETTE;
use crate::RunExtras;
use elbow::angles::wrap_angle;
use elbow::{Arm, Sample, Vec2, Wall};

fn series(name: &str, color: usize, samples: &[Sample], f: impl Fn(&Sample) -> f64) -> Series {
    Series {
        name: name.into(),
        points: samples.iter().map(|s| [s.t, f(s)]).collect(),
        color: PALETTE[color],
        dashed: false,
    }
}

fn time_chart(title: &str, y: &str, series: Vec<Series>) -> Chart {
    Chart {
        title: title.into(),
        x_label: "t (s)".into(),
        y_label: y.into(),
        series,
        overlays: vec![],
        equal_aspect: false,
    }
}

/// The work terms of the energy balance along a run (J), one value per sample, integrated
/// over the samples by the corrected trapezoidal rule (the integral of the cubic Hermite
/// interpolant with finite-difference slopes: fourth order where the power is smooth, second
/// order across a kink such as a contact switching on between two samples):
///
/// ```text
/// motors   W_m(t) = ∫ τ · q̇ dt            (τ after saturation)
/// wall     W_c(t) = −∫ F · ẋ dt           (F: the tip's push on the wall, so −F acts on the tip)
/// friction W_f(t) = −∫ q̇ · F(q̇) dt
/// balance  E(t) − E(0) − (W_m + W_c + W_f)  (zero up to that quadrature)
/// ```
#[derive(Debug, Clone, PartialEq, Default)]
pub struct EnergyAccount {
    /// `E − E0` (J).
    pub change: Vec<f64>,
    /// Work of the motors (J).
    pub motors: Vec<f64>,
    /// Work of the wall on the tip (J).
    pub wall: Vec<f64>,
    /// Work of the joint friction (J, ≤ 0).
    pub friction: Vec<f64>,
    /// `E − E0 − (motors + wall + friction)` (J).
    pub balance: Vec<f64>,
}

/// Mechanical power into the arm at one sample (W): motors, wall, friction.
fn powers(arm: &Arm, s: &Sample) -> [f64; 3] {
    let (qd, fr) = (s.state.qd, elbow::dynamics::friction(arm, s.state.qd));
    let f = s.contact_force;
    [
        s.tau[0] * qd[0] + s.tau[1] * qd[1],
        -(f[0] * s.tip_velocity[0] + f[1] * s.tip_velocity[1]),
        -(fr[0] * qd[0] + fr[1] * qd[1]),
    ]
}

/// The [`EnergyAccount`] of `samples`, with the work terms `work` (J, `[motors, contact,
/// friction]` up to each sample) when the simulator gives them, else summed over the samples.
pub fn energy_account_with(
    arm: &Arm,
    samples: &[Sample],
    work: Option<&[[f64; 3]]>,
) -> EnergyAccount {
    let Some(work) = work.filter(|w| w.len() == samples.len()) else {
        return energy_account(arm, samples);
    };
    let e0 = samples.first().map_or(0.0, |s| s.energy);
    let mut acc = EnergyAccount::default();
    for (s, w) in samples.iter().zip(work) {
        acc.push(s.energy - e0, *w);
    }
    acc
}

impl EnergyAccount {
    /// One more sample: the change in energy and the work terms so far (J).
    fn push(&mut self, change: f64, w: [f64; 3]) {
        self.change.push(change);
        self.motors.push(w[0]);
        self.wall.push(w[1]);
        self.friction.push(w[2]);
        self.balance.push(change - (w[0] + w[1] + w[2]));
    }
}

/// The [`EnergyAccount`] of `samples`, the work terms summed over the samples (see
/// [`EnergyAccount`]).
pub fn energy_account(arm: &Arm, samples: &[Sample]) -> EnergyAccount {
    let mut acc = EnergyAccount::default();
    let Some(first) = samples.first() else {
        return acc;
    };
    let n = samples.len();
    let p: Vec<[f64; 3]> = samples.iter().map(|s| powers(arm, s)).collect();
    let t = |i: usize| samples[i].t;
    // Slopes of the power by finite differences (central inside, one-sided at the ends).
    let slope = |i: usize, k: usize| -> f64 {
        if n < 2 {
            return 0.0;
        }
        let (a, b) = (i.saturating_sub(1), (i + 1).min(n - 1));
        (p[b][k] - p[a][k]) / (t(b) - t(a))
    };
    let mut w = [0.0f64; 3];
    for (i, s) in samples.iter().enumerate() {
        if i > 0 {
            let h = t(i) - t(i - 1);
            for (k, wk) in w.iter_mut().enumerate() {
                // The integral of the cubic Hermite interpolant: the trapezoid plus its end
                // correction, fourth order where the power is smooth.
                *wk += 0.5 * h * (p[i - 1][k] + p[i][k])
                    + h * h / 12.0 * (slope(i - 1, k) - slope(i, k));
            }
        }
        acc.push(s.energy - first.energy, w);
    }
    acc
}

fn from_values(name: &str, color: usize, samples: &[Sample], v: &[f64]) -> Series {
    Series {
        name: name.into(),
        points: samples.iter().zip(v).map(|(s, y)| [s.t, *y]).collect(),
        color: PALETTE[color],
        dashed: false,
    }
}

/// The energy chart: `E − E0` and, when any is not zero, the work of the motors, the wall and
/// friction, with the balance error of the sums over the samples.
pub fn energy_chart(arm: &Arm, samples: &[Sample]) -> Chart {
    energy_chart_with(arm, samples, None)
}

/// [`energy_chart`] with the simulator's own work terms when given (see
/// [`energy_account_with`]); the balance's legend says which.
pub fn energy_chart_with(arm: &Arm, samples: &[Sample], work: Option<&[[f64; 3]]>) -> Chart {
    energy_chart_towards(arm, samples, work, None)
}

/// The energy of the arm at rest at `q_eq` (J): `E_eq = T + V = V(q_eq)`, on the same zero as
/// the samples' energy (`T + V`, `V = 0` with both centres of mass at the base's height; see
/// [`elbow::dynamics::energy`]). For the upright equilibrium this is the energy a swing-up
/// pumps towards, [`elbow::underactuated::SwingUp::target_energy`].
pub fn equilibrium_energy(arm: &Arm, q_eq: Vec2) -> f64 {
    elbow::dynamics::energy(arm, q_eq, [0.0, 0.0]).total
}

/// [`energy_chart_with`], and with an equilibrium `q_eq` (of an `lqr` or `swing_up` run) a
/// dashed horizontal line at `E_eq − E0` ([`equilibrium_energy`], on the plot's `E − E0`
/// scale), labelled with `E_eq`: the energy a swing-up pumps the arm towards.
pub fn energy_chart_towards(
    arm: &Arm,
    samples: &[Sample],
    work: Option<&[[f64; 3]]>,
    equilibrium: Option<Vec2>,
) -> Chart {
    let exact = work.is_some_and(|w| w.len() == samples.len());
    let acc = energy_account_with(arm, samples, work);
    let e0 = samples.first().map_or(0.0, |s| s.energy);
    let mut series = vec![from_values(
        &format!("E − E0 (E0 = {} J)", sig(e0)),
        2,
        samples,
        &acc.change,
    )];
    let mut working = Vec::new();
    for (name, color, v) in [
        ("motors", 0, &acc.motors),
        ("wall", 1, &acc.wall),
        ("friction", 3, &acc.friction),
    ] {
        if v.iter().any(|x| *x != 0.0) {
            working.push(name);
            series.push(from_values(name, color, samples, v));
        }
    }
    let title = if !working.is_empty() {
        let name = if exact {
            "balance error"
        } else {
            "balance (sums over samples)"
        };
        series.push(Series {
            dashed: true,
            ..from_values(name, 4, samples, &acc.balance)
        });
        format!("Energy account: E − E0 = work of {}", working.join(" + "))
    } else {
        "Energy E − E0 (no work done: a drift is integration error)".to_string()
    };
    let mut chart = time_chart(&title, "energy (J)", series);
    if let Some(q) = equilibrium {
        let e = equilibrium_energy(arm, q);
        chart.overlays.push(Overlay::HLine {
            y: e - e0,
            label: format!("at rest at the equilibrium: E = {} J", sig(e)),
            color: PALETTE[5],
        });
    }
    chart
}

/// `v` to 6 significant digits, without a trailing `.0` or `-0`.
fn sig(v: f64) -> String {
    if v == 0.0 || !v.is_finite() {
        return "0".into();
    }
    let d = (5 - v.abs().log10().floor() as i32).max(0) as usize;
    let s = format!("{v:.d$}");
    let s = if s.contains('.') {
        s.trim_end_matches('0').trim_end_matches('.').to_string()
    } else {
        s
    };
    if s == "-0" {
        "0".into()
    } else {
        s
    }
}

/// Phase portraits: `q̇ᵢ` against `qᵢ` for each joint, with the start marked.
pub fn phase_chart(samples: &[Sample]) -> Chart {
    phase_chart_about(samples, None)
}

/// [`phase_chart`]; with an equilibrium `q_eq` (of an `lqr` or `swing_up` run) the angles are
/// wrapped into `(−π, π]` ([`elbow::angles::wrap_angle`]), so that an orbit swung up to the
/// equilibrium closes on it however many turns the arm made, the curve is broken where an
/// angle wraps (no line across the plot), and `(q_eq,ᵢ, 0)` is marked for each joint.
pub fn phase_chart_about(samples: &[Sample], equilibrium: Option<Vec2>) -> Chart {
    let wrap = |a: f64| {
        if equilibrium.is_some() {
            wrap_angle(a)
        } else {
            a
        }
    };
    let mut series = Vec::new();
    for (j, color) in PALETTE.iter().take(2).enumerate() {
        let mut piece: Vec<[f64; 2]> = Vec::new();
        let mut first = true;
        for s in samples {
            let p = [wrap(s.state.q[j]), s.state.qd[j]];
            if let Some(prev) = piece.last() {
                if (p[0] - prev[0]).abs() > std::f64::consts::PI {
                    // Wrapped: end this piece, start another (unnamed: one legend entry).
                    series.push(Series {
                        name: if first {
                            format!("joint {}", j + 1)
                        } else {
                            String::new()
                        },
                        points: std::mem::take(&mut piece),
                        color: *color,
                        dashed: false,
                    });
                    first = false;
                }
            }
            piece.push(p);
        }
        series.push(Series {
            name: if first {
                format!("joint {}", j + 1)
            } else {
                String::new()
            },
            points: piece,
            color: *color,
            dashed: false,
        });
    }
    let mut chart = Chart {
        title: if equilibrium.is_some() {
            "Phase portraits (angles wrapped to (−π, π])".into()
        } else {
            "Phase portraits".into()
        },
        x_label: "q (rad)".into(),
        y_label: "q̇ (rad/s)".into(),
        series,
        overlays: vec![],
        equal_aspect: false,
    };
    if let Some(s) = samples.first() {
        for (j, color) in PALETTE.iter().take(2).enumerate() {
            chart.overlays.push(Overlay::Marker {
                at: [wrap(s.state.q[j]), s.state.qd[j]],
                label: format!("start {}", j + 1),
                color: *color,
            });
        }
    }
    if let Some(q) = equilibrium {
        for (j, color) in PALETTE.iter().take(2).enumerate() {
            chart.overlays.push(Overlay::Marker {
                at: [wrap(q[j]), 0.0],
                label: format!("equilibrium {}", j + 1),
                color: *color,
            });
        }
    }
    chart
}

/// Joint power `τᵢ q̇ᵢ` (W) of each motor against time: positive when the motor does work on
/// the arm.
pub fn power_chart(samples: &[Sample]) -> Chart {
    time_chart(
        "Joint power τ·q̇ (motor work rate)",
        "power (W)",
        vec![
            series("τ1 q̇1", 0, samples, |s| s.tau[0] * s.state.qd[0]),
            series("τ2 q̇2", 1, samples, |s| s.tau[1] * s.state.qd[1]),
        ],
    )
}

/// The figures `elbow simulate` writes, as `(file stem, chart)`. The contact force is
/// included only when there is a wall; `command` adds the commanded force as dashed lines.
/// The tip path shows the base and the reachable annulus of `arm`.
pub fn run_figures(
    arm: &Arm,
    samples: &[Sample],
    wall: Option<&Wall>,
    command: Option<[f64; 2]>,
) -> Vec<(&'static str, Chart)> {
    run_figures_with(arm, samples, wall, command, &RunExtras::default())
}

/// [`run_figures`] with references and a set point (see [`RunExtras`]; its series must have
/// one value per sample, which [`RunExtras::check`] tells): the desired tip path dashed and
/// `x0` marked on the tip path, and the `tracking_error` (`q_d − q`, rad) and `tip_error`
/// (`|x_d − x|`, m) plots.
pub fn run_figures_with(
    arm: &Arm,
    samples: &[Sample],
    wall: Option<&Wall>,
    command: Option<[f64; 2]>,
    extras: &RunExtras,
) -> Vec<(&'static str, Chart)> {
    let [angles, velocities, torques] = joint_charts(samples);
    let mut v = vec![
        ("joint_angles", angles),
        ("joint_velocities", velocities),
        ("joint_torques", torques),
        ("tip_path", tip_path_chart(arm, samples, wall, extras)),
        (
            "energy",
            energy_chart_towards(arm, samples, extras.work, extras.equilibrium),
        ),
        ("phase", phase_chart_about(samples, extras.equilibrium)),
        ("joint_power", power_chart(samples)),
    ];
    if let Some(r) = extras.reference_q.filter(|r| r.len() == samples.len()) {
        v.push(("tracking_error", tracking_error_chart(samples, r)));
    }
    if let Some(r) = extras.reference_tip.filter(|r| r.len() == samples.len()) {
        v.push(("tip_error", tip_error_chart(samples, r)));
    }
    if wall.is_some() {
        v.push(("contact_force", contact_force_chart(samples, command)));
    }
    v
}

/// Joint angles (rad), velocities (rad/s) and torques after saturation (N·m) against time.
fn joint_charts(samples: &[Sample]) -> [Chart; 3] {
    [
        time_chart(
            "Joint angles",
            "angle (rad)",
            vec![
                series("q1", 0, samples, |s| s.state.q[0]),
                series("q2 (relative)", 1, samples, |s| s.state.q[1]),
            ],
        ),
        time_chart(
            "Joint velocities",
            "rate (rad/s)",
            vec![
                series("q̇1", 0, samples, |s| s.state.qd[0]),
                series("q̇2", 1, samples, |s| s.state.qd[1]),
            ],
        ),
        time_chart(
            "Joint torques (after saturation)",
            "torque (N·m)",
            vec![
                series("τ1", 0, samples, |s| s.tau[0]),
                series("τ2", 1, samples, |s| s.tau[1]),
            ],
        ),
    ]
}

/// The tip's path (m) in the reachable annulus, with the base, the desired path dashed, `x0`,
/// the start and end marked, and the wall.
fn tip_path_chart(arm: &Arm, samples: &[Sample], wall: Option<&Wall>, extras: &RunExtras) -> Chart {
    let mut path = Chart {
        title: "Tip path".into(),
        x_label: "x (m)".into(),
        y_label: "y (m)".into(),
        series: vec![Series {
            name: "tip".into(),
            points: samples.iter().map(|s| s.tip).collect(),
            color: PALETTE[0],
            dashed: false,
        }],
        overlays: vec![
            Overlay::Circle {
                center: [0.0, 0.0],
                radius: arm.reach(),
                label: format!("reach {} m", sig(arm.reach())),
            },
            Overlay::Base { at: [0.0, 0.0] },
        ],
        equal_aspect: true,
    };
    if arm.inner_reach() > 1e-9 * arm.reach() {
        path.overlays.insert(
            1,
            Overlay::Circle {
                center: [0.0, 0.0],
                radius: arm.inner_reach(),
                label: format!("inner reach {} m", sig(arm.inner_reach())),
            },
        );
    }
    if let Some(r) = extras.reference_tip.filter(|r| r.len() == samples.len()) {
        path.series.insert(
            0,
            Series {
                name: "desired".into(),
                points: r.to_vec(),
                color: PALETTE[3],
                dashed: true,
            },
        );
    }
    path.overlays
        .extend(tip_path_markers(samples, wall, extras));
    path
}

/// The tip path's marks in drawing order: `x0`, start, end, the wall's line.
fn tip_path_markers(samples: &[Sample], wall: Option<&Wall>, extras: &RunExtras) -> Vec<Overlay> {
    let mut marks = Vec::new();
    if let Some(x0) = extras.x0 {
        marks.push(Overlay::Marker {
            at: x0,
            label: "x0".into(),
            color: PALETTE[3],
        });
    }
    if let (Some(first), Some(last)) = (samples.first(), samples.last()) {
        marks.push(Overlay::Marker {
            at: first.tip,
            label: "start".into(),
            color: PALETTE[2],
        });
        marks.push(Overlay::Marker {
            at: last.tip,
            label: "end".into(),
            color: PALETTE[1],
        });
    }
    if let Some(w) = wall {
        let n = w.normal();
        marks.push(Overlay::Line {
            point: w.point(),
            dir: [-n[1], n[0]],
            label: "wall".into(),
        });
    }
    marks
}

/// The joint tracking error `q_d − q` (rad) against time, `reference` one `q_d` per sample.
fn tracking_error_chart(samples: &[Sample], reference: &[Vec2]) -> Chart {
    let e = |j: usize| -> Vec<f64> {
        samples
            .iter()
            .zip(reference)
            .map(|(s, d)| d[j] - s.state.q[j])
            .collect()
    };
    time_chart(
        "Tracking error q_d − q",
        "error (rad)",
        vec![
            from_values("q1 error", 0, samples, &e(0)),
            from_values("q2 error", 1, samples, &e(1)),
        ],
    )
}

/// The tip tracking error `|x_d − x|` (m) against time, `reference` one `x_d` per sample.
fn tip_error_chart(samples: &[Sample], reference: &[Vec2]) -> Chart {
    let e: Vec<f64> = samples
        .iter()
        .zip(reference)
        .map(|(s, d)| (d[0] - s.tip[0]).hypot(d[1] - s.tip[1]))
        .collect();
    time_chart(
        "Tip tracking error |x_d − x|",
        "error (m)",
        vec![from_values("|x_d − x|", 0, samples, &e)],
    )
}

/// The force the tip exerts on the wall (N) against time, with the commanded force dashed.
fn contact_force_chart(samples: &[Sample], command: Option<[f64; 2]>) -> Chart {
    let mut s = vec![
        series("fx", 0, samples, |s| s.contact_force[0]),
        series("fy", 1, samples, |s| s.contact_force[1]),
    ];
    if let (Some(fd), Some(a), Some(b)) = (command, samples.first(), samples.last()) {
        for (i, name) in [(0, "fx command"), (1, "fy command")] {
            s.push(Series {
                name: name.into(),
                points: vec![[a.t, fd[i]], [b.t, fd[i]]],
                color: PALETTE[i],
                dashed: true,
            });
        }
    }
    time_chart("Contact force (tip on wall)", "force (N)", s)
}
