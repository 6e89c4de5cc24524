//! Hostile input, end to end through the built binary: thousands of mangled arm files,
//! scenario files, sweep specs and argument lists, generated from the shipped files by
//! deterministic mutations. Every run must end without a panic, with an exit status in
//! {0, 1, 2, 3}, one line on stderr when it fails, no NaN/inf/`null`/`-0` in what it prints
//! or writes, and an output folder either untouched or holding exactly one run's files.
//!
//! `ELBOW_HOSTILE_LONG=1` adds a run over a million inputs through the library's parsers
//! in-process (`elbow_scenario::parse_arm`, `elbow_scenario::scenario::parse`).
#![allow(clippy::unwrap_used, clippy::panic, clippy::expect_used)]

mod common;

use common::*;
use std::path::{Path, PathBuf};
use std::time::Duration;

/// Values that break naive readers: overflow, underflow, signs, non-numbers, wrong types.
const HOSTILE: &[&str] = &[
    "1e308",
    "-1e308",
    "1.7976931348623157e308",
    "1e-300",
    "5e-324",
    "0",
    "-0.0",
    "-1",
    "-1e300",
    "nan",
    "-nan",
    "inf",
    "-inf",
    "4294967296",
    "9223372036854775807",
    "18446744073709551616",
    "\"x\"",
    "\"\"",
    "true",
    "[]",
    "[1, 2, 3]",
    "[1]",
    "[[1, 2], [3, 4]]",
    "{ a = 1 }",
    "0x10",
    "1_000",
    "2.5",
];

const JUNK: &[char] = &[
    '=', '[', ']', '"', '-', '.', 'e', '\n', '#', '0', 'x', ',', ' ', '{', '}', '\'', '\\',
];

/// The arm-file example of `files.rs`, and a minimal one.
const ARMS: &[&str] = &[
    "gravity = 9.81\nfriction = [0.1, 0.2]\ntorque_limit = [50, 20]\n[link1]\nmass = 1.0\nlength = 1.0\ncom = 0.5\ninertia = 0.0833\n[link2]\nmass = 0.8\nlength = 0.7\n",
    "[link1]\nmass = 1.0\nlength = 1.0\n[link2]\nmass = 0.8\nlength = 0.7\n",
];

/// Byte ranges of the numbers in a line (after `=` or inside brackets).
fn numbers(line: &str) -> Vec<(usize, usize)> {
    let b = line.as_bytes();
    let mut out = Vec::new();
    let mut i = 0;
    while i < b.len() {
        let starts =
            b[i].is_ascii_digit() || (b[i] == b'-' && b.get(i + 1).is_some_and(u8::is_ascii_digit));
        let after_word = i > 0 && (b[i - 1].is_ascii_alphanumeric() || b[i - 1] == b'_');
        if starts && !after_word {
            let mut j = i + 1;
            while j < b.len() && (b[j].is_ascii_alphanumeric() || b"+-._".contains(&b[j])) {
                j += 1;
            }
            out.push((i, j));
            i = j;
        } else {
            i += 1;
        }
    }
    out
}

/// One random mutation of a TOML text.
fn mutate_once(rng: &mut Rng, text: &str) -> String {
    let mut lines: Vec<String> = text.lines().map(str::to_string).collect();
    if lines.is_empty() {
        return (*rng.pick(HOSTILE)).to_string();
    }
    let n = lines.len();
    let at = rng.below(n);
    match rng.below(9) {
        0 => {
            lines.remove(at);
        }
        1 => {
            let l = lines[at].clone();
            lines.insert(at, l);
        }
        2 => lines.swap(at, rng.below(n)),
        3 | 4 => {
            // A number becomes a hostile value (a few tries to find a line with numbers).
            for _ in 0..8 {
                let i = rng.below(n);
                // Not in free text (a description echoed back may say "nan").
                let l = lines[i].trim_start();
                if l.starts_with("description") || l.starts_with("name") || l.starts_with('#') {
                    continue;
                }
                let nums = numbers(&lines[i]);
                if !nums.is_empty() {
                    let (a, b) = *rng.pick(&nums);
                    let h = *rng.pick(HOSTILE);
                    lines[i].replace_range(a..b, h);
                    break;
                }
            }
        }
        5 => {
            // A 2-vector gets a third element, loses one, or empties.
            for _ in 0..8 {
                let i = rng.below(n);
                if let (Some(o), Some(c)) = (lines[i].find('['), lines[i].rfind(']')) {
                    if o < c {
                        let inner = lines[i][o + 1..c].to_string();
                        let new = match rng.below(3) {
                            0 => format!("{inner}, 7"),
                            1 => inner.split(',').next().unwrap_or("").to_string(),
                            _ => String::new(),
                        };
                        lines[i].replace_range(o + 1..c, &new);
                        break;
                    }
                }
            }
        }
        6 => {
            // A key is misspelt: a letter dropped, doubled or swapped.
            if let Some(eq) = lines[at].find('=') {
                let key: Vec<char> = lines[at][..eq].trim().chars().collect();
                if key.len() >= 2 {
                    let k = rng.below(key.len() - 1);
                    let mut m = key.clone();
                    match rng.below(3) {
                        0 => {
                            m.remove(k);
                        }
                        1 => m.insert(k, key[k]),
                        _ => m.swap(k, k + 1),
                    }
                    let rest = lines[at][eq..].to_string();
                    lines[at] = format!("{} {rest}", m.iter().collect::<String>());
                }
            }
        }
        7 => {
            let chars: Vec<char> = text.chars().collect();
            let cut = rng.below(chars.len() + 1);
            return chars[..cut].iter().collect();
        }
        _ => {
            let mut chars: Vec<char> = lines[at].chars().collect();
            let p = rng.below(chars.len() + 1);
            chars.insert(p, *rng.pick(JUNK));
            lines[at] = chars.into_iter().collect();
        }
    }
    let mut t = lines.join("\n");
    t.push('\n');
    t
}

