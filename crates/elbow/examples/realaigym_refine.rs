//! The RealAIGym pendubot's closed-loop score optimised directly over its plan's torques.
//!
//! ```text
//! cargo run --release -p elbow --example realaigym_refine -- RUN.csv KNOTS BUMPS TRIALS OUT.csv
//! cargo run --release -p elbow --example realaigym_refine -- RUN.csv KNOTS BUMPS scan -
//! ```
//! `RUN.csv` a protocol run in the leaderboard's format (the `realaigym` example's `DUMP`)
//! or a `trajectory.csv` (`OUT.csv` of an earlier run): its first `KNOTS` rows' `tau1`
//! column is the plan. The plan's torques become
//! `τ_k = clamp(τ⁰_k + Σ_i c_i φ_i(t_k), ±L)`, with `BUMPS` raised-cosine bumps `φ_i` (N·m;
//! centres spread evenly over the plan, half-width two spacings) and the peak `L` (N·m);
//! with `MODE=scale`, `τ_k = clamp((τ⁰_k + Σ_i c_i φ_i) L / max|τ⁰|, ±L)`. Replayed
//! open-loop for the plan's `KNOTS` steps (a rollout is its own plan: TVLQR along it adds
//! nothing), then the goal's discrete LQR `Q = diag(10^w_1 … 10^w_4)`, `R = 10^w_5` (from
//! `LQR=q1,q2,q3,q4,r`, default `10,10,1,1,1`; `FIXLQR` keeps them). The protocol's score
//! of that run is raised by a (1+1) evolution strategy over `(c, L, w)` (its step `SIGMA`
//! grown ×1.5 on success, shrunk on failure, reset when below 0.002; the score's peak and
//! swing-up terms are not smooth). `FIXL=L` holds the peak; a failed run then scores
//! `−1 − ‖x_N − x⁰_N‖` (angles, 0.1 × rates), leading the search back to a swing-up.
//! `scan` prints the score against the hand-over knot and the peak, without bumps.
//! `OUT.csv` gets the best plan as `elbow plan` writes a `trajectory.csv` (elbow's angles,
//! rows from `t = 0`, the TVLQR gains along it for `Q = diag(10, 10, 1, 1)`, `R = 1`), which
//! a scenario follows with `trajectory = "…"`. The best found (docs/realaigym.md): 0.89955.
#![allow(clippy::unwrap_used, clippy::panic)]

use elbow::control::tvlqr::{Tvlqr, TvlqrWeights};
use elbow::integrate::Integrator;
use elbow::lqr::{design, LqrDesign, Weights};
use elbow::plan::{CostWeights, Problem, Solution, Stop};
use elbow::realaigym::{score, state_from_elbow, Robot, Scores};
use elbow::{Arm, State};
use std::f64::consts::FRAC_PI_2;
use std::fmt::Write;

const DT: f64 = 0.002;
const STEPS: usize = 5000;

/// The plan's torques (elbow's actuated shoulder) from a run file's `tau_con1` column.
fn read_torques(path: &str, knots: usize) -> Vec<f64> {
    std::fs::read_to_string(path)
        .unwrap()
        .lines()
        .filter(|l| !l.starts_with('t'))
        .take(knots)
        .map(|l| l.split(',').nth(5).unwrap().parse().unwrap())
        .collect()
}

/// The plan's rollout from hanging at rest: `knots + 1` states.
fn rollout(arm: &Arm, u: &[f64]) -> Vec<State> {
    let mut x = State::new([-FRAC_PI_2, 0.0], [0.0, 0.0]);
    let mut xs = vec![x];
    for (k, &tau) in u.iter().enumerate() {
        let mut hint = DT;
        x = Integrator::Rk4
            .advance(arm, |_, _| Ok([tau, 0.0]), k as f64 * DT, &x, DT, &mut hint)
            .unwrap();
        xs.push(x);
    }
    xs
}

/// The protocol's run of the plan `u` (open-loop) then `lqr`, scored.
fn run_score(arm: &Arm, u: &[f64], lqr: &LqrDesign) -> Scores {
    let mut x = State::new([-FRAC_PI_2, 0.0], [0.0, 0.0]);
    let (mut t, mut xs, mut us) = (
        Vec::with_capacity(STEPS),
        Vec::with_capacity(STEPS),
        Vec::with_capacity(STEPS),
    );
    for k in 0..STEPS {
        let tau = match u.get(k) {
            Some(&v) => [v, 0.0],
            None => arm.saturate(lqr.torque(&x)),
        };
        let mut hint = DT;
        x = Integrator::Rk4
            .advance(arm, |_, _| Ok(tau), k as f64 * DT, &x, DT, &mut hint)
            .unwrap();
        t.push((k + 1) as f64 * DT);
        xs.push(state_from_elbow(x.to_array()));
        us.push(tau);
    }
    score(Robot::Pendubot, &t, &xs, &us).unwrap()
}

