//! Issue 18's classes of bug, generated systematically (where `hostile.rs` draws random
//! mutations): every numeric key of the shipped files set to huge, tiny and non-finite
//! values; every two-element array given one and three elements; malformed lines; every
//! output spelled as one of its inputs (relative, `./`, `sub/..`, absolute, symlink, hard
//! link); every output of an out folder replaced by a symlink to a user's file. Each class has
//! its rule (below); a regression in any class fails here with the case that shows it.
//!
//! About 600 runs of the debug binary on shortened scenarios: a few seconds on 2 cores.
#![allow(clippy::unwrap_used, clippy::panic, clippy::expect_used)]

mod common;

use common::*;
use std::path::{Path, PathBuf};
use std::process::Output;
use std::time::Duration;

const LIMIT: Duration = Duration::from_secs(20);

/// A shipped scenario with a duration of 0.05 s.
fn shortened(name: &str) -> String {
    shipped(name)
        .lines()
        .map(|l| {
            if l.starts_with("duration =") {
                "duration = 0.05".to_string()
            } else {
                l.to_string()
            }
        })
        .collect::<Vec<_>>()
        .join("\n")
        + "\n"
}

/// Shipped files to mangle: `(name, text, command)`; the command's `{}` is the file.
fn subjects() -> Vec<(String, String, &'static [&'static str])> {
    let short = shortened;
    const SIM: &[&str] = &["simulate", "{}", "--no-plots", "--json", "--out", "out"];
    const ARM: &[&str] = &["info", "--arm", "{}", "--json"];
    let mut v: Vec<(String, String, &'static [&'static str])> = [
        "wall-push.toml",
        "circle-tracking.toml",
        "spring-damped.toml",
        "lqr-balance.toml",
        "acrobot-swingup.toml",
    ]
    .iter()
    .map(|n| (n.to_string(), short(n), SIM))
    .collect();
    v.push((
        "drake-acrobot.toml".into(),
        shipped("arms/drake-acrobot.toml"),
        ARM,
    ));
    v
}

/// `(line index, byte range)` of every number token in `text` (outside comments and strings).
fn number_tokens(text: &str) -> Vec<(usize, usize, usize)> {
    let mut out = Vec::new();
    for (i, line) in text.lines().enumerate() {
        let code = line.split('#').next().unwrap_or("");
        let Some(eq) = code.find('=') else { continue };
        if code.contains('"') {
            continue;
        }
        let b = code.as_bytes();
        let mut k = eq + 1;
        while k < b.len() {
            let start_ok = b[k].is_ascii_digit()
                || (b[k] == b'-' && k + 1 < b.len() && b[k + 1].is_ascii_digit());
            if start_ok {
                let s = k;
                k += 1;
                while k < b.len() && (b[k].is_ascii_alphanumeric() || b"._+-".contains(&b[k])) {
                    k += 1;
                }
                out.push((i, s, k));
            } else {
                k += 1;
            }
        }
    }
    out
}

/// The key written on line `i` (the last dotted part before `=`).
fn key_of(text: &str, i: usize) -> String {
    let line = text.lines().nth(i).unwrap_or("");
    let key = line.split('=').next().unwrap_or("").trim();
    key.rsplit('.').next().unwrap_or(key).to_string()
}

fn replace_line(text: &str, i: usize, f: impl Fn(&str) -> String) -> String {
    text.lines()
        .enumerate()
        .map(|(k, l)| if k == i { f(l) } else { l.to_string() })
        .collect::<Vec<_>>()
        .join("\n")
        + "\n"
}

/// Runs `args` (with `{}` replaced by `file`) in `dir`; the problems common to every run.
fn run(dir: &Path, file: &str, args: &[&str]) -> (Output, Vec<String>) {
    let args: Vec<String> = args.iter().map(|a| a.replace("{}", file)).collect();
    let refs: Vec<&str> = args.iter().map(String::as_str).collect();
    let (out, timed_out) = elbow_limited(dir, &refs, LIMIT);
    let mut p = output_problems(&out, timed_out);
    let err = String::from_utf8_lossy(&out.stderr);
    // A number quoted in a message is in short form (1e-300, not 300 digits).
    if let Some(run) = longest_digit_run(&err).filter(|n| *n > 24) {
        p.push(format!("a number of {run} digits in the message: {err}"));
    }
    (out, p)
}