fn mutate(rng: &mut Rng, text: &str) -> String {
    let mut t = text.to_string();
    for _ in 0..1 + rng.below(3) {
        t = mutate_once(rng, &t);
    }
    t
}

/// A shipped scenario, shortened so that a debug build runs it in milliseconds.
fn short(text: &str, duration: &str) -> String {
    text.lines()
        .map(|l| {
            if l.starts_with("duration =") {
                format!("duration = {duration}")
            } else if l.starts_with("samples =") {
                "samples = 12".to_string()
            } else {
                l.to_string()
            }
        })
        .collect::<Vec<_>>()
        .join("\n")
        + "\n"
}

const SCENARIOS: [&str; 5] = [
    "wall-push.toml",
    "circle-tracking.toml",
    "passive-swing.toml",
    "spring-damped.toml",
    "spring-undamped.toml",
];

fn short_scenarios() -> Vec<(String, String)> {
    SCENARIOS
        .iter()
        .map(|n| (n.to_string(), short(&shipped(n), "0.05")))
        .collect()
}

/// Report every problem of every case at the end (with the input), not just the first.
struct Findings(Vec<String>);

impl Findings {
    fn add(&mut self, case: &str, input: &str, problems: Vec<String>) {
        if !problems.is_empty() {
            self.0.push(format!(
                "--- {case}\n{input}\n=> {}",
                problems.join("\n=> ")
            ));
        }
    }
    fn assert_none(self, what: &str, runs: usize) {
        assert!(
            self.0.is_empty(),
            "{} of {runs} {what} failed:\n{}",
            self.0.len(),
            self.0
                .iter()
                .take(12)
                .cloned()
                .collect::<Vec<_>>()
                .join("\n")
        );
    }
}

/// `ELBOW_HOSTILE_SEED=N` draws another set of inputs (CI uses the default, 0).
fn seed() -> u64 {
    std::env::var("ELBOW_HOSTILE_SEED")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(0)
}

const LIMIT: Duration = Duration::from_secs(20);

/// Problems in the files of `dir` that are new or changed since `before`.
fn new_file_problems(
    dir: &Path,
    before: &std::collections::BTreeMap<PathBuf, Vec<u8>>,
) -> Vec<String> {
    let mut p: Vec<String> = temporaries(dir)
        .iter()
        .map(|t| format!("temporary left: {}", t.display()))
        .collect();
    for (f, b) in snapshot(dir) {
        if before.get(&f) != Some(&b) {
            p.extend(file_problems(&f, &b));
        }
    }
    p
}

#[test]
fn mangled_arm_files() {
    let root = fresh_dir("hostile-arms");
    let mut rng = Rng(0x9E37_79B9_7F4A_7C15 ^ seed());
    let mut findings = Findings(Vec::new());
    let runs = 500;
    for i in 0..runs {
        let base = *rng.pick(ARMS);
        let text = mutate(&mut rng, base);
        let f = root.join(format!("arm-{i}.toml"));
        std::fs::write(&f, &text).unwrap();
        let fs = s(&f);
        let cmds: [&[&str]; 6] = [
            &["info", "--arm", fs, "--json"],
            &["fk", "0.3", "-0.4", "--arm", fs, "--json"],
            &["dynamics", "0.3", "0.2", "1", "-1", "--arm", fs, "--json"],
            &["ik", "1.0", "0.5", "--arm", fs],
            &[
                "statics",
                "0.3",
                "0.4",
                "--force",
                "1",
                "2",
                "--with-gravity",
                "--arm",
                fs,
            ],
            &["export", "urdf", "--arm", fs],
        ];
        let args = cmds[i % cmds.len()];
        let before = snapshot(&root);
        let (out, timed_out) = elbow_limited(&root, args, LIMIT);
        let mut p = output_problems(&out, timed_out);
        p.extend(new_file_problems(&root, &before));
        findings.add(&format!("arm {i}: {args:?}"), &text, p);
    }
    findings.assert_none("mangled arm files", runs);
}

/// An output folder as an earlier run left it, plus a file of the user's.
fn seeded_out(template: &Path, dir: &Path) {
    std::fs::create_dir_all(dir).unwrap();
    for e in std::fs::read_dir(template).unwrap().flatten() {
        if e.file_type().unwrap().is_file() {
            std::fs::copy(e.path(), dir.join(e.file_name())).unwrap();
        }
    }
    std::fs::write(dir.join("keep.txt"), "the user's own notes\n").unwrap();
}

