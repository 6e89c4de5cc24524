//! What a run hands out: one [`Sample`] per recorded instant, sent to a [`Recorder`].

use crate::integrate::Work;
use crate::linalg::Vec2;
use crate::statespace::State;

/// One recorded instant.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Sample {
    /// Time (s).
    pub t: f64,
    /// Joint angles (rad) and rates (rad/s).
    pub state: State,
    /// Joint torques applied by the motors after saturation (N·m).
    pub tau: Vec2,
    /// Tip position (m).
    pub tip: Vec2,
    /// Tip velocity (m/s).
    pub tip_velocity: Vec2,
    /// Force the tip exerts on the obstacles (N), summed; zero without contact.
    pub contact_force: Vec2,
    /// Mechanical energy `T + V` of the arm (J).
    pub energy: f64,
    /// Work done on the arm since `t = 0` (J), by the motors, external forces on the tip
    /// and friction, integrated with the step's own quadrature: `energy − energy(0)` equals
    /// its total up to the integrator's error.
    pub work: Work,
    /// Energy stored in the controller (J), e.g. the virtual spring `½ eᵀ K e` of a
    /// Cartesian stiffness controller; `None` for controllers that store none.
    pub controller_energy: Option<f64>,
    /// The joint configuration the controller is steering to (rad), if it has one.
    pub reference_q: Option<Vec2>,
    /// The tip position it is steering to (m), if it has one.
    pub reference_tip: Option<Vec2>,
}

impl Sample {
    /// The names of [`Sample::to_row`]'s values, in order: the header of `elbow simulate`'s
    /// CSV (a file-format contract: SI units, radians, relative `q2`).
    pub const COLUMNS: [&'static str; 14] = [
        "t", "q1", "q2", "qd1", "qd2", "tau1", "tau2", "x", "y", "xd", "yd", "fx", "fy", "energy",
    ];

    /// The sample as one flat row, in the order of [`Sample::COLUMNS`].
    pub fn to_row(&self) -> [f64; 14] {
        let (q, qd) = (self.state.q, self.state.qd);
        [
            self.t,
            q[0],
            q[1],
            qd[0],
            qd[1],
            self.tau[0],
            self.tau[1],
            self.tip[0],
            self.tip[1],
            self.tip_velocity[0],
            self.tip_velocity[1],
            self.contact_force[0],
            self.contact_force[1],
            self.energy,
        ]
    }
}

/// Where samples go: a `Vec`, a CSV stream, a decimating summary, ...
pub trait Recorder {
    /// Take one sample.
    fn record(&mut self, sample: &Sample);

    /// Whether this recorder looks at the samples at all (a [`Discard`] does not, and then
    /// the simulator does not build them).
    fn wants_samples(&self) -> bool {
        true
    }
}

impl Recorder for Vec<Sample> {
    fn record(&mut self, sample: &Sample) {
        self.push(*sample);
    }
}

/// A recorder that keeps nothing (when only the [`RunSummary`](super::RunSummary) is wanted).
#[derive(Debug, Clone, Copy, Default)]
pub struct Discard;

impl Recorder for Discard {
    fn record(&mut self, _: &Sample) {}
    fn wants_samples(&self) -> bool {
        false
    }
}