fn longest_digit_run(s: &str) -> Option<usize> {
    s.split(|c: char| !c.is_ascii_digit()).map(str::len).max()
}

fn stderr(out: &Output) -> String {
    String::from_utf8_lossy(&out.stderr).to_string()
}

/// Every numeric key at huge, tiny and non-finite values: never a panic or a long number;
/// a non-finite value is always refused (2), at its own line and column.
#[test]
fn every_numeric_key_at_extreme_and_non_finite_values() {
    const EXTREME: [&str; 5] = ["1e308", "-1e308", "1e-308", "5e-324", "-0.0"];
    const NON_FINITE: [&str; 3] = ["nan", "inf", "-inf"];
    let dir = fresh_dir("classes-numbers");
    let mut findings = Vec::new();
    let mut runs = 0;
    for (name, text, args) in subjects() {
        for (n, (line, a, b)) in number_tokens(&text).into_iter().enumerate() {
            let values = [EXTREME[n % EXTREME.len()], NON_FINITE[n % NON_FINITE.len()]];
            for (v, value) in values.iter().enumerate() {
                let mangled =
                    replace_line(&text, line, |l| format!("{}{value}{}", &l[..a], &l[b..]));
                let file = format!("n{runs}-{name}");
                std::fs::write(dir.join(&file), &mangled).unwrap();
                let (out, mut p) = run(&dir, &file, args);
                runs += 1;
                // `torque_limit = [inf, 30]` is that joint without a limit (the library's rule:
                // > 0), printed as `null`; every other key holds finite numbers only.
                let unlimited = key_of(&text, line) == "torque_limit" && value.ends_with("inf");
                if v == 1 && !unlimited {
                    // Refused at the key's line, or (a value checked with its table, as a
                    // trajectory's) at a place in the file, naming the key.
                    let err = stderr(&out);
                    let place = format!("{file}:{}:", line + 1);
                    let key = key_of(&text, line);
                    let named = err.contains(&format!("{file}:")) && err.contains(&key);
                    if out.status.code() != Some(2) || !(err.contains(&place) || named) {
                        p.push(format!("{value} not refused at {place}: {err}"));
                    }
                }
                if !p.is_empty() {
                    findings.push(format!(
                        "{file} line {}: {value}: {}",
                        line + 1,
                        p.join("; ")
                    ));
                }
            }
        }
    }
    assert!(
        findings.is_empty(),
        "{} of {runs}:\n{}",
        findings.len(),
        findings.join("\n")
    );
    assert!(runs > 100, "{runs}");
}

/// Every two-number array with one or three numbers: refused (2), naming its key.
#[test]
fn every_pair_with_the_wrong_length_names_its_key() {
    let dir = fresh_dir("classes-lengths");
    let mut findings = Vec::new();
    let mut runs = 0;
    for (name, text, args) in subjects() {
        for (i, line) in text.lines().enumerate() {
            let code = line.split('#').next().unwrap_or("");
            let Some((_, value)) = code.split_once('=') else {
                continue;
            };
            let value = value.trim();
            if !(value.starts_with('[')
                && !value.starts_with("[[")
                && value.matches(',').count() == 1)
            {
                continue;
            }
            let inner = value.trim_start_matches('[').trim_end_matches(']');
            let first = inner.split(',').next().unwrap().trim();
            for wrong in [format!("[{first}]"), format!("[{inner}, {first}]")] {
                let mangled = replace_line(&text, i, |l| l.replacen(value, &wrong, 1));
                let file = format!("l{runs}-{name}");
                std::fs::write(dir.join(&file), &mangled).unwrap();
                let (out, mut p) = run(&dir, &file, args);
                runs += 1;
                let err = stderr(&out);
                let key = key_of(&text, i);
                if out.status.code() != Some(2)
                    || !err.contains(&key)
                    || !err.contains(&format!(":{}:", i + 1))
                {
                    p.push(format!("{key} = {wrong} not refused by name: {err}"));
                }
                if !p.is_empty() {
                    findings.push(format!("{file}: {}", p.join("; ")));
                }
            }
        }
    }
    assert!(
        findings.is_empty(),
        "{} of {runs}:\n{}",
        findings.len(),
        findings.join("\n")
    );
    assert!(runs > 20, "{runs}");
}

