//! Every shipped scenario's energy account balances: `final − initial − Σ work` is at most
//! 1e-6 of the run's energy scale (RK4 at 1 ms, the wall runs included).
#![allow(clippy::unwrap_used, clippy::panic)]

use serde_json::Value;
use std::path::PathBuf;
use std::process::Command;

#[test]
fn every_shipped_scenario_balances_its_energy_account() {
    let scenarios = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../scenarios");
    let out = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("energy-account");
    let mut seen = 0;
    for entry in std::fs::read_dir(&scenarios).unwrap() {
        let path = entry.unwrap().path();
        if path.extension().and_then(|e| e.to_str()) != Some("toml") {
            continue;
        }
        let dir = out.join(path.file_stem().unwrap());
        let r = Command::new(env!("CARGO_BIN_EXE_elbow"))
            .args([
                "simulate",
                path.to_str().unwrap(),
                "--no-plots",
                "--json",
                "--out",
            ])
            .arg(&dir)
            .output()
            .unwrap();
        assert!(
            r.status.success(),
            "{path:?}: {}",
            String::from_utf8_lossy(&r.stderr)
        );
        let v: Value = serde_json::from_slice(&r.stdout).unwrap();
        let e = &v["energy"];
        let get = |k: &str| {
            e[k].as_f64()
                .unwrap_or_else(|| panic!("{path:?}: energy.{k}"))
        };
        let (e0, e1) = (get("initial"), get("final"));
        let work = [
            get("actuator_work"),
            get("contact_work"),
            get("friction_work"),
        ];
        let balance = get("balance_error");
        assert!((e1 - e0 - work.iter().sum::<f64>() - balance).abs() < 1e-9);
        let scale = work
            .iter()
            .fold(e0.abs().max((e1 - e0).abs()), |m, w| m.max(w.abs()));
        assert!(
            balance.abs() <= 1e-6 * scale,
            "{path:?}: balance error {balance:e} J of {scale} J"
        );
        // A spring's closed loop: reported, and conserved when undamped.
        if let Some(c) = e.get("closed_loop") {
            let (a, b) = (c["initial"].as_f64().unwrap(), c["final"].as_f64().unwrap());
            if v["scenario"] == "spring-undamped" {
                assert!((a - b).abs() < 1e-6 * a.abs(), "{a} -> {b}");
            }
        }
        seen += 1;
    }
    assert!(seen >= 5, "{seen} scenarios");
}