#[test]
fn mangled_scenario_files() {
    let root = fresh_dir("hostile-scenarios");
    let scenarios = short_scenarios();
    // An earlier run's outputs, to copy into each case's folder.
    let template = root.join("template");
    let sc = root.join("base.toml");
    std::fs::write(&sc, &scenarios[2].1).unwrap();
    let r = elbow_in(
        &root,
        &["simulate", s(&sc), "--out", s(&template), "--no-plots"],
    );
    assert!(r.status.success(), "{r:?}");
    let mut rng = Rng(0xD1B5_4A32_D192_ED03 ^ seed());
    let mut findings = Findings(Vec::new());
    let runs = 700;
    for i in 0..runs {
        let case = root.join(format!("c{i}"));
        std::fs::create_dir_all(&case).unwrap();
        let (name, base) = rng.pick(&scenarios).clone();
        let mut base = base;
        // Some scenarios name an arm file beside them (the file may be mangled too).
        if rng.chance(4) {
            base = format!("arm = \"arm.toml\"\n{base}");
            let arm = if rng.chance(2) {
                mutate(&mut rng, ARMS[1])
            } else {
                ARMS[0].to_string()
            };
            std::fs::write(case.join("arm.toml"), arm).unwrap();
        }
        let text = mutate(&mut rng, &base);
        let f = case.join("s.toml");
        std::fs::write(&f, &text).unwrap();
        let out_dir = case.join("out");
        seeded_out(&template, &out_dir);
        let before = snapshot(&out_dir);
        // A few draw their pictures too (slow in a debug build, so only a few).
        let mut args = vec!["simulate", "s.toml", "--out", "out"];
        if !rng.chance(70) {
            args.push("--no-plots");
        }
        if rng.chance(2) {
            args.push("--json");
        }
        let (out, timed_out) = elbow_limited(&case, &args, LIMIT);
        let mut p = output_problems(&out, timed_out);
        p.extend(folder_problems(&out_dir, &before, &["keep.txt"]));
        let code = out.status.code();
        let stdout = String::from_utf8_lossy(&out.stdout);
        if stdout.contains("wrote") && snapshot(&out_dir) == before {
            p.push("stdout says wrote, but the folder is as it was".into());
        }
        if matches!(code, Some(0 | 3 | 130)) && snapshot(&out_dir) == before {
            p.push(format!("exit {code:?} but nothing was written"));
        }
        if code == Some(1) {
            p.push("exit 1 (an I/O error) for a scenario's content".into());
        }
        findings.add(&format!("scenario {i} ({name}): {args:?}"), &text, p);
        if findings.0.is_empty() {
            let _ = std::fs::remove_dir_all(&case);
        }
    }
    findings.assert_none("mangled scenario files", runs);
}

#[test]
fn mangled_sweep_specs() {
    let root = fresh_dir("hostile-sweeps");
    let specs: Vec<(String, String)> =
        ["spring-gains.toml", "swing-starts.toml", "arm-masses.toml"]
            .iter()
            .map(|n| {
                let mut t = short(&shipped(&format!("sweeps/{n}")), "0.02");
                if !t.contains("\nduration") {
                    t = t.replacen('\n', "\nduration = 0.02\n", 1);
                }
                (n.to_string(), t)
            })
            .collect();
    let mut rng = Rng(0x94D0_49BB_1331_11EB ^ seed());
    let mut findings = Findings(Vec::new());
    let runs = 250;
    for i in 0..runs {
        let case = root.join(format!("c{i}"));
        std::fs::create_dir_all(case.join("sweeps")).unwrap();
        for n in SCENARIOS {
            std::fs::write(case.join(n), shipped(n)).unwrap();
        }
        let (name, base) = rng.pick(&specs).clone();
        let text = mutate(&mut rng, &base);
        std::fs::write(case.join("sweeps/spec.toml"), &text).unwrap();
        std::fs::write(case.join("o.csv"), "an earlier file\n").unwrap();
        let before = snapshot(&case);
        let args = [
            "sweep",
            "sweeps/spec.toml",
            "--out",
            "o.csv",
            "--threads",
            "2",
            "--quiet",
        ];
        let (out, timed_out) = elbow_limited(&case, &args, LIMIT);
        let mut p = output_problems(&out, timed_out);
        p.extend(new_file_problems(&case, &before));
        let now = std::fs::read_to_string(case.join("o.csv")).unwrap_or_default();
        match out.status.code() {
            Some(0 | 130) => {
                if !now.starts_with("index,") {
                    p.push(format!("exit 0 and o.csv is {now:?}"));
                }
            }
            _ => {
                if now != "an earlier file\n" {
                    p.push(format!("a failed sweep replaced o.csv: {now:?}"));
                }
            }
        }
        findings.add(&format!("sweep {i} ({name})"), &text, p);
        if findings.0.is_empty() {
            let _ = std::fs::remove_dir_all(&case);
        }
    }
    findings.assert_none("mangled sweep specs", runs);
}