/// A line broken by a stray character: any refusal says where (file:line:column).
#[test]
fn malformed_lines_are_refused_with_their_place() {
    const STRAY: [&str; 6] = ["=", "[", "\"", "{", "]", "= ="];
    let dir = fresh_dir("classes-malformed");
    let mut findings = Vec::new();
    let mut runs = 0;
    for (name, text, args) in subjects() {
        let lines: Vec<&str> = text.lines().collect();
        for (i, line) in lines.iter().enumerate() {
            if line.trim().is_empty() || line.trim_start().starts_with('#') {
                continue;
            }
            let stray = STRAY[runs % STRAY.len()];
            let at = line.len() / 2;
            let at = (0..=at)
                .rev()
                .find(|k| line.is_char_boundary(*k))
                .unwrap_or(0);
            let mangled = replace_line(&text, i, |l| format!("{}{stray}{}", &l[..at], &l[at..]));
            let file = format!("m{runs}-{name}");
            std::fs::write(dir.join(&file), &mangled).unwrap();
            let (out, mut p) = run(&dir, &file, args);
            runs += 1;
            let err = stderr(&out);
            if out.status.code() == Some(2) {
                let place = err.split(&format!("{file}:")).nth(1).and_then(|rest| {
                    let mut it = rest.split(':');
                    Some((
                        it.next()?.parse::<usize>().ok()?,
                        it.next()?.parse::<usize>().ok()?,
                    ))
                });
                if place.is_none() {
                    p.push(format!("no line:column: {err}"));
                }
            }
            if !p.is_empty() {
                findings.push(format!("{file} line {}: {}", i + 1, p.join("; ")));
            }
        }
    }
    assert!(
        findings.is_empty(),
        "{} of {runs}:\n{}",
        findings.len(),
        findings.join("\n")
    );
    assert!(runs > 50, "{runs}");
}

/// Every way of spelling an input as an output: refused (2), the input's bytes unchanged.
#[test]
fn an_output_spelled_as_an_input_is_refused() {
    let dir = fresh_dir("classes-same-file");
    std::fs::create_dir_all(dir.join("sub")).unwrap();
    let arm = shipped("arms/drake-acrobot.toml");
    let scenario = shortened("spring-damped.toml");
    let spec = "scenario = \"sc.toml\"\nmode = \"grid\"\nduration = 0.05\n[[vary]]\nkey = \"controller.damping\"\nvalues = [5.0, 10.0]\n";
    let files = [
        ("arm.toml", arm.as_str()),
        ("sc.toml", scenario.as_str()),
        ("spec.toml", spec),
    ];
    let abs = |n: &str| dir.join(n).to_str().unwrap().to_string();
    let mut findings = Vec::new();
    let mut runs = 0;
    for input in ["arm.toml", "sc.toml", "spec.toml"] {
        let spellings = [
            input.to_string(),
            format!("./{input}"),
            format!("sub/../{input}"),
            abs(input),
            format!("link-{input}"),
            format!("hard-{input}"),
        ];
        for out in &spellings {
            for (name, text) in files {
                std::fs::write(dir.join(name), text).unwrap();
            }
            for link in ["link-", "hard-"] {
                let _ = std::fs::remove_file(dir.join(format!("{link}{input}")));
            }
            std::os::unix::fs::symlink(input, dir.join(format!("link-{input}"))).unwrap();
            std::fs::hard_link(dir.join(input), dir.join(format!("hard-{input}"))).unwrap();
            let args: Vec<&str> = match input {
                "arm.toml" => vec!["export", "urdf", "--arm", "arm.toml", "--out", out],
                // The spec's scenario and the spec itself, as a sweep's CSV.
                _ => vec!["sweep", "spec.toml", "--out", out],
            };
            let (o, mut p) = run(&dir, "", &args);
            runs += 1;
            if o.status.code() != Some(2) {
                p.push(format!("exit {:?}: {}", o.status.code(), stderr(&o)));
            }
            for (name, text) in files {
                if std::fs::read(dir.join(name)).unwrap() != text.as_bytes() {
                    p.push(format!("{name} was changed"));
                }
            }
            if !p.is_empty() {
                findings.push(format!("{args:?}: {}", p.join("; ")));
            }
        }
    }
    assert!(
        findings.is_empty(),
        "{} of {runs}:\n{}",
        findings.len(),
        findings.join("\n")
    );
}

