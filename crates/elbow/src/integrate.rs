//! Time integrators for the arm under applied joint torques `τ(t, x)`, behind one interface.
//!
//! | method | order | evaluations/step | energy over long runs | use it for |
//! |---|---|---|---|---|
//! | [`Integrator::Euler`] | 1 | 1 | grows steadily (unstable for undamped motion) | teaching; never for results |
//! | [`Integrator::SemiImplicitEuler`] | 1 | 1 (+ a 2×2 Newton solve) | bounded oscillation, no secular drift (symplectic) | games, RL, long cheap runs |
//! | [`Integrator::Rk4`] | 4 | 4 | tiny drift, `O(dt⁴)` per unit time | fixed-rate control loops, default |
//! | [`Integrator::DormandPrince45`] | 5(4) | 6 (FSAL) | set by `rtol`/`atol` | accuracy on demand, stiff-ish contact |
//!
//! Each is called through [`Integrator::advance`], which moves the state from `t` to
//! `t + dt`: one step for the fixed-step methods, as many adaptive sub-steps as the
//! tolerance needs for Dormand–Prince.
//!
//! **Why the semi-implicit Euler works on momenta.** The textbook velocity form
//! (`q̇ ← q̇ + dt q̈; q ← q + dt q̇`) is symplectic only when the mass matrix is constant.
//! Here `M` depends on `q2`, and that form was measured to lose energy steadily: the default
//! arm released from rest at `q = (0, 1.2)` with `dt = 1e-3` loses up to 1.85 J in the first
//! 10 s and about 12 J by 100 s (`validation/integrators.py energy velocity 0 1.2`, shown in
//! `docs/derivation.md` §10). So the step is the symplectic Euler method of the Hamiltonian
//! `H = ½ pᵀ M⁻¹ p + V`, with `p = M q̇`, implicit in the momenta and explicit in the
//! positions:
//!
//! ```text
//! p⁺ = p + dt (τ − B v − τ_g(q) + ∂T/∂q(q, v)),   v = M(q)⁻¹ p⁺   (implicit in v: Newton, 2×2)
//! q⁺ = q + dt v,                                   q̇⁺ = M(q⁺)⁻¹ p⁺
//! ```
//! with `∂T/∂q = [0, −m2 l1 lc2 sin q2 (v1² + v1 v2)]`: by the Legendre identity
//! `∂H/∂q|_p = −∂T/∂q|_q̇ + ∂V/∂q`, and `∂H/∂q` is taken at `(q, p⁺)`, i.e. at `q̇ = v`. On the
//! same swing its energy error stays within ±0.25 J over 100 s. Applied torques are sampled
//! at the start of the step.
//!
//! **Stiff Coulomb friction.** The smoothed Coulomb torque `c (2/π) atan(q̇ / v)`
//! ([`Arm::with_coulomb`]) has the slope `(2/π) c / v` at rest, a large viscous friction
//! (DFKI's `cf atan(100 q̇)` has slope `100 cf`). Near rest the rates then decay at the
//! eigenvalues `λ` of `M(q)⁻¹ diag(b + (2/π) c / v)`, and an explicit method is stable
//! only while `λ_max dt` stays inside its stability region: `λ_max dt ≤ 2` for
//! [`Integrator::Euler`], `≤ 2.78` for [`Integrator::Rk4`]. Beyond that the rates do not
//! settle at rest but chatter at about `v` around it, feeding energy into the arm (a spurious
//! limit cycle, not a blow-up: the slope falls away from rest). [`Integrator::SemiImplicitEuler`]
//! takes the friction at the new rate (implicitly, by a safeguarded Newton solve), so it is
//! stable at any step; [`Integrator::DormandPrince45`] stays stable by shortening its steps,
//! at a cost. `λ` depends on the pose through `M(q)`. For DFKI's hardware acrobot
//! (`c = 0.25, 0.19` N·m, `v = 0.01` rad/s, rotors with `n = 6, −6`) `λ_max ≈ 1130 /s` at the
//! hanging pose: RK4 is stable up to `dt ≈ 2.4` ms (the leaderboard's 2 ms is inside),
//! explicit Euler up to 1.7 ms (`tests/friction.rs` checks both sides of each bound).

