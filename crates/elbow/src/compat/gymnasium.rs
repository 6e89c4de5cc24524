//! Gymnasium's `Acrobot-v1` dynamics, operation for operation, for one env or a batch.
//!
//! `gymnasium/envs/classic_control/acrobot.py` integrates Sutton and Barto's acrobot with one
//! classic RK4 step of `dt` (0.2 s) per action on the augmented state `(θ1, θ2, θ̇1, θ̇2, τ)`,
//! then wraps the angles to `[−π, π]` and clips the rates to `±4π`, `±9π` rad/s. `θ1` is
//! measured from the downward vertical, `θ2` relative to link 1; only joint 2 is actuated:
//!
//! ```text
//! d1 = m1 lc1² + m2 (l1² + lc2² + 2 l1 lc2 cos θ2) + I1 + I2
//! d2 = m2 (lc2² + l1 lc2 cos θ2) + I2
//! φ2 = m2 lc2 g cos(θ1 + θ2 − π/2)
//! φ1 = −m2 l1 lc2 θ̇2² sin θ2 − 2 m2 l1 lc2 θ̇2 θ̇1 sin θ2 + (m1 lc1 + m2 l1) g cos(θ1 − π/2) + φ2
//! θ̈2 = (τ + d2/d1 φ1 − m2 l1 lc2 θ̇1² sin θ2 − φ2) / (m2 lc2² + I2 − d2²/d1)   ("book")
//! θ̈1 = −(d2 θ̈2 + φ1) / d1
//! ```
//!
//! These are [`crate::dynamics::forward_dynamics`] for the arm
//! [`crate::Arm::gymnasium_acrobot`] after the change of angle `q1 = θ1 − π/2` (tested to
//! 1e-12 in `tests/gymnasium.rs`); this module exists because Gymnasium users compare
//! trajectories bit for bit, and that needs Gymnasium's own order of operations.
//!
//! To give the same floating-point results as the Python code, every expression below keeps
//! its operation order, `x**2` is libm's `pow(x, 2.0)` (what NumPy's float64 scalar power
//! calls; it differs from `x*x` in the last bit for about one argument in a thousand; see
//! [`python_square`] for how it is reproduced cheaply), and `sin`/`cos` are libm's (which
//! NumPy's float64 loops match on this platform; `tests/gymnasium.rs` checks a trace made by
//! Gymnasium 1.4.0 itself).
//!
//! Many envs at once: [`Acrobot::step_rows`], exactly, or in the vectorised arithmetic of
//! [`crate::batch::acrobot_v1_rows`] (a few ulps away, several times faster).

use crate::error::{Error, Result};
use crate::simd::Simd;
use std::f64::consts::PI;

/// The acrobot's parameters and settings, as the class attributes of Gymnasium's `AcrobotEnv`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Params {
    /// `LINK_MASS_1` (kg).
    pub m1: f64,
    /// `LINK_MASS_2` (kg).
    pub m2: f64,
    /// `LINK_LENGTH_1` (m).
    pub l1: f64,
    /// `LINK_COM_POS_1` (m from joint 1).
    pub lc1: f64,
    /// `LINK_COM_POS_2` (m from joint 2).
    pub lc2: f64,
    /// `LINK_MOI` of link 1 (kg·m²).
    pub i1: f64,
    /// `LINK_MOI` of link 2 (kg·m²).
    pub i2: f64,
    /// Gravity (m/s²); Gymnasium hard-codes 9.8.
    pub g: f64,
    /// `MAX_VEL_1` (rad/s).
    pub max_vel1: f64,
    /// `MAX_VEL_2` (rad/s).
    pub max_vel2: f64,
    /// Time step of one action (s).
    pub dt: f64,
    /// `book_or_nips == "book"`: the book's equations (default) rather than the NIPS paper's.
    pub book: bool,
    /// `AVAIL_TORQUE`: the torque (N·m) of each discrete action.
    pub torques: [f64; 3],
}

impl Default for Params {
    /// Gymnasium 1.4.0's `Acrobot-v1`: two 1 kg, 1 m links, COMs at 0.5 m, `I = 1` kg·m²,
    /// `g = 9.8`, `dt = 0.2` s, torques `(−1, 0, 1)` N·m.
    fn default() -> Self {
        Params {
            m1: 1.0,
            m2: 1.0,
            l1: 1.0,
            lc1: 0.5,
            lc2: 0.5,
            i1: 1.0,
            i2: 1.0,
            g: 9.8,
            max_vel1: 4.0 * PI,
            max_vel2: 9.0 * PI,
            dt: 0.2,
            book: true,
            torques: [-1.0, 0.0, 1.0],
        }
    }
}

