//! Least-squares identification of the base parameters from preprocessed runs.
//!
//! Each run is reduced once, for each candidate Coulomb law `(v, κ)`, to a [`Triangle`]
//! (its rows folded by Givens rotations); any subset of runs is then fitted by merging
//! triangles, which makes leave-one-run-out cross-validation cheap. The fit:
//! - centres each run per joint (a free torque offset per run and joint, by
//!   Frisch–Waugh–Lovell): the current sensors' offsets differ between runs by up to
//!   0.1 N·m on DFKI's arm and are not part of the arm, so they must not bias it;
//! - weights the runs equally (`1/√n` per row), as the held-out errors are averaged per run;
//! - bounds frictions and rotor inertia below by 0 (a valid arm);
//! - picks the law `(v, κ)` of `c (2/π) atan(q̇/(v + κ|q̈|))` among the candidates by
//!   leave-one-run-out cross-validation on the training runs (with one candidate or one run,
//!   the first), among those whose arm fitted to all training runs has well-posed forward
//!   dynamics (`M(q) − diag(c_i κ/(π v))` positive definite: one `q̈` for every state).
//!
//! Errors are always reported uncentred on the samples as given (no offset is subtracted).

use super::lsq::{Triangle, P};
use super::regressor::{regressor, torque, Known, Model};
use super::samples::Samples;
use super::SysidError;

/// Fit settings.
#[derive(Debug, Clone, PartialEq)]
pub struct FitOptions {
    /// Which terms to fit.
    pub model: Model,
    /// Link 1 length, gravity and gear ratios (`coulomb_speed` is ignored: see below).
    pub known: Known,
    /// Candidate Coulomb rate scales `v` (rad/s), chosen by cross-validation.
    pub coulomb_speeds: Vec<f64>,
    /// Candidate Coulomb times `κ` (s), chosen with `v` (every pair is a candidate law).
    pub coulomb_times: Vec<f64>,
    /// Remove each run's per-joint mean before fitting (per-run torque offsets).
    pub centre_runs: bool,
    /// Weight each run equally rather than each sample.
    pub equal_runs: bool,
}

impl FitOptions {
    /// elbow's fit of `model` (centred runs, equal weights, `v` from
    /// `[0.01, 0.02, 0.05, 0.1, 0.2, 0.5]` rad/s and `κ` from `[0, 0.01, … 0.05]` s, among the
    /// laws whose fitted arm has well-posed forward dynamics).
    pub fn new(model: Model, known: Known) -> FitOptions {
        FitOptions {
            model,
            known,
            coulomb_speeds: vec![0.01, 0.02, 0.05, 0.1, 0.2, 0.5],
            coulomb_times: vec![0.0, 0.01, 0.02, 0.03, 0.04, 0.05],
            centre_runs: true,
            equal_runs: true,
        }
    }

    /// Plain least squares: no centring, every sample alike, `v` fixed.
    pub fn plain(model: Model, known: Known) -> FitOptions {
        FitOptions {
            coulomb_speeds: vec![known.coulomb_speed],
            coulomb_times: vec![known.coulomb_time],
            centre_runs: false,
            equal_runs: false,
            ..FitOptions::new(model, known)
        }
    }
}

/// A fitted parameter vector with its figures.
#[derive(Debug, Clone, PartialEq)]
pub struct Fit {
    /// The regressor's known values, with the chosen `coulomb_speed`.
    pub known: Known,
    /// Model fitted.
    pub model: Model,
    /// Base parameters θ (zero beyond the model's count).
    pub theta: [f64; P],
    /// Standard errors of θ (`σ̂ √diag (AᵀWA)⁻¹`, samples taken as independent, so optimistic
    /// for low-passed data).
    pub std_error: [f64; P],
    /// Mask of parameters held at their bound 0.
    pub at_bound: u32,
    /// Singular values of the (weighted, centred) regressor, largest first.
    pub singular_values: [f64; P],
    /// Right singular vectors (`vectors[k]` belongs to `singular_values[k]`).
    pub singular_vectors: [[f64; P]; P],
    /// `σ_max / σ_min` of the regressor (∞ when rank deficient).
    pub condition: f64,
    /// Rows fitted.
    pub rows: usize,
}

/// Torque RMS error per joint `√(mean (Y θ − τ)²)` (N·m) on one run, uncentred.
pub fn rms_error(samples: &Samples, known: &Known, theta: &[f64; P]) -> [f64; 2] {
    let mut sum = [0.0; 2];
    for i in 0..samples.len() {
        let t = torque(known, theta, samples.q[i], samples.qd[i], samples.qdd[i]);
        for j in 0..2 {
            sum[j] += (t[j] - samples.tau[i][j]).powi(2);
        }
    }
    let n = samples.len().max(1) as f64;
    [(sum[0] / n).sqrt(), (sum[1] / n).sqrt()]
}