use crate::arm::Arm;
use crate::dynamics::{forward_dynamics_unchecked, friction, friction_slope, gravity, mass_matrix};
use crate::error::{Error, Result};
use crate::linalg::{Mat2, Vec2};
use crate::statespace::State;

/// Relative and absolute tolerances of the adaptive integrator.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Tolerances {
    /// Relative tolerance (> 0).
    pub rtol: f64,
    /// Absolute tolerance (> 0), in the units of each state component.
    pub atol: f64,
}

impl Tolerances {
    /// The smallest relative tolerance accepted, `1e-13` (about 450 ε): a tighter one is
    /// below the rounding error of the step itself (SciPy's `solve_ivp` likewise raises
    /// `rtol` to `100 ε`).
    pub const MIN_RTOL: f64 = 1e-13;
}

/// A time-stepping method. See the module table for the trade-offs.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Integrator {
    /// Explicit Euler: `x ← x + dt f(x)`.
    Euler,
    /// Semi-implicit (symplectic) Euler in momentum form: with `p = M(q) q̇`, the new rate
    /// `v` solves `M(q) v = p + dt (τ − F(v) − τ_g(q) + ∂T/∂q(q, v))` (a 2×2 Newton solve),
    /// then `q ← q + dt v` ([`semi_implicit_euler`]).
    SemiImplicitEuler,
    /// Classic fourth-order Runge–Kutta.
    Rk4,
    /// Adaptive Dormand–Prince 5(4) with error control per [`Tolerances`].
    DormandPrince45(Tolerances),
}

impl Integrator {
    /// Dormand–Prince 5(4) with validated tolerances.
    ///
    /// Errors: [`Error::InvalidSetting`] unless `rtol` and `atol` are finite and > 0, and
    /// `rtol ≥` [`Tolerances::MIN_RTOL`]: below it rounding error alone exceeds the
    /// tolerance, so no step size could meet it (the integrator would stall at the first step).
    pub fn dormand_prince(rtol: f64, atol: f64) -> Result<Integrator> {
        for (name, v) in [("rtol", rtol), ("atol", atol)] {
            if !(v > 0.0 && v.is_finite()) {
                return Err(Error::InvalidSetting {
                    name,
                    value: v,
                    rule: "tolerances must be finite and > 0",
                });
            }
        }
        if rtol < Tolerances::MIN_RTOL {
            return Err(Error::InvalidSetting {
                name: "rtol",
                value: rtol,
                rule: "cannot be met in double precision: use rtol >= 1e-13",
            });
        }
        Ok(Integrator::DormandPrince45(Tolerances { rtol, atol }))
    }

    /// By name: `"euler"`, `"semi_implicit_euler"`, `"rk4"`, `"dopri45"` (rtol 1e-8, atol 1e-10).
    pub fn from_name(name: &str) -> Option<Integrator> {
        match name {
            "euler" => Some(Integrator::Euler),
            "semi_implicit_euler" => Some(Integrator::SemiImplicitEuler),
            "rk4" => Some(Integrator::Rk4),
            "dopri45" => Some(Integrator::DormandPrince45(Tolerances {
                rtol: 1e-8,
                atol: 1e-10,
            })),
            _ => None,
        }
    }