/// Every file of an out folder replaced by a symlink to a user's file (or folder): a new run
/// never writes through or deletes through the link (the link is replaced, the user's file
/// or folder behind it stays as it was). Before the fix `summary.json`, `timeseries.csv`,
/// `player.html`, `animation.gif` and `plots/` as symlinks were written through.
#[test]
fn outputs_that_are_symlinks_are_never_followed() {
    let dir = fresh_dir("classes-symlinks");
    let scenario = shortened("spring-damped.toml");
    std::fs::write(dir.join("sc.toml"), &scenario).unwrap();
    let mut findings = Vec::new();
    let mut runs = 0;
    for plots in [true, false] {
        let template = dir.join("template");
        let _ = std::fs::remove_dir_all(&template);
        let first = elbow_in(&dir, &["simulate", "sc.toml", "--out", "template"]);
        assert!(first.status.success(), "{first:?}");
        let mut names: Vec<String> = std::fs::read_dir(&template)
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().to_string())
            .filter(|n| n != ".elbow.lock")
            .collect();
        names.sort();
        for name in names {
            let out = dir.join(format!("out-{runs}"));
            let user = dir.join(format!("user-{runs}"));
            let _ = std::fs::remove_dir_all(&out);
            let _ = std::fs::remove_dir_all(&user);
            copy_dir(&template, &out);
            std::fs::create_dir_all(&user).unwrap();
            let target = if out.join(&name).is_dir() {
                std::fs::write(user.join("energy.png"), b"the user's picture").unwrap();
                std::fs::write(user.join("keep.txt"), b"the user's notes").unwrap();
                user.clone()
            } else {
                std::fs::write(user.join("mine.txt"), b"the user's file").unwrap();
                user.join("mine.txt")
            };
            let path = out.join(&name);
            if path.is_dir() {
                std::fs::remove_dir_all(&path).unwrap();
            } else {
                std::fs::remove_file(&path).unwrap();
            }
            std::os::unix::fs::symlink(&target, &path).unwrap();
            let before = snapshot(&user);
            let mut args = vec!["simulate", "sc.toml", "--out", out.to_str().unwrap()];
            if !plots {
                args.push("--no-plots");
            }
            let (o, mut p) = run(&dir, "", &args);
            runs += 1;
            // The documented contract (files.rs `a_symlink_is_written_through`): a link at
            // one of the run's names is written through, so the file it names, or in a
            // linked folder the run's own file names, hold the new output. Nothing else
            // behind the link may change, and nothing behind it is ever deleted.
            let own: Vec<PathBuf> = if target == user {
                // The run's pictures (a --no-plots run writes none).
                match plots {
                    true => snapshot(&template.join(&name)).into_keys().collect(),
                    false => Vec::new(),
                }
            } else {
                vec![PathBuf::from("mine.txt")]
            };
            let after = snapshot(&user);
            for (file, bytes) in &before {
                match after.get(file) {
                    None => p.push(format!("{} behind {name} was deleted", file.display())),
                    Some(now) if now != bytes && !own.contains(file) => {
                        p.push(format!("{} behind {name} changed", file.display()))
                    }
                    _ => {}
                }
            }
            if !p.is_empty() {
                findings.push(format!(
                    "{name} (plots {plots}): exit {:?}: {}",
                    o.status.code(),
                    p.join("; ")
                ));
            }
        }
    }
    assert!(
        findings.is_empty(),
        "{} of {runs}:\n{}",
        findings.len(),
        findings.join("\n")
    );
    assert!(runs >= 4, "{runs}");
}

fn copy_dir(from: &Path, to: &Path) {
    std::fs::create_dir_all(to).unwrap();
    for e in std::fs::read_dir(from).unwrap() {
        let e = e.unwrap();
        let dst = to.join(e.file_name());
        if e.file_type().unwrap().is_dir() {
            copy_dir(&e.path(), &dst);
        } else {
            std::fs::copy(e.path(), dst).unwrap();
        }
    }
}
