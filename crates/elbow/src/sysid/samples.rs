//! Measured runs and their preprocessing into samples `(q, q̇, q̈, τ)` for the regressor.
//!
//! The default [`Preprocess`] is the evaluation protocol of DFKI's measured runs (README of
//! `dfki-acrobot-c1`): zero-phase Butterworth, order 3, cut-off 0.02 of the Nyquist rate, on
//! the measured torques and rates; `q̈` as the filtered derivative of the filtered derivative
//! of the angles; the angles unfiltered; the first and last 100 samples dropped (the filter's
//! edge transients). Derivatives use the samples' own time stamps, so jitter is honoured;
//! gaps (a step over 1.5 × the median step) are counted and reported, since a filter designed
//! for one rate smooths a gap less than the rest.

use super::filter::{gradient, Butterworth};
use super::SysidError;

/// How a log measures the shoulder angle.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Convention {
    /// elbow's: `q1` from the +x axis (hanging is `q1 = −π/2`).
    Elbow,
    /// DFKI's: `q1` from the downward vertical (hanging is `q1 = 0`); converted on reading by
    /// `q1_elbow = q1_dfki − π/2`. `q2`, rates and torques are the same in both.
    Dfki,
}

/// One measured run, as logged: time (s), joint angles (rad), rates (rad/s), torques (N·m).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Run {
    /// A name for reports (e.g. the file's stem).
    pub name: String,
    /// Sample times, strictly increasing (s).
    pub time: Vec<f64>,
    /// Angles `[q1, q2]` per sample in the run's [`Convention`] (rad).
    pub q: Vec<[f64; 2]>,
    /// Measured rates (rad/s).
    pub qd: Vec<[f64; 2]>,
    /// Measured joint torques (N·m).
    pub tau: Vec<[f64; 2]>,
}

/// Preprocessing settings. [`Preprocess::default`] is DFKI's evaluation protocol.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Preprocess {
    /// Butterworth order (applied forwards and backwards).
    pub order: usize,
    /// Cut-off as a fraction of the Nyquist rate of the median step.
    pub cutoff: f64,
    /// Samples dropped at each end after filtering.
    pub trim: usize,
    /// The log's angle convention.
    pub convention: Convention,
}

impl Default for Preprocess {
    fn default() -> Preprocess {
        Preprocess {
            order: 3,
            cutoff: 0.02,
            trim: 100,
            convention: Convention::Dfki,
        }
    }
}

/// A run ready for the regressor (elbow's convention), with what preprocessing found.
#[derive(Debug, Clone, PartialEq)]
pub struct Samples {
    /// The run's name.
    pub name: String,
    /// The kept samples' time stamps (s), for plotting (the fit does not use them).
    pub time: Vec<f64>,
    /// Angles (rad), unfiltered.
    pub q: Vec<[f64; 2]>,
    /// Filtered measured rates (rad/s).
    pub qd: Vec<[f64; 2]>,
    /// Accelerations `F(d/dt F(d/dt q))` (rad/s²).
    pub qdd: Vec<[f64; 2]>,
    /// Filtered measured torques (N·m).
    pub tau: Vec<[f64; 2]>,
    /// Median time step of the raw run (s).
    pub median_step: f64,
    /// Steps longer than 1.5 × the median (dropped samples in the log).
    pub gaps: usize,
}

impl Samples {
    /// Number of samples.
    pub fn len(&self) -> usize {
        self.q.len()
    }

    /// True when no sample is left.
    pub fn is_empty(&self) -> bool {
        self.q.is_empty()
    }
}

fn check_run(run: &Run) -> Result<(), SysidError> {
    let n = run.time.len();
    if run.q.len() != n || run.qd.len() != n || run.tau.len() != n {
        return Err(SysidError::Shape {
            run: run.name.clone(),
            reason: format!(
                "columns differ in length: time {n}, q {}, qd {}, tau {}",
                run.q.len(),
                run.qd.len(),
                run.tau.len()
            ),
        });
    }
    for i in 0..n {
        let row = [
            run.time[i],
            run.q[i][0],
            run.q[i][1],
            run.qd[i][0],
            run.qd[i][1],
        ];
        if row.iter().chain(&run.tau[i]).any(|v| !v.is_finite()) {
            return Err(SysidError::NonFinite {
                run: run.name.clone(),
                row: i,
            });
        }
        if i > 0 && run.time[i] <= run.time[i - 1] {
            return Err(SysidError::TimeNotIncreasing {
                run: run.name.clone(),
                row: i,
                time: run.time[i],
                previous: run.time[i - 1],
            });
        }
    }
    Ok(())
}

fn column(rows: &[[f64; 2]], j: usize) -> Vec<f64> {
    rows.iter().map(|r| r[j]).collect()
}

/// Preprocess one run: checks (finite, strictly increasing time), filtering, derivatives,
/// convention, trimming.
///
/// Errors: [`SysidError::NonFinite`], [`SysidError::TimeNotIncreasing`], [`SysidError::Shape`],
/// [`SysidError::TooShort`] (fewer than `2 trim + 50` samples), filter settings.
pub fn preprocess(run: &Run, settings: &Preprocess) -> Result<Samples, SysidError> {
    check_run(run)?;
    let n = run.time.len();
    let needed = 2 * settings.trim + 50;
    if n < needed {
        return Err(SysidError::TooShort {
            what: "run",
            samples: n,
            needed,
        });
    }
    let filter = Butterworth::new(settings.order, settings.cutoff)?;
    let t = &run.time;
    let mut cols = [
        [Vec::new(), Vec::new(), Vec::new(), Vec::new()],
        Default::default(),
    ];
    for (j, out) in cols.iter_mut().enumerate() {
        let q = column(&run.q, j);
        let qd = filter.filtfilt(&column(&run.qd, j))?;
        let qdd = filter.filtfilt(&gradient(&filter.filtfilt(&gradient(&q, t)?)?, t)?)?;
        let tau = filter.filtfilt(&column(&run.tau, j))?;
        *out = [q, qd, qdd, tau];
    }
    let offset = match settings.convention {
        Convention::Elbow => 0.0,
        Convention::Dfki => -std::f64::consts::FRAC_PI_2,
    };
    let range = settings.trim..n - settings.trim;
    let pair = |k: usize, shift: f64| -> Vec<[f64; 2]> {
        range
            .clone()
            .map(|i| [cols[0][k][i] + shift, cols[1][k][i]])
            .collect()
    };
    let mut steps: Vec<f64> = t.windows(2).map(|w| w[1] - w[0]).collect();
    steps.sort_by(f64::total_cmp);
    let median_step = steps[steps.len() / 2];
    Ok(Samples {
        name: run.name.clone(),
        time: t[range.clone()].to_vec(),
        q: pair(0, offset),
        qd: pair(1, 0.0),
        qdd: pair(2, 0.0),
        tau: pair(3, 0.0),
        median_step,
        gaps: steps.iter().filter(|&&s| s > 1.5 * median_step).count(),
    })
}
