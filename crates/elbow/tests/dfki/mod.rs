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
/// inertia zero; torque limit 6 N·m on the one motor), as an `elbow::Arm`, built from the
/// shared `*_model_parameters.yml` as DFKI states it: inertias about the joints, the acrobot's
/// centre of mass past the tip (`r2 > l2`) and its negative implied inertia about the centre
/// of mass, all of which the arm model holds as given. Read from the data, not from the
/// `dfki-*` presets, so that `tests/realaigym.rs` (which steps the published runs) checks
/// the presets' source independently.
pub fn dfki_arm(robot: &str) -> Arm {
    let p = model_parameters(robot);
    let link = |m: &str, l: &str, r: &str, j: &str| Link {
        mass: p(m),
        length: p(l),
        com: p(r),
        inertia: elbow::Inertia::AboutJoint(p(j)),
    };
    let (link1, link2) = (link("m1", "l1", "r1", "I1"), link("m2", "l2", "r2", "I2"));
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