    /// The name [`Integrator::from_name`] accepts.
    pub fn name(&self) -> &'static str {
        match self {
            Integrator::Euler => "euler",
            Integrator::SemiImplicitEuler => "semi_implicit_euler",
            Integrator::Rk4 => "rk4",
            Integrator::DormandPrince45(_) => "dopri45",
        }
    }

    /// Advance the arm's state `x` from time `t` to `t + dt` (s) under the applied joint
    /// torques `torque(t, x)` (N·m: motors plus any contact forces mapped through `Jᵀ`).
    ///
    /// `torque` may fail (a controller at a singular pose, a user's callback that raised):
    /// its error is returned unchanged, with the step abandoned and `x` untouched.
    /// `step_hint` carries the adaptive method's step size between calls (start it at
    /// `dt`, or 0 to let the integrator choose); fixed-step methods ignore it.
    ///
    /// Errors: [`Error::InvalidSetting`] for `dt ≤ 0` or non-finite;
    /// [`Error::StepSizeUnderflow`] when the adaptive step collapses; whatever `torque`
    /// returned.
    pub fn advance<F>(
        &self,
        arm: &Arm,
        mut torque: F,
        t: f64,
        x: &State,
        dt: f64,
        step_hint: &mut f64,
    ) -> Result<State>
    where
        F: FnMut(f64, &State) -> Result<Vec2>,
    {
        check_dt(dt)?;
        if let Integrator::SemiImplicitEuler = self {
            return Ok(semi_implicit_euler(arm, torque(t, x)?, x, dt));
        }
        let mut f = |t: f64, y: &X4| -> Result<X4> {
            let s = State::from_array(*y);
            let a = forward_dynamics_unchecked(arm, s.q, s.qd, torque(t, &s)?);
            Ok([y[2], y[3], a[0], a[1]])
        };
        Ok(State::from_array(self.step_n(
            &mut f,
            t,
            &x.to_array(),
            dt,
            step_hint,
        )?))
    }

    /// [`Integrator::advance`] that also integrates the work done on the arm over the step,
    /// with the step's own quadrature (the work rates are integrated as three more states of
    /// the ODE, by the same stages and weights):
    ///
    /// ```text
    /// W_motor = ∫ τ_motor · q̇ dt     W_external = ∫ τ_external · q̇ dt     W_friction = −∫ q̇ · F(q̇) dt
    /// ```
    /// so that `E(t + dt) − E(t) = W_motor + W_external + W_friction` up to the method's own
    /// error (`E = T + V`). `torques(t, x)` gives the motor and external joint torques apart.
    ///
    /// Errors: as [`Integrator::advance`].
    pub fn advance_accounted<F>(
        &self,
        arm: &Arm,
        mut torques: F,
        t: f64,
        x: &State,
        dt: f64,
        step_hint: &mut f64,
    ) -> Result<(State, Work)>
    where
        F: FnMut(f64, &State) -> Result<Torques>,
    {
        check_dt(dt)?;
        if let Integrator::SemiImplicitEuler = self {
            let tq = torques(t, x)?;
            let tau = [tq.motor[0] + tq.external[0], tq.motor[1] + tq.external[1]];
            let x1 = semi_implicit_euler(arm, tau, x, dt);
            // The step moves the joints by dt·v with the implicit velocity v = Δq / dt.
            let v = [(x1.q[0] - x.q[0]) / dt, (x1.q[1] - x.q[1]) / dt];
            let work = Work {
                actuator: dt * (tq.motor[0] * v[0] + tq.motor[1] * v[1]),
                external: dt * (tq.external[0] * v[0] + tq.external[1] * v[1]),
                friction: -dt * friction_power(arm, v),
            };
            return Ok((x1, work));
        }
        let mut f = |t: f64, y: &[f64; 7]| -> Result<[f64; 7]> {
            let s = State::new([y[0], y[1]], [y[2], y[3]]);
            let tq = torques(t, &s)?;
            let tau = [tq.motor[0] + tq.external[0], tq.motor[1] + tq.external[1]];
            let a = forward_dynamics_unchecked(arm, s.q, s.qd, tau);
            let qd = s.qd;
            Ok([
                qd[0],
                qd[1],
                a[0],
                a[1],
                tq.motor[0] * qd[0] + tq.motor[1] * qd[1],
                tq.external[0] * qd[0] + tq.external[1] * qd[1],
                -friction_power(arm, qd),
            ])
        };
        let y0 = [x.q[0], x.q[1], x.qd[0], x.qd[1], 0.0, 0.0, 0.0];
        let y = self.step_n(&mut f, t, &y0, dt, step_hint)?;
        Ok((
            State::new([y[0], y[1]], [y[2], y[3]]),
            Work {
                actuator: y[4],
                external: y[5],
                friction: y[6],
            },
        ))
    }

    /// One step of `ẏ = f(t, y)` for the explicit methods; the first four components are the
    /// arm's state (the adaptive method controls its error on those only).
    #[inline]
    fn step_n<const N: usize, F: FnMut(f64, &[f64; N]) -> Result<[f64; N]>>(
        &self,
        f: &mut F,
        t: f64,
        y: &[f64; N],
        dt: f64,
        step_hint: &mut f64,
    ) -> Result<[f64; N]> {
        match self {
            Integrator::Euler => try_euler(f, t, y, dt),
            Integrator::Rk4 => try_rk4(f, t, y, dt),
            Integrator::DormandPrince45(tol) => dopri45(f, t, y, dt, *tol, step_hint),
            // Handled by the callers (it is not a Runge–Kutta method on y).
            Integrator::SemiImplicitEuler => try_euler(f, t, y, dt),
        }
    }
}