/// One run's rows folded into a triangle (two passes: the means, then the rows).
pub fn run_triangle(samples: &Samples, known: &Known, opts: &FitOptions) -> Triangle {
    let p = opts.model.parameters();
    let n = samples.len();
    let mut mean_y = [[0.0; P]; 2];
    let mut mean_tau = [0.0; 2];
    if opts.centre_runs && n > 0 {
        for i in 0..n {
            let y = regressor(known, samples.q[i], samples.qd[i], samples.qdd[i]);
            for j in 0..2 {
                for k in 0..p {
                    mean_y[j][k] += y[j][k] / n as f64;
                }
                mean_tau[j] += samples.tau[i][j] / n as f64;
            }
        }
    }
    let w = if opts.equal_runs {
        1.0 / (n.max(1) as f64).sqrt()
    } else {
        1.0
    };
    let mut t = Triangle::new(p);
    for i in 0..n {
        let y = regressor(known, samples.q[i], samples.qd[i], samples.qdd[i]);
        for j in 0..2 {
            let mut row = [0.0; P];
            for k in 0..p {
                row[k] = w * (y[j][k] - mean_y[j][k]);
            }
            t.add_row(&row, w * (samples.tau[i][j] - mean_tau[j]));
        }
    }
    t
}

/// Runs reduced for every candidate law `(v, κ)`: `triangles[c][r]` is run `r` at candidate
/// `c`.
#[derive(Debug, Clone)]
pub struct Reduced<'a> {
    runs: &'a [Samples],
    opts: FitOptions,
    /// The candidate laws `(v, κ)`, `v` outermost (the order ties are broken in).
    laws: Vec<(f64, f64)>,
    triangles: Vec<Vec<Triangle>>,
}