/// One Gymnasium acrobot, ready to step: its [`Params`] and the constants derived from them.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Acrobot {
    p: Params,
    /// `lc1**2, l1**2, lc2**2` as Python computes them (libm `pow`).
    pub(crate) sq: [f64; 3],
}

impl Acrobot {
    /// Check the settings and derive the constants.
    ///
    /// Errors: [`Error::InvalidSetting`] for a `dt` that is not finite and > 0.
    pub fn new(p: Params) -> Result<Acrobot> {
        if !(p.dt.is_finite() && p.dt > 0.0) {
            return Err(Error::InvalidSetting {
                name: "dt",
                value: p.dt,
                rule: "time step must be finite and > 0 (s)",
            });
        }
        Ok(Acrobot {
            p,
            sq: [pow2_libm(p.lc1), pow2_libm(p.l1), pow2_libm(p.lc2)],
        })
    }

    /// The parameters.
    pub fn params(&self) -> &Params {
        &self.p
    }

    /// The torque (N·m) of discrete action `action` (0, 1 or 2), `None` for any other.
    pub fn torque(&self, action: i64) -> Option<f64> {
        usize::try_from(action)
            .ok()
            .and_then(|a| self.p.torques.get(a).copied())
    }

    /// `AcrobotEnv._dsdt`: `(θ̇1, θ̇2, θ̈1, θ̈2)` of the augmented state `(s, a)`.
    #[inline(always)]
    fn dsdt(&self, s: [f64; 4], a: f64) -> [f64; 4] {
        let p = &self.p;
        let (m1, m2, l1, lc1, lc2, i1, i2, g) = (p.m1, p.m2, p.l1, p.lc1, p.lc2, p.i1, p.i2, p.g);
        // lc1**2, l1**2, lc2**2 of constants: the same `pow` values, computed once.
        let [lc1_2, l1_2, lc2_2] = self.sq;
        let [theta1, theta2, dtheta1, dtheta2] = s;
        let d1 = m1 * lc1_2 + m2 * (l1_2 + lc2_2 + 2.0 * l1 * lc2 * theta2.cos()) + i1 + i2;
        let d2 = m2 * (lc2_2 + l1 * lc2 * theta2.cos()) + i2;
        let phi2 = m2 * lc2 * g * (theta1 + theta2 - PI / 2.0).cos();
        let phi1 = -m2 * l1 * lc2 * python_square(dtheta2) * theta2.sin()
            - 2.0 * m2 * l1 * lc2 * dtheta2 * dtheta1 * theta2.sin()
            + (m1 * lc1 + m2 * l1) * g * (theta1 - PI / 2.0).cos()
            + phi2;
        let ddtheta2 = if p.book {
            (a + d2 / d1 * phi1 - m2 * l1 * lc2 * python_square(dtheta1) * theta2.sin() - phi2)
                / (m2 * lc2_2 + i2 - python_square(d2) / d1)
        } else {
            (a + d2 / d1 * phi1 - phi2) / (m2 * lc2_2 + i2 - python_square(d2) / d1)
        };
        let ddtheta1 = -(d2 * ddtheta2 + phi1) / d1;
        [dtheta1, dtheta2, ddtheta1, ddtheta2]
    }

    /// `(θ̇1, θ̇2, θ̈1, θ̈2)` (rad/s, rad/s²) at state `s = (θ1, θ2, θ̇1, θ̇2)` under torque `a`
    /// (N·m) on joint 2: `AcrobotEnv._dsdt`, bit for bit.
    pub fn derivatives(&self, s: [f64; 4], a: f64) -> [f64; 4] {
        self.dsdt(s, a)
    }

    /// One `AcrobotEnv.step` of state `s = (θ1, θ2, θ̇1, θ̇2)` with torque `a` (N·m): RK4 over
    /// `dt`, then the angles wrapped to `[−π, π]` and the rates bounded.
    #[inline(always)]
    pub fn step(&self, s: [f64; 4], a: f64) -> [f64; 4] {
        let p = &self.p;
        // rk4(derivs, y0, [0, dt]): dt = t[1] - t[0], dt2 = dt / 2.0.
        let dt = p.dt - 0.0;
        let dt2 = dt / 2.0;
        let add = |y: [f64; 4], h: f64, k: [f64; 4]| {
            [
                y[0] + h * k[0],
                y[1] + h * k[1],
                y[2] + h * k[2],
                y[3] + h * k[3],
            ]
        };
        let k1 = self.dsdt(s, a);
        let k2 = self.dsdt(add(s, dt2, k1), a);
        let k3 = self.dsdt(add(s, dt2, k2), a);
        let k4 = self.dsdt(add(s, dt, k3), a);
        let h = dt / 6.0;
        let mut ns = [0.0; 4];
        for j in 0..4 {
            ns[j] = s[j] + h * (k1[j] + 2.0 * k2[j] + 2.0 * k3[j] + k4[j]);
        }
        ns[0] = wrap(ns[0], -PI, PI);
        ns[1] = wrap(ns[1], -PI, PI);
        ns[2] = bound(ns[2], -p.max_vel1, p.max_vel1);
        ns[3] = bound(ns[3], -p.max_vel2, p.max_vel2);
        ns
    }