/// Joint torques during a step, by source (N·m), for [`Integrator::advance_accounted`].
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Torques {
    /// The motors' torques (after saturation).
    pub motor: Vec2,
    /// Torques of external forces on the tip, `Jᵀ F_on_tip` (contact, pushes).
    pub external: Vec2,
}

/// Work done on the arm (J), by source.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Work {
    /// By the motors: `∫ τ_motor · q̇ dt`.
    pub actuator: f64,
    /// By external forces on the tip (walls, pushes): `∫ (Jᵀ F) · q̇ dt`.
    pub external: f64,
    /// By joint friction, viscous and Coulomb: `−∫ q̇ · F(q̇) dt` (≤ 0).
    pub friction: f64,
}

impl Work {
    /// The sum of the three terms (J).
    pub fn total(&self) -> f64 {
        self.actuator + self.external + self.friction
    }
}

impl std::ops::AddAssign for Work {
    fn add_assign(&mut self, o: Work) {
        self.actuator += o.actuator;
        self.external += o.external;
        self.friction += o.friction;
    }
}

/// The power the joint friction takes out, `q̇ · F(q̇) ≥ 0` (W).
#[inline]
fn friction_power(arm: &Arm, qd: Vec2) -> f64 {
    let f = friction(arm, qd);
    qd[0] * f[0] + qd[1] * f[1]
}

fn check_dt(dt: f64) -> Result<()> {
    if dt > 0.0 && dt.is_finite() {
        Ok(())
    } else {
        Err(Error::InvalidSetting {
            name: "dt",
            value: dt,
            rule: "time step must be finite and > 0 (s)",
        })
    }
}

type X4 = [f64; 4];

/// `[q̇, q̈]` of an acceleration closure, as a first-order system on `[q, q̇]`.
#[inline]
fn deriv<E, F: FnMut(f64, &State) -> std::result::Result<Vec2, E>>(
    f: &mut F,
    t: f64,
    x: &X4,
) -> std::result::Result<X4, E> {
    let a = f(t, &State::from_array(*x))?;
    Ok([x[2], x[3], a[0], a[1]])
}

/// `x + h k` (the stages' states; also the step derivatives' stages, in this order).
#[inline]
pub(crate) fn axpy<const N: usize>(x: &[f64; N], h: f64, k: &[f64; N]) -> [f64; N] {
    let mut out = *x;
    for i in 0..N {
        out[i] += h * k[i];
    }
    out
}

/// An infallible closure as a fallible one, and its result back: the error type
/// `Infallible` has no values, so this costs nothing.
#[inline]
fn never_fails<T>(r: std::result::Result<T, std::convert::Infallible>) -> T {
    match r {
        Ok(v) => v,
        Err(never) => match never {},
    }
}