#[test]
fn mangled_argument_lists() {
    let root = fresh_dir("hostile-args");
    let mut rng = Rng(0xBF58_476D_1CE4_E5B9 ^ seed());
    // Inputs the argument lists refer to.
    std::fs::write(
        root.join("s.toml"),
        short(&shipped("passive-swing.toml"), "0.05"),
    )
    .unwrap();
    std::fs::write(root.join("arm.toml"), ARMS[0]).unwrap();
    std::fs::create_dir_all(root.join("sweeps")).unwrap();
    std::fs::write(
        root.join("passive-swing.toml"),
        shipped("passive-swing.toml"),
    )
    .unwrap();
    std::fs::write(
        root.join("sweeps/sw.toml"),
        short(&shipped("sweeps/swing-starts.toml"), "0.02"),
    )
    .unwrap();
    for k in 1..=2 {
        let r = elbow_in(
            &root,
            &[
                "sweep",
                "sweeps/sw.toml",
                "--out",
                &format!("p{k}.csv"),
                "--shard",
                &format!("{k}/2"),
            ],
        );
        assert!(r.status.success(), "{r:?}");
    }
    let templates: &[&[&str]] = &[
        &["fk", "0.3", "0.4"],
        &["jacobian", "0.3", "0.4"],
        &["ik", "1.0", "0.5", "--branch", "up"],
        &["ik", "1.0", "0.5", "--near", "0.1", "0.2"],
        &[
            "statics",
            "0.3",
            "0.4",
            "--force",
            "1",
            "2",
            "--with-gravity",
        ],
        &["dynamics", "0.3", "0.4", "1", "-1", "--tau", "1", "2"],
        &["info"],
        &["export", "urdf", "--out", "a.urdf"],
        &["export", "mjcf", "--out", "a.xml"],
        &["draw", "pose", "0.3", "0.4", "--out", "p.svg"],
        &["draw", "ik", "1.0", "0.5", "--out", "i.svg"],
        &[
            "draw", "fbd", "0.3", "0.4", "--force", "1", "2", "--out", "f.svg",
        ],
        &[
            "simulate",
            "s.toml",
            "--out",
            "o",
            "--no-plots",
            "--record-every",
            "2",
        ],
        &[
            "sweep",
            "sweeps/sw.toml",
            "--out",
            "w.csv",
            "--threads",
            "2",
            "--shard",
            "1/3",
        ],
        &["sweep", "merge", "p1.csv", "p2.csv", "--out", "m.csv"],
        &["sweep", "merge", "p1.csv", "r.csv", "--out", "m.csv"],
        &[
            "sweep",
            "sweeps/sw.toml",
            "--out",
            "r.csv",
            "--shard",
            "1/2",
            "--resume",
        ],
    ];
    let extra: &[&str] = &[
        "1e308",
        "-1e308",
        "nan",
        "inf",
        "-0",
        "0x10",
        "",
        "--",
        "-",
        "1e-320",
        "abc",
        "--json",
        "--deg",
        "--absolute",
        "-1",
        "0",
        "4294967296",
        "18446744073709551616",
        "0/0",
        "3/2",
        "1/0",
        "--arm",
        "arm.toml",
        "spong",
        "nosuch",
        "/dev/zero",
        ".",
        "s.toml",
        "--threads",
        "--shard",
        "--out",
        "--resume",
        "--allow-gaps",
        "--max-output-gb",
        "1e-9",
    ];
    // Restored before every case: a mangled --out may have overwritten one.
    let inputs: Vec<(PathBuf, Vec<u8>)> =
        ["s.toml", "arm.toml", "sweeps/sw.toml", "p1.csv", "p2.csv"]
            .iter()
            .map(|f| (root.join(f), std::fs::read(root.join(f)).unwrap()))
            .collect();
    let mut findings = Findings(Vec::new());
    let runs = 700;
    for i in 0..runs {
        for (f, b) in &inputs {
            if std::fs::read(f).ok().as_ref() != Some(b) {
                let _ = std::fs::remove_file(f);
                std::fs::write(f, b).unwrap();
            }
        }
        let mut args: Vec<String> = rng.pick(templates).iter().map(|a| a.to_string()).collect();
        if rng.chance(2) {
            args.push("--json".into());
        }
        for _ in 0..1 + rng.below(2) {
            let n = args.len();
            let at = rng.below(n);
            match rng.below(5) {
                0 if n > 1 => {
                    args.remove(at);
                }
                1 => {
                    let a = args[at].clone();
                    args.insert(at, a);
                }
                2 => args.swap(at, rng.below(n)),
                3 => args.insert(at.max(1), rng.pick(extra).to_string()),
                _ => args[at.max(1).min(n - 1)] = rng.pick(extra).to_string(),
            }
        }
        // Never an output path outside the case's folder.
        if args.iter().any(|a| a.starts_with('/') && a != "/dev/zero") {
            continue;
        }
        // An output named "inf" is echoed as its name ("merged 12 rows into inf"): not a
        // number the command computed.
        if args
            .iter()
            .any(|a| !non_finite_words(a).is_empty() && !a.starts_with('-'))
            && args.iter().any(|a| a == "--out")
        {
            continue;
        }
        // r.csv: a mangled shard output, to resume or merge.
        if args.iter().any(|a| a == "r.csv") {
            let p1 = String::from_utf8(inputs[3].1.clone()).unwrap();
            let _ = std::fs::remove_file(root.join("r.csv"));
            std::fs::write(root.join("r.csv"), mutate(&mut rng, &p1)).unwrap();
        }
        let refs: Vec<&str> = args.iter().map(String::as_str).collect();
        let before = snapshot(&root);
        let out_before = snapshot(&root.join("o"));
        let (out, timed_out) = elbow_limited(&root, &refs, LIMIT);
        let mut p = output_problems(&out, timed_out);
        p.extend(new_file_problems(&root, &before));
        if root.join("o").is_dir() {
            p.extend(folder_problems(&root.join("o"), &out_before, &[]));
        }
        findings.add(&format!("args {i}"), &format!("{refs:?}"), p);
    }
    findings.assert_none("mangled argument lists", runs);
}