    /// One step of every row of `rows` that is not skipped, exactly ([`Acrobot::step`]) or in
    /// the vectorised arithmetic ([`crate::batch::acrobot_v1_rows`]). Each stepped row gets its
    /// new state, observation, reward (−1, or 0 when terminated), `terminated`,
    /// `steps += 1` and `truncated = steps ≥ max_steps`.
    ///
    /// Errors (nothing is stepped): arrays of mismatched lengths, an action outside 0..3 in a
    /// row that is not skipped (see [`Rows::check`]).
    pub fn step_rows(&self, rows: Rows<'_>, max_steps: i64, arithmetic: Arithmetic) -> Result<()> {
        rows.check()?;
        match arithmetic {
            Arithmetic::Exact => self.exact_rows(rows, max_steps),
            Arithmetic::Fast(simd) => crate::batch::acrobot_v1_rows(self, rows, max_steps, simd),
        }
        Ok(())
    }

    /// [`Acrobot::step_rows`] in exact arithmetic, on checked rows.
    fn exact_rows(&self, mut r: Rows<'_>, max_steps: i64) {
        for i in 0..r.action.len() {
            if r.skip[i] {
                continue;
            }
            let s = [
                r.state[4 * i],
                r.state[4 * i + 1],
                r.state[4 * i + 2],
                r.state[4 * i + 3],
            ];
            // The action was checked to lie in 0..3.
            let ns = self.step(s, self.p.torques[r.action[i].clamp(0, 2) as usize]);
            r.finish(i, ns, observe(ns), max_steps);
        }
    }
}

/// How [`Acrobot::step_rows`] computes.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Arithmetic {
    /// Gymnasium's results, bit for bit.
    Exact,
    /// The vectorised kernel with at most these vector instructions: the same equations in
    /// a cheaper order (within a few ulps per step; trajectories part after chaos grows the
    /// difference).
    Fast(Simd),
}

/// libm's `pow(x, 2.0)`, what Python's `x**2` calls. The exponent goes through `black_box`
/// so that the compiler does not turn the call into `x * x`.
#[inline(never)]
fn pow2_libm(x: f64) -> f64 {
    x.powf(std::hint::black_box(2.0))
}

/// Python's `x**2` (= libm's `pow(x, 2.0)`), bit for bit, mostly without calling `pow`.
///
/// glibc's `pow` is accurate to 0.52 ulp, so it returns the correctly rounded `hi = x·x`
/// unless the exact square lies within 0.02 ulp of a rounding midpoint. The exact rounding
/// error `lo = x² − hi` (Dekker's product, no FMA needed) tells how far it lies: with
/// `|lo| < 0.45 ulp(hi)` the answer is `hi`; otherwise (about one call in ten), near powers of
/// two, and for tiny or huge `x`, `pow` itself is called.
#[inline(always)]
pub fn python_square(x: f64) -> f64 {
    let hi = x * x;
    let bits = hi.to_bits();
    let a = x.abs();
    if (1e-140..1e140).contains(&a) && bits & 0x000f_ffff_ffff_ffff != 0 {
        const SPLIT: f64 = 134_217_729.0; // 2^27 + 1
        let c = SPLIT * x;
        let xh = c - (c - x);
        let xl = x - xh;
        let lo = ((xh * xh - hi) + 2.0 * xh * xl) + xl * xl;
        // ulp(hi) = 2^(e − 52), from hi's exponent bits.
        let ulp = f64::from_bits(bits & 0x7ff0_0000_0000_0000) * f64::EPSILON;
        if lo.abs() < 0.45 * ulp {
            return hi;
        }
    }
    pow2_libm(x)
}

