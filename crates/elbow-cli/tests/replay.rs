//! The scenario controller `kind = "replay"`: a log's torques applied open loop from its
//! first state. The oracle is elbow's own simulation of a known arm under a sampled
//! controller: replaying its `timeseries.csv` on the same arm, at the same control rate,
//! must retrace it to rounding (the held torques are the same numbers over the same
//! intervals), while another arm must stray; a DFKI-convention copy of the same log,
//! gzipped, must give the same errors.
#![allow(clippy::unwrap_used, clippy::panic, clippy::expect_used)]

mod common;

use common::{elbow_in, fresh_dir};
use serde_json::Value;
use std::io::Write;
use std::path::Path;

const SETTINGS: &str = "duration = 2.0\ndt = 1e-3\nintegrator = \"rk4\"\ncontrol_rate = 100.0\n";

fn simulate(dir: &Path, scenario: &str, out: &str) -> Value {
    let o = elbow_in(
        dir,
        &["simulate", scenario, "--out", out, "--no-plots", "--json"],
    );
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    serde_json::from_slice(&o.stdout).unwrap()
}

/// elbow's timeseries with DFKI's column names and q1 from hanging, gzipped.
fn write_dfki_copy(timeseries: &str, path: &Path) {
    let mut csv =
        String::from("time,pos_meas1,pos_meas2,vel_meas1,vel_meas2,tau_meas1,tau_meas2\n");
    for line in timeseries.lines().skip(1) {
        let c: Vec<f64> = line
            .split(',')
            .take(7)
            .map(|v| v.parse().unwrap())
            .collect();
        let q1 = c[1] + std::f64::consts::FRAC_PI_2;
        csv += &format!(
            "{},{q1},{},{},{},{},{}\n",
            c[0], c[2], c[3], c[4], c[5], c[6]
        );
    }
    let mut gz = flate2::write::GzEncoder::new(
        std::fs::File::create(path).unwrap(),
        flate2::Compression::fast(),
    );
    gz.write_all(csv.as_bytes()).unwrap();
    gz.finish().unwrap();
}

fn replay_block(summary: &Value) -> [f64; 4] {
    let r = &summary["replay"];
    [
        r["max_q"][0].as_f64().unwrap(),
        r["max_q"][1].as_f64().unwrap(),
        r["rms_qd"][0].as_f64().unwrap(),
        r["rms_qd"][1].as_f64().unwrap(),
    ]
}

#[test]
fn a_replayed_log_retraces_its_run_on_its_arm_and_strays_on_another() {
    let dir = fresh_dir("replay");
    let arm = "[arm]\ngravity = 9.81\nfriction = [0.05, 0.02]\n[arm.link1]\nmass = 1.0\nlength = 1.0\n[arm.link2]\nmass = 1.0\nlength = 1.0\n";
    let heavier = arm.replacen(
        "mass = 1.0\nlength = 1.0\n[arm.link2]",
        "mass = 1.1\nlength = 1.0\n[arm.link2]",
        1,
    );
    std::fs::write(
        dir.join("pd.toml"),
        format!("{SETTINGS}{arm}[initial]\nq = [-1.2, 0.4]\nqd = [0.5, -0.3]\n[controller]\nkind = \"pd\"\nkp = [30, 15]\nkd = [3, 1]\ntarget = [0.8, -0.6]\n"),
    )
    .unwrap();
    let logged = simulate(&dir, "pd.toml", "logged");
    std::fs::create_dir_all(dir.join("logs")).unwrap();
    let ts = std::fs::read_to_string(dir.join("logged/timeseries.csv")).unwrap();
    std::fs::write(dir.join("logs/run.csv"), &ts).unwrap();
    write_dfki_copy(&ts, &dir.join("logs/run-dfki.csv.gz"));
    // The log's path is relative to the scenario file, which lives in logs/.
    let replay = |name: &str, arm: &str, file: &str| {
        let rel = format!("logs/{name}.toml");
        std::fs::write(
            dir.join(&rel),
            format!("{SETTINGS}{arm}[controller]\nkind = \"replay\"\nfile = \"{file}\"\n"),
        )
        .unwrap();
        simulate(&dir, &rel, name)
    };
    let same = replay("same", arm, "run.csv");
    let e = replay_block(&same);
    assert!(e.iter().all(|&v| v < 1e-9), "{e:?}: {}", same["replay"]);
    // It starts from the log's first state and ends where the logged run ended.
    assert_eq!(same["initial_state"]["q"], logged["initial_state"]["q"]);
    let (qa, qb) = (&same["final_state"]["q"], &logged["final_state"]["q"]);
    for j in 0..2 {
        assert!((qa[j].as_f64().unwrap() - qb[j].as_f64().unwrap()).abs() < 1e-9);
    }
    assert_eq!(same["replay"]["log_samples"], 2001);
    assert_eq!(same["replay"]["log_duration"], 2.0);
    assert!(same["tracking_error"]["joint_max"].as_f64().unwrap() < 1e-9);
    // DFKI's columns and convention, gzipped: the same numbers up to q1's shift by π/2.
    let dfki = replay_block(&replay("dfki", arm, "run-dfki.csv.gz"));
    assert!(dfki.iter().all(|&v| v < 1e-9), "{dfki:?}");
    // A 10 % heavier link 1 does not retrace the run.
    let other = replay_block(&replay("heavier", &heavier, "run.csv"));
    assert!(other[0] > 1e-3, "{other:?}");
    // A run longer than the log is refused, naming the log's span.
    std::fs::write(
        dir.join("logs/long.toml"),
        format!(
            "{}{arm}[controller]\nkind = \"replay\"\nfile = \"run.csv\"\n",
            SETTINGS.replace("duration = 2.0", "duration = 3.0")
        ),
    )
    .unwrap();
    let o = elbow_in(
        &dir,
        &["simulate", "logs/long.toml", "--out", "long", "--no-plots"],
    );
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(err.contains("longer than the replayed log (2 s)"), "{err}");
    assert!(!dir.join("long").exists());
}