impl<'a> Reduced<'a> {
    /// Reduce every run at every candidate law `(v, κ)`.
    ///
    /// Errors: [`SysidError::NoRuns`]; [`SysidError::Setting`] for a `v ≤ 0`.
    pub fn new(runs: &'a [Samples], opts: &FitOptions) -> Result<Reduced<'a>, SysidError> {
        if runs.is_empty() || runs.iter().all(|r| r.is_empty()) {
            return Err(SysidError::NoRuns);
        }
        let (mut speeds, mut times) = (opts.coulomb_speeds.clone(), opts.coulomb_times.clone());
        if speeds.is_empty() || opts.model < Model::Coulomb {
            speeds = vec![opts.known.coulomb_speed];
        }
        if times.is_empty() || opts.model < Model::Coulomb {
            times = vec![opts.known.coulomb_time];
        }
        if let Some(&v) = speeds.iter().find(|v| !(**v > 0.0 && v.is_finite())) {
            return Err(SysidError::Setting {
                name: "coulomb_speed",
                value: v,
                rule: "must be > 0 (rad/s)",
            });
        }
        if let Some(&k) = times.iter().find(|k| !(**k >= 0.0 && k.is_finite())) {
            return Err(SysidError::Setting {
                name: "coulomb_time",
                value: k,
                rule: "must be >= 0 (s)",
            });
        }
        let laws: Vec<(f64, f64)> = speeds
            .iter()
            .flat_map(|&v| times.iter().map(move |&k| (v, k)))
            .collect();
        let opts = FitOptions {
            coulomb_speeds: speeds,
            coulomb_times: times,
            ..opts.clone()
        };
        let mut reduced = Reduced {
            runs,
            opts,
            laws,
            triangles: Vec::new(),
        };
        reduced.triangles = par_map(reduced.laws.len(), |c| {
            let known = reduced.known(c);
            runs.iter()
                .map(|s| run_triangle(s, &known, &reduced.opts))
                .collect()
        });
        Ok(reduced)
    }

    fn known(&self, candidate: usize) -> Known {
        let (v, kappa) = self.laws[candidate];
        Known {
            coulomb_speed: v,
            coulomb_time: kappa,
            ..self.opts.known
        }
    }

    /// Whether the arm that law `candidate` fits to `runs` has well-posed forward dynamics
    /// (`M(q) − diag(c_i κ/(π v))` positive definite; always for `κ = 0`).
    fn well_posed(&self, candidate: usize, runs: &[usize]) -> bool {
        let known = self.known(candidate);
        if known.coulomb_time == 0.0 {
            return true;
        }
        let Some((th, _, _)) = self.solve(candidate, runs) else {
            return false;
        };
        let (l1, n2) = (known.l1, known.gear[1]);
        let m = |c: f64| {
            let m12 = th[1] + l1 * c * th[2] + n2 * th[8];
            [
                [th[0] + th[1] + 2.0 * l1 * c * th[2] + th[8], m12],
                [m12, th[1] + n2 * n2 * th[8]],
            ]
        };
        let d = crate::arm::coulomb_time_slopes(
            [th[6], th[7]],
            known.coulomb_speed,
            known.coulomb_time,
        );
        crate::arm::check_well_posed(&m, d).is_ok()
    }

    fn merged(&self, candidate: usize, runs: &[usize]) -> Triangle {
        let mut t = Triangle::new(self.opts.model.parameters());
        for &r in runs {
            t.merge(&self.triangles[candidate][r]);
        }
        t
    }

    fn solve(&self, candidate: usize, runs: &[usize]) -> Option<([f64; P], u32, Triangle)> {
        let t = self.merged(candidate, runs);
        t.solve_bounded(self.opts.model.nonnegative())
            .map(|(theta, fixed)| (theta, fixed, t))
    }

    /// Mean over held-out runs of (shoulder + elbow) RMS error, leaving each of `runs` out.
    fn cross_validation(&self, candidate: usize, runs: &[usize]) -> f64 {
        let known = self.known(candidate);
        let mut total = 0.0;
        for (k, &held) in runs.iter().enumerate() {
            let train: Vec<usize> = runs
                .iter()
                .enumerate()
                .filter(|(i, _)| *i != k)
                .map(|(_, &r)| r)
                .collect();
            let Some((theta, _, _)) = self.solve(candidate, &train) else {
                return f64::INFINITY;
            };
            let e = rms_error(&self.runs[held], &known, &theta);
            total += e[0] + e[1];
        }
        total / runs.len() as f64
    }

    /// Fit on the runs with indices `runs`.
    ///
    /// Errors: [`SysidError::Unidentifiable`] when the runs leave a parameter undetermined.
    pub fn fit(&self, runs: &[usize]) -> Result<Fit, SysidError> {
        let candidates = self.laws.len();
        let best = if candidates > 1 && runs.len() > 1 {
            let scores = par_map(candidates, |c| {
                self.well_posed(c, runs)
                    .then(|| self.cross_validation(c, runs))
            });
            // The first law of least score (laws are ordered by v, then κ).
            (0..candidates)
                .filter_map(|c| scores[c].map(|e| (c, e)))
                .min_by(|a, b| a.1.total_cmp(&b.1))
                .map_or(0, |(c, _)| c)
        } else {
            0
        };
        let merged = self.merged(best, runs);
        let p = self.opts.model.parameters();
        let (sigma, vectors) = merged.svd();
        let condition = if sigma[p - 1] > 0.0 {
            sigma[0] / sigma[p - 1]
        } else {
            f64::INFINITY
        };
        if !(condition < 1e12) {
            return Err(SysidError::Unidentifiable {
                parameters: super::report::weak_parameters(&sigma, &vectors, p),
                condition,
            });
        }
        let Some((theta, at_bound, t)) = self.solve(best, runs) else {
            return Err(SysidError::Unidentifiable {
                parameters: super::report::weak_parameters(&sigma, &vectors, p),
                condition,
            });
        };
        let dof = t.rows.saturating_sub(
            p + if self.opts.centre_runs {
                2 * runs.len()
            } else {
                0
            },
        );
        let sigma2 = t.residual(&theta) / dof.max(1) as f64;
        let diag = t.inverse_gram_diagonal().unwrap_or([f64::INFINITY; P]);
        let mut std_error = [0.0; P];
        for k in 0..p {
            std_error[k] = (sigma2 * diag[k]).sqrt();
        }
        Ok(Fit {
            known: self.known(best),
            model: self.opts.model,
            theta,
            std_error,
            at_bound,
            singular_values: sigma,
            singular_vectors: vectors,
            condition,
            rows: t.rows,
        })
    }
}

/// `f(0), …, f(n − 1)` computed on the machine's cores (each value on its own, so the result
/// does not depend on the number of threads).
fn par_map<T: Send>(n: usize, f: impl Fn(usize) -> T + Sync) -> Vec<T> {
    let threads = std::thread::available_parallelism()
        .map_or(1, |t| t.get())
        .clamp(1, n.max(1));
    let chunk = n.div_ceil(threads).max(1);
    let f = &f;
    std::thread::scope(|scope| {
        let parts: Vec<_> = (0..n)
            .step_by(chunk)
            .map(|start| {
                scope.spawn(move || (start..(start + chunk).min(n)).map(f).collect::<Vec<T>>())
            })
            .collect();
        parts
            .into_iter()
            .flat_map(|p| p.join().unwrap_or_else(|e| std::panic::resume_unwind(e)))
            .collect()
    })
}

/// Fit every run given.
pub fn fit(runs: &[Samples], opts: &FitOptions) -> Result<Fit, SysidError> {
    let reduced = Reduced::new(runs, opts)?;
    let all: Vec<usize> = (0..runs.len()).collect();
    reduced.fit(&all)
}

/// Leave-one-run-out: for each run, the shoulder and elbow RMS errors (N·m) of the fit on all
/// the others, with that fit.
pub fn leave_one_run_out(
    runs: &[Samples],
    opts: &FitOptions,
) -> Result<Vec<([f64; 2], Fit)>, SysidError> {
    let reduced = Reduced::new(runs, opts)?;
    (0..runs.len())
        .map(|k| {
            let train: Vec<usize> = (0..runs.len()).filter(|&i| i != k).collect();
            let f = reduced.fit(&train)?;
            Ok((rms_error(&runs[k], &f.known, &f.theta), f))
        })
        .collect()
}