/// The plan's torques for parameters `p = (c_1 … c_B, L)`.
fn torques(base: &[f64], p: &[f64]) -> Vec<f64> {
    let bumps = p.len() - 1;
    let n = base.len() as f64;
    let spacing = n / bumps as f64;
    let half = 2.0 * spacing;
    let limit = p[bumps];
    let scaled = std::env::var("MODE").is_ok_and(|m| m == "scale");
    let peak0 = base.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    base.iter()
        .enumerate()
        .map(|(k, &u0)| {
            let mut u = u0;
            for (i, c) in p[..bumps].iter().enumerate() {
                let d = (k as f64 - (i as f64 + 0.5) * spacing) / half;
                if d.abs() < 1.0 {
                    u += c * 0.5 * (1.0 + (std::f64::consts::PI * d).cos());
                }
            }
            if scaled {
                // The whole plan scaled to the peak L (then clipped there).
                (u * limit / peak0).clamp(-limit, limit)
            } else {
                u.clamp(-limit, limit)
            }
        })
        .collect()
}

/// xorshift64* normal deviates (sum of four uniforms, unit variance).
struct Normal(u64);

impl Normal {
    fn next(&mut self) -> f64 {
        let mut sum = 0.0;
        for _ in 0..4 {
            self.0 ^= self.0 >> 12;
            self.0 ^= self.0 << 25;
            self.0 ^= self.0 >> 27;
            sum += (self.0.wrapping_mul(0x2545_F491_4F6C_DD1D) >> 11) as f64 / (1u64 << 53) as f64;
        }
        (sum - 2.0) * 3f64.sqrt()
    }
}

/// The plan `u` as `elbow plan` writes it, with TVLQR gains along it.
fn trajectory_csv(arm: &Arm, u: &[f64]) -> String {
    let states = rollout(arm, u);
    let up = State::new([FRAC_PI_2, 0.0], [0.0, 0.0]);
    let cost = CostWeights {
        state: [0.0; 4],
        torque: [1.0; 2],
        terminal: [1e4, 1e4, 1e3, 1e3],
    };
    let problem = Problem::new(
        arm.clone(),
        Integrator::Rk4,
        DT,
        u.len(),
        states[0],
        up,
        cost,
    );
    let plan = Solution {
        states: states.clone(),
        torques: u.iter().map(|&v| [v, 0.0]).collect(),
        gains: vec![[[0.0; 4]; 2]; u.len()],
        cost: 0.0,
        iterations: 0,
        stop: Stop::Converged,
        final_error: 0.0,
    };
    let w = TvlqrWeights {
        q: [10.0, 10.0, 1.0, 1.0],
        r: [1.0, 1.0],
        terminal: None,
    };
    let lqr = design(
        arm,
        up.q,
        &lqr_weights(arm, &[1.0, 1.0, 0.0, 0.0, 0.0]),
        Some(DT),
    )
    .unwrap();
    let tv = Tvlqr::along(&problem.unwrap(), &plan, &w, Some(lqr)).unwrap();
    let mut s = String::from("t,q1,q2,qd1,qd2,tau1,tau2");
    for j in 1..=2 {
        for c in ["q1", "q2", "qd1", "qd2"] {
            let _ = write!(s, ",k{j}_{c}");
        }
    }
    s.push('\n');
    for (k, x) in states.iter().enumerate() {
        let (tau, g) = match (u.get(k), tv.gains().get(k)) {
            (Some(&v), Some(g)) => (v, *g),
            _ => (0.0, [[0.0; 4]; 2]),
        };
        let t = k as f64 * DT;
        let _ = write!(
            s,
            "{t:?},{:?},{:?},{:?},{:?},{tau:?},0.0",
            x.q[0], x.q[1], x.qd[0], x.qd[1]
        );
        for v in g.iter().flatten() {
            let _ = write!(s, ",{v:?}");
        }
        s.push('\n');
    }
    s
}

/// The hand-over LQR's weights `Q = diag(10^w_1 … 10^w_4)`, `R = 10^w_5`.
fn lqr_weights(arm: &Arm, w: &[f64]) -> Weights {
    let q = [w[0], w[1], w[2], w[3]].map(|v| 10f64.powf(v));
    Weights::for_arm(arm, q, &[10f64.powf(w[4])]).unwrap()
}

/// The parameters' score: `p = (c_1 … c_B, L, w_1 … w_5)`.
fn evaluate(arm: &Arm, base: &[f64], p: &[f64]) -> Scores {
    let n = p.len() - 5;
    let lqr = design(arm, [FRAC_PI_2, 0.0], &lqr_weights(arm, &p[n..]), Some(DT)).unwrap();
    run_score(arm, &torques(base, &p[..n]), &lqr)
}