/// The long run: at least a million mutated arm and scenario texts through the library's
/// parsers, in-process. Every parse returns (Ok or a one-line error), never panics; a
/// scenario that parses and starts takes a few steps with every sample finite.
#[test]
fn a_million_mangled_inputs_in_process() {
    if std::env::var_os("ELBOW_HOSTILE_LONG").is_none() {
        eprintln!("skipped: set ELBOW_HOSTILE_LONG=1 for the long hostile-input run");
        return;
    }
    let n: usize = std::env::var("ELBOW_HOSTILE_N")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(1_000_000);
    let root = fresh_dir("hostile-long");
    std::fs::write(root.join("arm.toml"), ARMS[0]).unwrap();
    let scenarios = short_scenarios();
    let threads = std::thread::available_parallelism().map_or(2, |c| c.get());
    std::thread::scope(|scope| {
        for t in 0..threads {
            let (root, scenarios) = (&root, &scenarios);
            scope.spawn(move || {
                let mut rng = Rng(0x2545_F491_4F6C_DD1D ^ ((t as u64 + 1) * 0x9E37_79B9));
                for i in (t..n).step_by(threads) {
                    let (kind, text) = if i % 2 == 0 {
                        {
                            let base = *rng.pick(ARMS);
                            ("arm", mutate(&mut rng, base))
                        }
                    } else {
                        let mut b = rng.pick(scenarios).1.clone();
                        if rng.chance(4) {
                            b = format!("arm = \"arm.toml\"\n{b}");
                        }
                        ("scenario", mutate(&mut rng, &b))
                    };
                    let r = std::panic::catch_unwind(|| {
                        if kind == "arm" {
                            return elbow_scenario::parse_arm("a.toml", &text).err();
                        }
                        let mut sc = match elbow_scenario::scenario::parse(
                            "s.toml",
                            &text,
                            &elbow_scenario::Inputs::files(root),
                        ) {
                            Ok(sc) => sc,
                            Err(e) => return Some(e),
                        };
                        // A scenario that parses starts (or is refused) and takes a few steps
                        // with every recorded number finite.
                        if let Ok(mut sim) = elbow::sim::Simulation::new(sc.setup()) {
                            if elbow_scenario::scenario::check_start(&sim).is_ok() {
                                for _ in 0..3 {
                                    let row = sim.sample().to_row();
                                    assert!(
                                        row.iter().all(|v| v.is_finite()),
                                        "a non-finite sample {row:?} of:\n{text}"
                                    );
                                    if sim.step().is_some() {
                                        break;
                                    }
                                }
                            }
                        }
                        None
                    });
                    match r {
                        Err(_) => panic!("{kind} parser panicked on:\n{text}"),
                        Ok(Some(e)) => {
                            let m = e.to_string();
                            assert!(
                                !m.is_empty()
                                    && !m.contains('\n')
                                    && elbow_cli::error::exit_code(e.kind) == 2,
                                "{kind}: bad error {m:?} (exit {}) on:\n{text}",
                                elbow_cli::error::exit_code(e.kind)
                            );
                        }
                        Ok(None) => {}
                    }
                }
            });
        }
    });
}

// ---- The named input-strictness cases of issue 9 ----

/// Run in `dir`, expect exit 2 and one line on stderr naming no internal type; return it.
fn input_error(dir: &Path, args: &[&str]) -> String {
    let out = elbow_in(dir, args);
    let err = String::from_utf8_lossy(&out.stderr).to_string();
    assert_eq!(out.status.code(), Some(2), "{args:?}: {err}");
    assert_eq!(err.trim_end().lines().count(), 1, "{args:?}: {err:?}");
    assert!(out.stdout.is_empty(), "{args:?}: {:?}", out.stdout);
    for internal in [
        "Gain2", "i128", "i64", "u64", "f64", "usize", "Spanned", "Vec<", "toml::",
    ] {
        assert!(!err.contains(internal), "{args:?} names {internal}: {err}");
    }
    err
}

