//! The RealAIGym reference data (`../shared/data/realaigym-sim-v1`, found from the repository
//! root) and DFKI's arms as `elbow::Arm`s, for the tests of the scorer, the planner and the
//! controllers.
#![allow(clippy::unwrap_used, clippy::panic, dead_code)]

use elbow::{Arm, Link};
use std::io::Read;
use std::path::PathBuf;

/// The shared data folder: `../shared/data/realaigym-sim-v1` beside the repository (or
/// beside a parent of it, for a git worktree). A missing folder fails the test: the data is
/// what these tests check against.
pub fn data_dir() -> PathBuf {
    let here = PathBuf::from(env!("CARGO_MANIFEST_DIR"));
    for dir in here.ancestors() {
        let d = dir.join("shared/data/realaigym-sim-v1");
        if d.is_dir() {
            return d;
        }
    }
    panic!("the RealAIGym data ../shared/data/realaigym-sim-v1 is missing (looked above {here:?})");
}

/// The published runs: `(robot, controller name, run folder)`.
pub fn published_runs() -> Vec<(&'static str, String, PathBuf)> {
    let mut out = Vec::new();
    for robot in ["acrobot", "pendubot"] {
        let mut names: Vec<_> = std::fs::read_dir(data_dir().join(robot))
            .unwrap()
            .map(|e| e.unwrap().path())
            .filter(|p| p.join("scores.csv").is_file())
            .collect();
        names.sort();
        for p in names {
            let name = p.file_name().unwrap().to_string_lossy().into_owned();
            out.push((robot, name, p));
        }
    }
    assert!(
        out.len() >= 10,
        "expected the published runs, found {}",
        out.len()
    );
    out
}

/// A run's rows: time, DFKI state, torques.
pub struct Rows {
    pub t: Vec<f64>,
    pub x: Vec<[f64; 4]>,
    pub u: Vec<[f64; 2]>,
}

/// Read `sim_swingup.csv.gz` (header `time,pos_meas1,pos_meas2,vel_meas1,vel_meas2,tau_con1,tau_con2`).
pub fn read_run(dir: &std::path::Path) -> Rows {
    let f = std::fs::File::open(dir.join("sim_swingup.csv.gz")).unwrap();
    let mut text = String::new();
    flate2::read::GzDecoder::new(f)
        .read_to_string(&mut text)
        .unwrap();
    let mut lines = text.lines();
    assert_eq!(
        lines.next().unwrap().trim(),
        "time,pos_meas1,pos_meas2,vel_meas1,vel_meas2,tau_con1,tau_con2"
    );
    let mut rows = Rows {
        t: vec![],
        x: vec![],
        u: vec![],
    };
    for line in lines.filter(|l| !l.trim().is_empty()) {
        let v: Vec<f64> = line.split(',').map(|s| s.trim().parse().unwrap()).collect();
        rows.t.push(v[0]);
        rows.x.push([v[1], v[2], v[3], v[4]]);
        rows.u.push([v[5], v[6]]);
    }
    rows
}

/// `scores.csv`: the header's names and the one row of values.
pub fn read_scores(dir: &std::path::Path) -> Vec<(String, f64)> {
    let text = std::fs::read_to_string(dir.join("scores.csv")).unwrap();
    let mut lines = text.lines();
    let names = lines.next().unwrap().split(',').map(str::to_string);
    let values = lines
        .next()
        .unwrap()
        .split(',')
        .map(|s| s.trim().parse().unwrap());
    names.zip(values).collect()
}

/// `NAME_model_parameters.yml` as a lookup.
pub fn model_parameters(robot: &str) -> impl Fn(&str) -> f64 {
    let text =
        std::fs::read_to_string(data_dir().join(format!("{robot}_model_parameters.yml"))).unwrap();
    let pairs: Vec<(String, f64)> = text
        .lines()
        .filter_map(|l| l.split_once(':'))
        .map(|(k, v)| (k.trim().to_string(), v.trim().parse().unwrap()))
        .collect();
    move |key| pairs.iter().find(|(k, _)| k == key).unwrap().1
}

/// DFKI's arm under the leaderboard's protocol (friction, Coulomb friction and rotor
/// inertia zero; torque limit 6 N·m on the one motor), as an `elbow::Arm`.
///
/// The acrobot's identified link 2 has `I2 < m2 r2²` and `r2 > l2`, which `Arm::new`
/// refuses. The dynamics depend on the parameters only through `d = I2_joint`,
/// `m2 r2` (in `b` and `G2`), `p1 = I1_joint + m2 l1²` and `m1 r1 + m2 l1` (in `G1`). So this
/// builds the physically consistent arm with the same five combinations: link 2 gets the
/// mass `m2' = max(m2, 1.05 (m2 r2)²/d, 1.05 m2 r2/l2)` with `r2' = m2 r2 / m2'`,
/// `I2' = d − m2' r2'²`, and link 1 gives back the added mass's share,
/// `m1 r1' = m1 r1 − Δm l1`, `I1_joint' = I1_joint − Δm l1²`. The same equations of
/// motion (to rounding); the check is `tests/realaigym.rs`, which steps the published runs.
pub fn dfki_arm(robot: &str) -> Arm {
    let p = model_parameters(robot);
    let (m1, l1, r1, j1) = (p("m1"), p("l1"), p("r1"), p("I1"));
    let (m2, l2, r2, j2) = (p("m2"), p("l2"), p("r2"), p("I2"));
    let mr2 = m2 * r2;
    let m2n = m2.max(1.05 * mr2 * mr2 / j2).max(1.05 * mr2 / l2);
    let dm = m2n - m2;
    let r2n = mr2 / m2n;
    let mr1 = m1 * r1 - dm * l1;
    let r1n = mr1 / m1;
    let j1n = j1 - dm * l1 * l1;
    let link1 = Link {
        mass: m1,
        length: l1,
        com: r1n,
        inertia: elbow::Inertia::AboutCom(j1n - m1 * r1n * r1n),
    };
    let link2 = Link {
        mass: m2n,
        length: l2,
        com: r2n,
        inertia: elbow::Inertia::AboutCom(j2 - m2n * r2n * r2n),
    };
    let actuated = if robot == "acrobot" {
        [false, true]
    } else {
        [true, false]
    };
    Arm::new(link1, link2, p("g"))
        .unwrap()
        .with_actuated(actuated)
        .unwrap()
        .with_torque_limits(Some([6.0, 6.0]))
        .unwrap()
}