/// Gymnasium's `wrap(x, m, M)`: add or subtract `M − m` until `m ≤ x ≤ M`.
///
/// Where Gymnasium's loop would never end (`x` infinite) or take more than ~10⁴ rounds
/// (`|x| > 10⁴ (M − m)`, only after a diverged state), the answer is `x` itself, or the
/// remainder computed in one step.
#[inline(always)]
pub fn wrap(mut x: f64, m: f64, big_m: f64) -> f64 {
    let diff = big_m - m;
    if !x.is_finite() {
        return x;
    }
    if x.abs() > 1e4 * diff {
        x = m + (x - m).rem_euclid(diff);
    }
    while x > big_m {
        x -= diff;
    }
    while x < m {
        x += diff;
    }
    x
}

/// Gymnasium's `bound(x, m, M)`: Python's `min(max(x, m), M)` (NaN passes through).
#[inline(always)]
pub fn bound(x: f64, m: f64, big_m: f64) -> f64 {
    let v = if m > x { m } else { x };
    if big_m < v {
        big_m
    } else {
        v
    }
}

/// `AcrobotEnv._get_ob` (float64 state): `(cos θ1, sin θ1, cos θ2, sin θ2, θ̇1, θ̇2)` as float32,
/// and `_terminal`: `−cos θ1 − cos(θ2 + θ1) > 1` (the tip above the target height).
#[inline(always)]
pub fn observe(s: [f64; 4]) -> ([f32; 6], bool) {
    let c1 = s[0].cos();
    let ob = [
        c1 as f32,
        s[0].sin() as f32,
        s[1].cos() as f32,
        s[1].sin() as f32,
        s[2] as f32,
        s[3] as f32,
    ];
    (ob, -c1 - (s[1] + s[0]).cos() > 1.0)
}

/// The arrays of `N` envs stepped together (row-major, C order), as a vector env holds them.
#[derive(Debug)]
pub struct Rows<'a> {
    /// Each env's state `(θ1, θ2, θ̇1, θ̇2)` (rad, rad/s), `N × 4`, updated in place.
    pub state: &'a mut [f64],
    /// Each env's discrete action (0, 1 or 2; anything in a skipped row), `N`.
    pub action: &'a [i64],
    /// Rows left alone (the caller resets them), `N`.
    pub skip: &'a [bool],
    /// Observations out, `N × 6`.
    pub obs: &'a mut [f32],
    /// Rewards out, `N`.
    pub reward: &'a mut [f64],
    /// Terminated out, `N`.
    pub terminated: &'a mut [bool],
    /// Truncated out, `N`.
    pub truncated: &'a mut [bool],
    /// Steps of each episode so far, `N`, incremented.
    pub steps: &'a mut [i64],
}

impl Rows<'_> {
    /// The number of envs.
    pub fn len(&self) -> usize {
        self.action.len()
    }

    /// Whether there are none.
    pub fn is_empty(&self) -> bool {
        self.action.is_empty()
    }

    /// Check the lengths (`N × 4` states, `N × 6` observations, `N` of everything else) and
    /// that each row not skipped has an action in 0..3.
    ///
    /// Errors: [`Error::InvalidSetting`] named `"rows"` (value: the first mismatched length)
    /// or `"action"` (value: the first bad action).
    pub fn check(&self) -> Result<()> {
        let n = self.len();
        let lens = [
            self.skip.len(),
            self.reward.len(),
            self.terminated.len(),
            self.truncated.len(),
            self.steps.len(),
        ];
        let bad_len = [self.state.len() != 4 * n, self.obs.len() != 6 * n]
            .into_iter()
            .chain(lens.iter().map(|&l| l != n))
            .any(|b| b);
        if bad_len {
            return Err(Error::InvalidSetting {
                name: "rows",
                value: n as f64,
                rule: "arrays must have matching N (state N×4, obs N×6, the others N)",
            });
        }
        match self
            .action
            .iter()
            .zip(self.skip)
            .find(|(a, s)| !**s && !(0..3).contains(*a))
        {
            Some((a, _)) => Err(Error::InvalidSetting {
                name: "action",
                value: *a as f64,
                rule: "must be 0, 1 or 2",
            }),
            None => Ok(()),
        }
    }

    /// Write row `i`'s outcome: new state `ns`, observation and termination `(ob, term)`.
    #[inline(always)]
    pub(crate) fn finish(
        &mut self,
        i: usize,
        ns: [f64; 4],
        (ob, term): ([f32; 6], bool),
        max: i64,
    ) {
        self.state[4 * i..4 * i + 4].copy_from_slice(&ns);
        self.obs[6 * i..6 * i + 6].copy_from_slice(&ob);
        self.reward[i] = if term { 0.0 } else { -1.0 };
        self.terminated[i] = term;
        self.steps[i] += 1;
        self.truncated[i] = self.steps[i] >= max;
    }
}