#[test]
fn a_two_vector_with_three_numbers_is_an_error() {
    let dir = fresh_dir("named-vectors");
    std::fs::write(
        dir.join("arm.toml"),
        "friction = [1, 2, 3]\n[link1]\nmass = 1.0\nlength = 1.0\n[link2]\nmass = 0.8\nlength = 0.7\n",
    )
    .unwrap();
    let err = input_error(&dir, &["info", "--arm", "arm.toml"]);
    assert!(
        err.contains("arm.toml:1:") && err.contains("3 numbers"),
        "{err}"
    );
    let sc = shipped("wall-push.toml").replace("point = [1.2, 0.0]", "point = [1.2, 0.0, 5.0]");
    std::fs::write(dir.join("s.toml"), sc).unwrap();
    let err = input_error(&dir, &["simulate", "s.toml", "--out", "o", "--no-plots"]);
    assert!(
        err.contains("s.toml:") && err.contains("3 numbers"),
        "{err}"
    );
    assert!(!dir.join("o").exists(), "nothing written for bad input");
    let sc = shipped("passive-swing.toml").replace("q = [0.0, 1.2]", "q = [0.0]");
    std::fs::write(dir.join("s.toml"), sc).unwrap();
    let err = input_error(&dir, &["simulate", "s.toml", "--out", "o", "--no-plots"]);
    assert!(err.contains("1 number"), "{err}");
}