/// One explicit Euler step of `q̈ = accel(t, x)`.
#[inline]
pub fn euler<F: FnMut(f64, &State) -> Vec2>(f: &mut F, t: f64, x: &State, dt: f64) -> State {
    let mut g = |t, y: &X4| deriv(&mut |t, s: &State| Ok(f(t, s)), t, y);
    State::from_array(never_fails(try_euler(&mut g, t, &x.to_array(), dt)))
}

#[inline]
fn try_euler<E, const N: usize, F: FnMut(f64, &[f64; N]) -> std::result::Result<[f64; N], E>>(
    f: &mut F,
    t: f64,
    y: &[f64; N],
    dt: f64,
) -> std::result::Result<[f64; N], E> {
    Ok(axpy(y, dt, &f(t, y)?))
}

/// One symplectic Euler step in momentum form (see the module documentation) under the
/// applied torques `tau` (N·m), held over the step. The friction `F(v)` is taken at the new
/// rate, which keeps the step stable under stiff Coulomb friction.
pub fn semi_implicit_euler(arm: &Arm, tau: Vec2, x: &State, dt: f64) -> State {
    let m = mass_matrix(arm, x.q);
    let p = m.mul_vec(x.qd);
    let g = gravity(arm, x.q);
    let hb = -arm.k.b * x.q[1].sin(); // ∂T/∂q2 = hb (v1² + v1 v2)
    let v = solve_momentum_step(arm, tau, &m, p, g, hb, x.qd, dt);
    let f = friction(arm, v);
    let dtq2 = hb * (v[0] * v[0] + v[0] * v[1]);
    let p1 = [
        p[0] + dt * (tau[0] - f[0] - g[0]),
        p[1] + dt * (tau[1] - f[1] - g[1] + dtq2),
    ];
    let q1 = [x.q[0] + dt * v[0], x.q[1] + dt * v[1]];
    let qd1 = mass_matrix(arm, q1).solve(p1).unwrap_or(v);
    State { q: q1, qd: qd1 }
}

/// The rate `v` of [`semi_implicit_euler`]: the root of
/// `R(v) = M v − p − dt (τ − F(v) − τ_g + ∂T/∂q(v))` by Newton from `v = q̇`. With Coulomb
/// friction `R` is steep near `v = 0` and bends away from it, where a full Newton step can
/// overshoot; each step is then halved until `|R|` falls (`R` is monotone in `v` for the
/// steps in use, so this converges).
#[allow(clippy::too_many_arguments)]
fn solve_momentum_step(
    arm: &Arm,
    tau: Vec2,
    m: &Mat2,
    p: Vec2,
    g: Vec2,
    hb: f64,
    start: Vec2,
    dt: f64,
) -> Vec2 {
    let residual = |v: Vec2| {
        let f = friction(arm, v);
        let dtq2 = hb * (v[0] * v[0] + v[0] * v[1]);
        let mv = m.mul_vec(v);
        [
            mv[0] - p[0] - dt * (tau[0] - f[0] - g[0]),
            mv[1] - p[1] - dt * (tau[1] - f[1] - g[1] + dtq2),
        ]
    };
    let size = |r: Vec2| r[0].abs() + r[1].abs();
    let safeguarded = arm.has_coulomb();
    let mut v = start;
    let mut r = residual(v);
    // Until the step is below rounding: a cap of 8 for arms without Coulomb friction let
    // some steps (large rates times dt on a light link) end unconverged, a smooth but wrong
    // rate that the step's exact derivatives (at the root) disagreed with.
    for _ in 0..60 {
        let fs = friction_slope(arm, v);
        let jac = Mat2([
            [m.0[0][0] + dt * fs[0], m.0[0][1]],
            [
                m.0[1][0] - dt * hb * (2.0 * v[0] + v[1]),
                m.0[1][1] + dt * fs[1] - dt * hb * v[0],
            ],
        ]);
        let Some(mut dv) = jac.solve(r) else { break };
        let mut next = [v[0] - dv[0], v[1] - dv[1]];
        if safeguarded {
            let mut r_next = residual(next);
            let mut halvings = 0;
            while size(r_next) > size(r) && halvings < 40 {
                dv = [0.5 * dv[0], 0.5 * dv[1]];
                next = [v[0] - dv[0], v[1] - dv[1]];
                r_next = residual(next);
                halvings += 1;
            }
            r = r_next;
        }
        v = next;
        if dv[0].abs() + dv[1].abs() <= 1e-15 * (1.0 + v[0].abs() + v[1].abs()) {
            break;
        }
        // Without the safeguard the residual is needed only by the next iteration.
        if !safeguarded {
            r = residual(v);
        }
    }
    v
}

