//! Contact: the force the tip exerts on the obstacles, and the location of contact events
//! (touch-down, lift-off) within a step, where the force law changes mode.

use super::Simulation;
use crate::arm::Arm;
use crate::environment::Environment;
use crate::error::Result;
use crate::integrate::Work;
use crate::kinematics::{jacobian, tip_position};
use crate::linalg::{Mat2, Vec2};
use crate::statespace::State;

/// Tip position and velocity, total contact force (tip on obstacles) and the Jacobian they
/// came from. `modes[i]`: obstacle `i`'s contact mode: `Some(true)` touching and
/// `Some(false)` apart, switched only at located events (see [`Environment::gap`]); `None`
/// for an obstacle without a gap, whose force follows the geometry alone.
#[inline]
pub(super) fn measure(
    arm: &Arm,
    envs: &[Box<dyn Environment + '_>],
    modes: &[Option<bool>],
    x: &State,
) -> (Vec2, Vec2, Vec2, Mat2) {
    let j = jacobian(arm, x.q);
    let p = tip_position(arm, x.q);
    let v = j.mul_vec(x.qd);
    let mut f = [0.0, 0.0];
    for (e, mode) in envs.iter().zip(modes) {
        let fe = match mode {
            Some(true) => e.engaged_force(p, v),
            Some(false) => continue,
            None => e.contact_force(p, v),
        };
        f = [f[0] + fe[0], f[1] + fe[1]];
    }
    (p, v, f, j)
}

/// The contact force (tip on obstacles) and the joint torques of the external forces,
/// `Jᵀ (F_push − F)`; zero without obstacles or a push, at no cost.
#[inline]
pub(super) fn external(
    arm: &Arm,
    envs: &[Box<dyn Environment + '_>],
    engaged: &[Option<bool>],
    push: Vec2,
    x: &State,
) -> (Vec2, Vec2) {
    if envs.is_empty() && push == [0.0, 0.0] {
        return ([0.0, 0.0], [0.0, 0.0]);
    }
    let (_, _, f, j) = measure(arm, envs, engaged, x);
    (f, j.tr_mul_vec([push[0] - f[0], push[1] - f[1]]))
}

/// Obstacle `i`'s mode changes over a step ending at `x`: not in contact and now touching,
/// or in contact and now apart.
#[inline]
fn switches(env: &dyn Environment, mode: Option<bool>, tip: Vec2) -> bool {
    match (mode, env.gap(tip)) {
        (Some(true), Some(g)) => g > 0.0,
        (Some(false), Some(g)) => g <= 0.0,
        _ => false,
    }
}

/// The most contact events located within one step; past it the rest of the step is taken
/// whole (a chattering contact).
const MAX_EVENTS_PER_STEP: usize = 8;

impl Simulation<'_> {
    /// Step from `t` to `t_next`, split at every located contact event (touch-down or
    /// lift-off of an obstacle with a [`Environment::gap`]): the step of length `h*` that
    /// ends on the surface is found by the Illinois variant of regula falsi on the gap.
    pub(super) fn integrate_to(&mut self, t_next: f64) -> Result<(State, Work)> {
        let (mut t, mut x) = (self.t, self.x);
        let mut work = Work::default();
        let mut engaged = std::mem::take(&mut self.engaged);
        let mut events = 0;
        let result = loop {
            let h = t_next - t;
            let mut hint = self.hint;
            let (x1, w1) = match self.trial(t, &x, h, &engaged, &mut hint) {
                Ok(r) => r,
                Err(e) => break Err(e),
            };
            let tip1 = tip_position(&self.arm, x1.q);
            let switching = |i: usize| switches(self.environments[i].as_ref(), engaged[i], tip1);
            let event = (0..self.environments.len()).find(|&i| switching(i));
            let Some(_) = event.filter(|_| events < MAX_EVENTS_PER_STEP) else {
                self.hint = hint;
                work += w1;
                break Ok((x1, work));
            };
            // The earliest event among the obstacles that switch.
            let mut first: Option<(f64, usize)> = None;
            for i in (0..self.environments.len()).filter(|&i| switching(i)) {
                match self.locate(t, &x, h, &engaged, i) {
                    Ok(hs) => {
                        if first.is_none_or(|(best, _)| hs < best) {
                            first = Some((hs, i));
                        }
                    }
                    Err(e) => {
                        self.engaged = engaged;
                        return Err(e);
                    }
                }
            }
            let Some((hs, i)) = first else {
                self.hint = hint;
                work += w1;
                break Ok((x1, work));
            };
            if hs > 0.0 {
                let mut hint = self.hint;
                match self.trial(t, &x, hs, &engaged, &mut hint) {
                    Ok((xs, ws)) => {
                        x = xs;
                        work += ws;
                        t += hs;
                    }
                    Err(e) => break Err(e),
                }
            }
            engaged[i] = engaged[i].map(|on| !on);
            events += 1;
            if t_next - t <= 1e-12 * self.config.dt {
                break Ok((x, work));
            }
        };
        self.engaged = engaged;
        result
    }

    /// The step length in `[0, h]` at which obstacle `i`'s gap crosses zero, from `(t, x)`.
    fn locate(&self, t: f64, x: &State, h: f64, engaged: &[Option<bool>], i: usize) -> Result<f64> {
        let env = self.environments[i].as_ref();
        let gap_after = |hs: f64| -> Result<f64> {
            if hs <= 0.0 {
                return Ok(env.gap(tip_position(&self.arm, x.q)).unwrap_or(0.0));
            }
            let mut hint = self.hint;
            let (xs, _) = self.trial(t, x, hs, engaged, &mut hint)?;
            Ok(env.gap(tip_position(&self.arm, xs.q)).unwrap_or(0.0))
        };
        let (mut a, mut b) = (0.0, h);
        let (mut ga, mut gb) = (gap_after(a)?, gap_after(b)?);
        if (ga > 0.0) == (gb > 0.0) {
            // Already across at the start (rounding at an earlier event): switch now.
            return Ok(0.0);
        }
        let mut side = 0;
        for _ in 0..60 {
            if (b - a) <= 1e-10 * h || ga.abs().min(gb.abs()) < 1e-13 {
                break;
            }
            let c = (a * gb - b * ga) / (gb - ga);
            let c = if c.is_finite() && c > a && c < b {
                c
            } else {
                0.5 * (a + b)
            };
            let gc = gap_after(c)?;
            if (gc > 0.0) == (ga > 0.0) {
                (a, ga) = (c, gc);
                if side == -1 {
                    gb *= 0.5;
                }
                side = -1;
            } else {
                (b, gb) = (c, gc);
                if side == 1 {
                    ga *= 0.5;
                }
                side = 1;
            }
        }
        // End on the far side of the surface: the new mode starts where the law switched.
        Ok(b)
    }
}