#[test]
fn results_that_overflow_are_errors_naming_the_input() {
    let dir = fresh_dir("named-overflow");
    for (args, named) in [
        (&["fk", "1e308", "1e308"][..], "'1e308'"),
        (&["fk", "1e308", "1e308", "--json"], "'1e308'"),
        (
            &["dynamics", "0.3", "0.4", "1e200", "1", "--json"],
            "dynamics 0.3 0.4 1e200",
        ),
        (
            &["dynamics", "0.3", "0.4", "1", "-1", "--tau", "1", "-1e308"],
            "-1e308",
        ),
        (
            &["draw", "pose", "1e308", "1e308", "--out", "p.svg"],
            "1e308",
        ),
    ] {
        let err = input_error(&dir, args);
        let shown = named
            .replace("1e308", "1000000000000000")
            .replace("1e200", "1000000000");
        assert!(
            err.contains(named) || err.contains(&shown[..shown.len().min(20)]),
            "{args:?}: names the input: {err}"
        );
        // An angle too large to carry a position on the circle is refused as typed (issue
        // 18, item 10); a rate or torque that overflows the result is refused after.
        assert!(
            err.contains("overflow") || err.contains("carries no precision"),
            "{err}"
        );
    }
    // Poses whose angles carry no precision (nor drawable arcs) are refused by name.
    for args in [
        &["draw", "pose", "0.3", "1e308", "--out", "p.svg"][..],
        &["draw", "fbd", "1e308", "0.3", "--out", "p.svg"],
    ] {
        let err = input_error(&dir, args);
        assert!(
            err.contains("1e308") && err.contains("carries no precision"),
            "{err}"
        );
    }
    assert!(!dir.join("p.svg").exists());
    // Large but harmless inputs still work: rates, and angles up to 1e6.
    let out = elbow_in(&dir, &["jacobian", "1e6", "1", "--json"]);
    assert!(out.status.success());
    assert!(output_problems(&out, false).is_empty());
    let out = elbow_in(&dir, &["dynamics", "0.3", "0.4", "1e100", "1", "--json"]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
}

/// Issue 18, item 10: `fk 1e17 3` answered as if q2 were 0 (q1 + q2 rounds to q1), and
/// `jacobian 1e300 1e20 --json` said det 0, manipulability 0.645 and singular false at
/// once. Angles whose f64 spacing exceeds a position on the circle are refused as typed,
/// for every command that takes a pose, in radians and in degrees.
#[test]
fn angles_that_carry_no_precision_are_refused() {
    let dir = fresh_dir("angle-precision");
    for args in [
        &["fk", "1e17", "3"][..],
        &["fk", "0.3", "-1e17", "--json"],
        &["jacobian", "1e300", "1e20", "--json"],
        &["statics", "2e6", "0.5", "--force", "1", "0"],
        &["dynamics", "0.3", "1e9", "0", "0"],
        &["fk", "1e7", "0", "--deg"],
        &["draw", "workspace", "--pose", "1e10", "0", "--out", "w.svg"],
    ] {
        let err = input_error(&dir, args);
        assert!(err.contains("carries no precision"), "{args:?}: {err}");
        assert!(
            err.contains("wrap it into"),
            "{args:?} says what to do: {err}"
        );
        assert_eq!(err.trim_end().lines().count(), 1, "{err}");
    }
    assert!(!dir.join("w.svg").exists());
    // At the bound, and in degrees at the bound, the pose is computed and agrees with the
    // wrapped angle to the precision the bound keeps (spacing 1.2e-10 at 1e6).
    let tip = |args: &[&str]| -> [f64; 2] {
        let out = elbow_in(&dir, args);
        assert!(
            out.status.success(),
            "{args:?}: {}",
            String::from_utf8_lossy(&out.stderr)
        );
        let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
        [v["tip"][0].as_f64().unwrap(), v["tip"][1].as_f64().unwrap()]
    };
    let big = tip(&["fk", "1000000", "3", "--json"]);
    let wrapped = 1e6 % (2.0 * std::f64::consts::PI);
    let small = tip(&["fk", &wrapped.to_string(), "3", "--json"]);
    for k in 0..2 {
        assert!((big[k] - small[k]).abs() < 1e-8, "{big:?} vs {small:?}");
    }
}

#[test]
fn ik_near_is_in_range_and_reaches_the_target_whatever_the_reference() {
    let dir = fresh_dir("named-ik-near");
    let arm = elbow::Arm::default();
    let pi = std::f64::consts::PI;
    let refs = [
        ["0", "0"],
        ["100", "100"],
        ["1e300", "-1e300"],
        ["-1e15", "7"],
        ["3.141592653589793", "-3.141592653589793"],
        ["-1e308", "1e308"],
        ["-0", "5e-324"],
    ];
    for target in [[1.0, 0.5], [0.3, -1.2], [-1.5, 0.1], [1.7, 0.0]] {
        for r in refs {
            let (x, y) = (target[0].to_string(), target[1].to_string());
            let out = elbow_in(&dir, &["ik", &x, &y, "--near", r[0], r[1], "--json"]);
            let err = String::from_utf8_lossy(&out.stderr);
            assert!(out.status.success(), "{target:?} near {r:?}: {err}");
            assert!(
                output_problems(&out, false).is_empty(),
                "{:?}",
                output_problems(&out, false)
            );
            let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
            let q = &v["solutions"][0]["q"];
            let q = [q[0].as_f64().unwrap(), q[1].as_f64().unwrap()];
            assert!(
                q.iter().all(|a| *a > -pi && *a <= pi),
                "{target:?} near {r:?}: q = {q:?} is outside (-pi, pi]"
            );
            let tip = elbow::forward_kinematics(&arm, q).tip;
            assert!(
                (tip[0] - target[0]).hypot(tip[1] - target[1]) < 1e-9,
                "{target:?} near {r:?}: q = {q:?} reaches {tip:?}"
            );
        }
    }
    // A reference picks the nearer branch (a normal reference still matters).
    let up = elbow_in(&dir, &["ik", "1.0", "0.5", "--branch", "up", "--json"]);
    let near = elbow_in(
        &dir,
        &["ik", "1.0", "0.5", "--near", "1.5", "-1.5", "--json"],
    );
    let a: serde_json::Value = serde_json::from_slice(&up.stdout).unwrap();
    let b: serde_json::Value = serde_json::from_slice(&near.stdout).unwrap();
    assert_eq!(a["solutions"][0], b["solutions"][0]);
}

#[test]
fn negative_option_values_say_must_be_at_least_one() {
    let dir = fresh_dir("named-negative");
    std::fs::write(
        dir.join("s.toml"),
        short(&shipped("passive-swing.toml"), "0.05"),
    )
    .unwrap();
    for args in [
        &["sweep", "x.toml", "--threads", "-1"][..],
        &["sweep", "x.toml", "--threads", "0"],
        &["simulate", "s.toml", "--record-every", "-1"],
        &["simulate", "s.toml", "--record-every", "0"],
    ] {
        let err = input_error(&dir, args);
        assert!(err.contains("must be >= 1"), "{args:?}: {err}");
    }
    assert!(!dir.join("out").exists());
}

#[test]
fn misspelt_keys_get_the_nearest_one() {
    let dir = fresh_dir("named-misspelt");
    let cases = [
        (
            "s.toml",
            shipped("spring-damped.toml").replace("damping = 20.0", "dampin = 20.0"),
            "damping",
        ),
        (
            "s.toml",
            shipped("passive-swing.toml").replace("duration = 10.0", "duraton = 10.0"),
            "duration",
        ),
        (
            "s.toml",
            shipped("wall-push.toml").replace("stiffness = 1e5", "stifness = 1e5"),
            "stiffness",
        ),
        (
            "arm.toml",
            "[link1]\nmas = 1.0\nlength = 1.0\n[link2]\nmass = 0.8\nlength = 0.7\n".to_string(),
            "mass",
        ),
        (
            "spec.toml",
            "scenaro = \"s.toml\"\n[[vary]]\nkey = \"duration\"\nvalues = [1.0]\n".to_string(),
            "scenario",
        ),
    ];
    for (file, text, want) in cases {
        std::fs::write(dir.join(file), &text).unwrap();
        let args: &[&str] = match file {
            "arm.toml" => &["info", "--arm", "arm.toml"],
            "spec.toml" => &["sweep", "spec.toml", "--out", "o.csv"],
            _ => &["simulate", "s.toml", "--out", "o", "--no-plots"],
        };
        let err = input_error(&dir, args);
        let hint = err.split_once("did you mean ").map(|(_, h)| h);
        assert!(
            hint.is_some_and(|h| h.trim_start_matches(['`', '"']).starts_with(want)),
            "{file}: suggests {want}: {err}"
        );
        assert!(
            err.contains(&format!("{file}:")),
            "points into the file: {err}"
        );
    }
}

#[test]
fn an_arm_path_in_a_scenario_is_relative_to_the_scenario_only() {
    let dir = fresh_dir("named-arm-path");
    let sub = dir.join("scenarios");
    std::fs::create_dir_all(&sub).unwrap();
    let sc = format!(
        "arm = \"myarm.toml\"\n{}",
        short(&shipped("passive-swing.toml"), "0.05")
    );
    std::fs::write(sub.join("s.toml"), &sc).unwrap();
    // The arm file in the current folder, not beside the scenario: no silent fallback.
    std::fs::write(dir.join("myarm.toml"), ARMS[1]).unwrap();
    let err = input_error(
        &dir,
        &["simulate", "scenarios/s.toml", "--out", "o", "--no-plots"],
    );
    assert!(
        err.contains("given in the scenario") && err.contains("relative to the scenario file"),
        "{err}"
    );
    assert!(
        !err.contains("--arm"),
        "it came from the scenario, not --arm: {err}"
    );
    // Beside the scenario, it is found from any folder.
    std::fs::write(sub.join("myarm.toml"), ARMS[0]).unwrap();
    std::fs::remove_file(dir.join("myarm.toml")).unwrap();
    let elsewhere = fresh_dir("named-arm-path-elsewhere");
    let out = elbow_in(
        &elsewhere,
        &[
            "simulate",
            s(&sub.join("s.toml")),
            "--out",
            "o",
            "--no-plots",
            "--json",
        ],
    );
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
}

#[test]
fn endless_and_huge_inputs_are_refused_quickly() {
    let dir = fresh_dir("named-bounded");
    let big = dir.join("big.toml");
    std::fs::write(&big, "# padding\n".repeat(1 << 20)).unwrap();
    for args in [
        &["info", "--arm", "/dev/zero"][..],
        &["simulate", "/dev/zero", "--out", "o"],
        &["sweep", "/dev/zero", "--out", "o.csv"],
        &["info", "--arm", "big.toml"],
        &["simulate", "big.toml", "--out", "o"],
    ] {
        let err = input_error(&dir, args);
        assert!(
            err.contains("MiB") || err.contains("UTF-8"),
            "{args:?}: {err}"
        );
    }
    let err = input_error(&dir, &["simulate", ".", "--out", "o"]);
    assert!(err.contains("directory"), "{err}");
    assert!(!dir.join("o").exists() && !dir.join("o.csv").exists());
}

#[test]
fn no_output_says_minus_zero() {
    let dir = fresh_dir("named-minus-zero");
    std::fs::write(
        dir.join("arm.toml"),
        "gravity = -0.0\nfriction = [-0.0, -0.0]\n[link1]\nmass = 1.0\nlength = 1.0\ncom = -0.0\n[link2]\nmass = 0.8\nlength = 0.7\n",
    )
    .unwrap();
    let minus_zero = |text: &str| {
        text.split(|c: char| !(c.is_ascii_alphanumeric() || c == '-' || c == '.'))
            .any(|w| w == "-0" || w == "-0.0")
    };
    for args in [
        &["info", "--arm", "arm.toml"][..],
        &["info", "--arm", "arm.toml", "--json"],
        &["export", "urdf", "--arm", "arm.toml"],
        &["export", "mjcf", "--arm", "arm.toml"],
        &["fk", "-0", "-0", "--arm", "arm.toml"],
        &["fk", "-0", "-0", "--arm", "arm.toml", "--json"],
        &["dynamics", "-0", "-0", "-0", "-0", "--arm", "arm.toml"],
        &[
            "statics", "-0", "-0", "--force", "-0", "-0", "--arm", "arm.toml", "--json",
        ],
    ] {
        let out = elbow_in(&dir, args);
        assert!(out.status.success(), "{args:?}: {out:?}");
        let text = String::from_utf8_lossy(&out.stdout);
        assert!(!minus_zero(&text), "{args:?} says -0:\n{text}");
    }
}

#[test]
fn an_arm_whose_values_overflow_together_is_refused() {
    let dir = fresh_dir("named-arm-overflow");
    let arm = |link1: &str| format!("[link1]\n{link1}\n[link2]\nmass = 0.8\nlength = 0.7\n");
    for (file, link1, needle) in [
        (
            "a.toml",
            "mass = 1e308\nlength = 1e308",
            "a.toml:2:8: link1.mass = 1e308",
        ),
        (
            "b.toml",
            "mass = 1e308\nlength = 0.7",
            "b.toml: the arm's masses",
        ),
        (
            "c.toml",
            "mass = 1.0\nlength = 1e200",
            "c.toml:2:8: link1.mass = 1 with length = 1e200",
        ),
        (
            "d.toml",
            "mass = 1.0\nlength = 1e200\ninertia = 0.1",
            "d.toml: the arm's masses",
        ),
    ] {
        std::fs::write(dir.join(file), arm(link1)).unwrap();
        for args in [
            &["info", "--arm", file][..],
            &["dynamics", "0.3", "0.2", "1", "-1", "--arm", file, "--json"],
        ] {
            let err = input_error(&dir, args);
            assert!(err.contains(needle), "{args:?}: {err}");
        }
    }
}