/// One classic RK4 step of `q̈ = accel(t, x)`.
#[inline]
pub fn rk4<F: FnMut(f64, &State) -> Vec2>(f: &mut F, t: f64, x: &State, dt: f64) -> State {
    let mut g = |t, y: &X4| deriv(&mut |t, s: &State| Ok(f(t, s)), t, y);
    State::from_array(never_fails(try_rk4(&mut g, t, &x.to_array(), dt)))
}

#[inline]
fn try_rk4<E, const N: usize, F: FnMut(f64, &[f64; N]) -> std::result::Result<[f64; N], E>>(
    f: &mut F,
    t: f64,
    y: &[f64; N],
    dt: f64,
) -> std::result::Result<[f64; N], E> {
    let h2 = 0.5 * dt;
    let k1 = f(t, y)?;
    let k2 = f(t + h2, &axpy(y, h2, &k1))?;
    let k3 = f(t + h2, &axpy(y, h2, &k2))?;
    let k4 = f(t + dt, &axpy(y, dt, &k3))?;
    let mut out = *y;
    for i in 0..N {
        out[i] += dt / 6.0 * (k1[i] + 2.0 * (k2[i] + k3[i]) + k4[i]);
    }
    Ok(out)
}

// Dormand–Prince 5(4) tableau (Dormand & Prince 1980; Hairer, Nørsett & Wanner, Table 5.2).
const C: [f64; 7] = [0.0, 0.2, 0.3, 0.8, 8.0 / 9.0, 1.0, 1.0];
const A: [[f64; 6]; 7] = [
    [0.0; 6],
    [0.2, 0.0, 0.0, 0.0, 0.0, 0.0],
    [3.0 / 40.0, 9.0 / 40.0, 0.0, 0.0, 0.0, 0.0],
    [44.0 / 45.0, -56.0 / 15.0, 32.0 / 9.0, 0.0, 0.0, 0.0],
    [
        19372.0 / 6561.0,
        -25360.0 / 2187.0,
        64448.0 / 6561.0,
        -212.0 / 729.0,
        0.0,
        0.0,
    ],
    [
        9017.0 / 3168.0,
        -355.0 / 33.0,
        46732.0 / 5247.0,
        49.0 / 176.0,
        -5103.0 / 18656.0,
        0.0,
    ],
    [
        35.0 / 384.0,
        0.0,
        500.0 / 1113.0,
        125.0 / 192.0,
        -2187.0 / 6784.0,
        11.0 / 84.0,
    ],
];
/// Fifth-order weights minus fourth-order weights: the embedded error estimate.
const E: [f64; 7] = [
    71.0 / 57600.0,
    0.0,
    -71.0 / 16695.0,
    71.0 / 1920.0,
    -17253.0 / 339200.0,
    22.0 / 525.0,
    -1.0 / 40.0,
];