/// The distance of the plan's final state from `target` (rad, rad/s scaled by 0.1).
fn miss(arm: &Arm, base: &[f64], p: &[f64], target: &State) -> f64 {
    let n = p.len() - 5;
    let x = *rollout(arm, &torques(base, &p[..n])).last().unwrap();
    let d = [
        x.q[0] - target.q[0],
        x.q[1] - target.q[1],
        0.1 * (x.qd[0] - target.qd[0]),
        0.1 * (x.qd[1] - target.qd[1]),
    ];
    d.iter().map(|v| v * v).sum::<f64>().sqrt()
}

/// The score against the hand-over knot `M` (rows) and the peak `L` (columns), no bumps.
fn scan(arm: &Arm, base: &[f64], peak: f64) {
    for m in (400..=base.len()).step_by(25) {
        for i in 0..=8 {
            let p = [peak - 0.01 * f64::from(i), 1.0, 1.0, 0.0, 0.0, 0.0];
            let s = evaluate(arm, &base[..m], &p);
            print!(" {:.5}/{:.2}", s.score, s.max_tau);
        }
        println!("  M {m}");
    }
}

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let knots: usize = args[1].parse().unwrap();
    let bumps: usize = args[2].parse().unwrap();
    let trials: usize = args[3].parse().unwrap_or(0);
    let arm = Arm::dfki_pendubot();
    let base = read_torques(&args[0], knots);
    let peak = base.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    if args[3] == "scan" {
        scan(&arm, &base, peak);
        return;
    }
    let mut best: Vec<f64> = vec![0.0; bumps];
    best.push(peak);
    // LQR=q1,q2,q3,q4,r (default 10, 10, 1, 1, 1); FIXLQR keeps them.
    let lqr0: Vec<f64> = std::env::var("LQR").map_or(vec![10.0, 10.0, 1.0, 1.0, 1.0], |v| {
        v.split(',').map(|x| x.parse().unwrap()).collect()
    });
    best.extend(lqr0.iter().map(|v| v.log10()));
    let fixed = std::env::var("FIXLQR").is_ok();
    // FIXL=L: the peak held at L; a run that fails scores −1 − its plan's miss of the
    // base plan's final state (so that the search first finds its way back to a swing-up).
    let fixed_limit: Option<f64> = std::env::var("FIXL").ok().map(|v| v.parse().unwrap());
    let target = *rollout(&arm, &base).last().unwrap();
    if let Some(l) = fixed_limit {
        best[bumps] = l;
    }
    let first = evaluate(&arm, &base, &best);
    let mut best_score = if first.success > 0.0 {
        first.score
    } else {
        -1.0 - miss(&arm, &base, &best, &target)
    };
    println!("start {best_score:.6} (peak {peak:.4})");
    let mut normal =
        Normal(std::env::var("SEED").map_or(0x9E37_79B9_7F4A_7C15, |s| s.parse().unwrap()));
    let sigma0: f64 = std::env::var("SIGMA").map_or(0.02, |s| s.parse().unwrap());
    let mut sigma = sigma0;
    let free = if fixed { bumps + 1 } else { bumps + 6 };
    for trial in 0..trials {
        let mut c = best.clone();
        // Move all free parameters, or one, at random.
        if normal.next() > 0.0 {
            c[..free]
                .iter_mut()
                .for_each(|v| *v += sigma * normal.next());
        } else {
            let i = ((normal.next().abs() * 1e6) as usize) % free;
            c[i] += 3.0 * sigma * normal.next();
        }
        c[bumps] = fixed_limit.unwrap_or(c[bumps]).clamp(0.5, 6.0);
        let s = evaluate(&arm, &base, &c);
        let objective = if s.success > 0.0 {
            s.score
        } else {
            -1.0 - miss(&arm, &base, &c, &target)
        };
        if objective > best_score {
            best_score = objective;
            best = c;
            sigma *= 1.5;
            let w: Vec<String> = best[bumps + 1..]
                .iter()
                .map(|v| format!("{:.4}", 10f64.powf(*v)))
                .collect();
            println!(
                "{trial}: {:.6} sigma {sigma:.4} L {:.4} lqr {} swingup {:.3} max {:.3} energy {:.3} integ {:.3} tau2 {:.3} smooth {:.4} vel {:.2}",
                s.score, best[bumps], w.join(","), s.swingup_time, s.max_tau, s.energy, s.integ_tau, s.tau_cost, s.tau_smoothness, s.velocity_cost
            );
            std::fs::write(
                &args[4],
                trajectory_csv(&arm, &torques(&base, &best[..=bumps])),
            )
            .unwrap();
        } else {
            // Shrink on failure; back to the start's step when it has shrunk away.
            sigma *= 0.9_f64.powf(0.25);
            if sigma < 2e-3 {
                sigma = sigma0;
            }
        }
    }
    println!("best {best_score:.6}");
}