fn dopri45<const N: usize, F: FnMut(f64, &[f64; N]) -> Result<[f64; N]>>(
    f: &mut F,
    t0: f64,
    y0: &[f64; N],
    dt: f64,
    tol: Tolerances,
    hint: &mut f64,
) -> Result<[f64; N]> {
    let t_end = t0 + dt;
    let mut t = t0;
    let mut y = *y0;
    // Proposed step size, carried across calls through `hint`.
    let mut h = if *hint > 0.0 && hint.is_finite() {
        *hint
    } else {
        dt
    };
    let mut k = [[0.0; N]; 7];
    k[0] = f(t, &y)?;
    let mut rejected_in_row = 0u32;
    // A bound on the work of one call: far more sub-steps than any sane tolerance needs.
    let mut budget = 1_000_000u32;
    while t < t_end {
        budget = budget.saturating_sub(1);
        if budget == 0 {
            return Err(Error::StepSizeUnderflow { time: t, step: h });
        }
        let last = h >= t_end - t;
        let h_step = if last { t_end - t } else { h };
        let ys = dopri_stages(f, t, &y, h_step, &mut k)?;
        let err = dopri_error(&k, &y, &ys, h_step, tol);
        if err.is_finite() && err <= 1.0 {
            let t_next = if last { t_end } else { t + h_step };
            if t_next == t {
                // The step is below the resolution of t: no progress is possible.
                return Err(Error::StepSizeUnderflow {
                    time: t,
                    step: h_step,
                });
            }
            t = t_next;
            y = ys;
            k[0] = k[6];
            rejected_in_row = 0;
            let factor = if err == 0.0 {
                5.0
            } else {
                (0.9 * err.powf(-0.2)).clamp(0.2, 5.0)
            };
            // A last step cut short to land on t_end says little about the step size.
            h = if last {
                h.max(h_step * factor)
            } else {
                h_step * factor
            };
        } else {
            rejected_in_row += 1;
            h = if err.is_finite() {
                h_step * (0.9 * err.powf(-0.2)).clamp(0.1, 1.0)
            } else {
                h_step * 0.1
            };
            let floor = 16.0 * f64::EPSILON * t.abs().max(dt);
            if h < floor || rejected_in_row > 60 {
                return Err(Error::StepSizeUnderflow { time: t, step: h });
            }
        }
    }
    *hint = h;
    Ok(y)
}

/// Stages 2 to 7 of one Dormand–Prince step of length `h` from `(t, y)`, `k[0] = f(t, y)`
/// given: fills `k[1..7]` and returns the fifth-order solution (at which stage 7 is
/// evaluated: first same as last).
#[inline]
fn dopri_stages<const N: usize, F: FnMut(f64, &[f64; N]) -> Result<[f64; N]>>(
    f: &mut F,
    t: f64,
    y: &[f64; N],
    h: f64,
    k: &mut [[f64; N]; 7],
) -> Result<[f64; N]> {
    let mut ys = *y;
    for s in 1..7 {
        ys = *y;
        for (j, kj) in k.iter().enumerate().take(s) {
            let a = A[s][j];
            if a != 0.0 {
                for i in 0..N {
                    ys[i] += h * a * kj[i];
                }
            }
        }
        k[s] = f(t + C[s] * h, &ys)?;
    }
    Ok(ys)
}

/// The embedded error estimate of a step of length `h` from `y` to `ys`, in units of the
/// tolerance: `√(Σ_i (h Σ_j E_j k_j,i / sc_i)² / 4)` with `sc_i = atol + rtol max(|y_i|, |ys_i|)`.
/// The error is controlled on the arm's state (the first four components) only.
#[inline]
fn dopri_error<const N: usize>(
    k: &[[f64; N]; 7],
    y: &[f64; N],
    ys: &[f64; N],
    h: f64,
    tol: Tolerances,
) -> f64 {
    let mut err = 0.0;
    for i in 0..4 {
        let e: f64 = k.iter().zip(E).map(|(kj, ej)| ej * kj[i]).sum();
        let sc = tol.atol + tol.rtol * y[i].abs().max(ys[i].abs());
        let r = h * e / sc;
        err += r * r;
    }
    (err / 4.0).sqrt()
}
