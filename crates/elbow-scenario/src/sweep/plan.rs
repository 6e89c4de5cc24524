//! Stage 1 of a sweep: the spec, its axes and the numbering of its points.

use crate::arm::arm_table;
use crate::error::{Error, Result};
use crate::scenario::{self, Inputs, Scenario};
use crate::source::{FileSystem, Source};
use crate::text::{line_col, num, toml_error, Pair};
use serde::Deserialize;
use std::ops::Range;
use std::path::{Path, PathBuf};
use std::sync::Arc;
use toml::Spanned;

/// The most points one sweep may have (all shards together).
pub const MAX_POINTS: u64 = 100_000_000;

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct Vary {
    key: Spanned<String>,
    values: Option<Vec<toml::Value>>,
    range: Option<Spanned<Pair>>,
    steps: Option<Spanned<i64>>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct SweepSpec {
    scenario: Spanned<String>,
    mode: Option<Spanned<String>>,
    samples: Option<Spanned<i64>>,
    seed: Option<Spanned<i64>>,
    duration: Option<Spanned<f64>>,
    vary: Vec<Spanned<Vary>>,
}

/// The point `i / n` of the way from `lo` to `hi`, finite for any finite ends (`hi − lo`
/// overflows for a range like `[-1e308, 1e308]`).
fn lerp(lo: f64, hi: f64, i: f64, n: f64) -> f64 {
    let v = lo + (hi - lo) * i / n;
    if v.is_finite() {
        v
    } else {
        let f = i / n;
        lo * (1.0 - f) + hi * f
    }
}

/// One axis of a grid: explicit values, or `steps` evenly spaced ones over a range
/// (computed on demand, never stored).
#[derive(Debug)]
enum Axis {
    Values(Vec<toml::Value>),
    Range { lo: f64, hi: f64, steps: u64 },
}

impl Axis {
    fn len(&self) -> u64 {
        match self {
            Axis::Values(v) => v.len() as u64,
            Axis::Range { steps, .. } => *steps,
        }
    }
    fn value(&self, i: u64) -> toml::Value {
        match self {
            Axis::Values(v) => v[i as usize].clone(),
            Axis::Range { lo, hi, steps } => toml::Value::Float(if *steps == 1 {
                *lo
            } else {
                lerp(*lo, *hi, i as f64, (steps - 1) as f64)
            }),
        }
    }
}

/// A sweep, read and checked: its keys, how to make point `i`, and how many there are.
pub struct Plan {
    /// The spec's name as given (for messages).
    pub name: String,
    /// The varied keys, in the spec's order (the CSV's columns after `index`).
    pub keys: Vec<String>,
    /// All points of all shards.
    pub total: u64,
    axes: Vec<Axis>,
    /// With `mode = "random"`: one range per key.
    ranges: Option<Vec<[f64; 2]>>,
    seed: u64,
    base: toml::Table,
    scenario_dir: PathBuf,
    varies_arm: bool,
    arm_override: Option<elbow::Arm>,
    /// Where an `arm = "FILE"` of the scenario is read from, point by point.
    source: Arc<dyn Source>,
}

/// `--shard K/N` → `(K − 1, N)`.
pub fn parse_shard(s: &str) -> Result<(u64, u64)> {
    let parsed = s
        .split_once('/')
        .and_then(|(k, n)| Some((k.trim().parse::<u64>().ok()?, n.trim().parse::<u64>().ok()?)));
    match parsed {
        Some((k, n)) if n >= 1 && (1..=n).contains(&k) => Ok((k - 1, n)),
        _ => Err(Error::input(format!(
            "--shard {s}: write K/N with 1 <= K <= N, e.g. 2/8"
        ))),
    }
}

/// The shard a Slurm job array assigns: task `SLURM_ARRAY_TASK_ID` of the tasks
/// `MIN, MIN + STEP, ..., MAX` (`SLURM_ARRAY_TASK_MIN`, `_STEP`, default 1, `_MAX`), or
/// `SLURM_ARRAY_TASK_COUNT` of them: shard `k = (ID − MIN) / STEP` of `N = COUNT`
/// (or `(MAX − MIN) / STEP + 1`). `--array=1-7:2` runs tasks 1, 3, 5, 7 as shards 1/4 to 4/4.
pub fn slurm_shard() -> Result<Option<(u64, u64)>> {
    let var = |name: &str| -> Result<Option<u64>> {
        match std::env::var(name) {
            Err(_) => Ok(None),
            Ok(v) => v.trim().parse::<u64>().map(Some).map_err(|_| {
                Error::input(format!(
                    "{name}={v} is not a whole number; unset it or give --shard K/N"
                ))
            }),
        }
    };
    let Some(id) = var("SLURM_ARRAY_TASK_ID")? else {
        return Ok(None);
    };
    let min = var("SLURM_ARRAY_TASK_MIN")?.unwrap_or(0);
    let step = match var("SLURM_ARRAY_TASK_STEP")? {
        None => 1,
        Some(0) => {
            return Err(Error::input(
                "SLURM_ARRAY_TASK_STEP=0 is not a step; unset it or give --shard K/N",
            ))
        }
        Some(s) => s,
    };
    let count = match (var("SLURM_ARRAY_TASK_COUNT")?, var("SLURM_ARRAY_TASK_MAX")?) {
        (Some(c), _) => c,
        (None, Some(max)) if max >= min => (max - min) / step + 1,
        _ => {
            return Err(Error::input(
                "SLURM_ARRAY_TASK_ID is set but neither SLURM_ARRAY_TASK_COUNT nor SLURM_ARRAY_TASK_MAX is; give --shard K/N",
            ))
        }
    };
    let offset = id.checked_sub(min);
    match offset {
        Some(d) if d % step == 0 && d / step < count => Ok(Some((d / step, count))),
        _ => Err(Error::input(format!(
            "SLURM_ARRAY_TASK_ID={id} is not one of the array's {count} tasks from {min} in steps of {step} \
             (an array given as a list, e.g. --array=1,4,9, has no such rule); give --shard K/N"
        ))),
    }
}

/// Where a key points: table keys, then an optional array index, e.g. `initial.tip[0]`.
fn set(table: &mut toml::Table, key: &str, value: toml::Value) -> Result<(), String> {
    let (path, index) = match key.split_once('[') {
        Some((p, rest)) => {
            let i: usize = rest
                .strip_suffix(']')
                .and_then(|r| r.parse().ok())
                .ok_or_else(|| format!("bad index in key {key}: write e.g. initial.q[0]"))?;
            (p, Some(i))
        }
        None => (key, None),
    };
    let parts: Vec<&str> = path.split('.').collect();
    if parts.iter().any(|p| p.is_empty()) {
        return Err(format!(
            "key {key}: an empty part; write e.g. controller.kp"
        ));
    }
    let mut t = table;
    for p in &parts[..parts.len() - 1] {
        t = t
            .entry(p.to_string())
            .or_insert_with(|| toml::Value::Table(toml::Table::new()))
            .as_table_mut()
            .ok_or_else(|| format!("{key}: {p} is not a table in the scenario"))?;
    }
    let last = parts[parts.len() - 1];
    match index {
        None => {
            t.insert(last.to_string(), value);
        }
        Some(i) => {
            let arr = t
                .get_mut(last)
                .and_then(|v| v.as_array_mut())
                .ok_or_else(|| format!("{key}: the scenario has no array {path} to index"))?;
            let slot = arr
                .get_mut(i)
                .ok_or_else(|| format!("{key}: index {i} is past the end of {path}"))?;
            *slot = value;
        }
    }
    Ok(())
}

/// How a value is written in a CSV cell.
pub fn cell(v: &toml::Value) -> String {
    match v {
        toml::Value::Float(f) => num(*f),
        toml::Value::Integer(i) => format!("{i}"),
        other => crate::report::csv_text(&other.to_string()),
    }
}

/// The scenario a sweep varies, as read: its table (with the spec's `duration`), its name,
/// text and folder.
struct BaseScenario {
    table: toml::Table,
    name: String,
    text: String,
    dir: PathBuf,
}

/// Errors located in the spec text.
struct SpecText<'a> {
    name: &'a str,
    text: &'a str,
}

impl SpecText<'_> {
    fn at(&self, span: Range<usize>, msg: String) -> Error {
        let (l, c) = line_col(self.text, span.start);
        Error::input(format!("{}:{l}:{c}: {msg}", self.name))
    }
}

impl Plan {
    /// The study's fingerprint: 16 hex digits (FNV-1a, 64 bits) of everything that decides
    /// its rows: the varied keys and their values or ranges, the seed, the scenario after the
    /// spec's overrides, an `--arm` given on the command line, and the text of an arm file
    /// the scenario names. Two runs with the same fingerprint compute the same rows, so
    /// `--resume` and `sweep merge` refuse rows of another.
    pub fn fingerprint(&self) -> String {
        let mut text = format!(
            "{:?}\n{}\n{:?}\n{:?}\n{}\n{}\n{}\n{:?}\n",
            self.keys,
            self.total,
            self.axes,
            self.ranges,
            self.seed,
            self.base,
            self.varies_arm,
            self.arm_override
        );
        if let Some(toml::Value::String(file)) = self.base.get("arm") {
            let path = self.scenario_dir.join(file);
            if self.source.is_file(&path) {
                if let Ok(arm) = self.source.read(&path) {
                    text.push_str(&arm);
                }
            }
        }
        let hash = text.bytes().fold(0xcbf2_9ce4_8422_2325u64, |h, b| {
            (h ^ u64::from(b)).wrapping_mul(0x0000_0100_0000_01b3)
        });
        format!("{hash:016x}")
    }

    /// Read and check the spec file `spec_path` from the file system (see
    /// [`Plan::from_text`]). `arm` replaces the scenario's arm, as the command line's
    /// `--arm` does.
    pub fn read(spec_path: &Path, arm: Option<&elbow::Arm>) -> Result<Plan> {
        let text = FileSystem.read(spec_path)?;
        let base_dir = spec_path.parent().unwrap_or(Path::new(""));
        Plan::from_text(
            &spec_path.display().to_string(),
            &text,
            base_dir,
            arm,
            Arc::new(FileSystem),
        )
    }

    /// Read and check a spec from its text: every key, every axis, the point count; point 0
    /// is built to check that every key applies. `name` names the spec in messages
    /// (`NAME:LINE:COL: ...`); the spec's `scenario = "..."` is relative to `base_dir`, and
    /// it (and the scenario's `arm = "FILE"`) is read from `source`. `arm` replaces the
    /// scenario's arm (the command line's `--arm`).
    pub fn from_text(
        name: &str,
        text: &str,
        base_dir: &Path,
        arm: Option<&elbow::Arm>,
        source: Arc<dyn Source>,
    ) -> Result<Plan> {
        let spec: SweepSpec = toml::from_str(text).map_err(|e| toml_error(name, text, &e))?;
        let at = SpecText { name, text };
        let mut base = read_scenario(&spec, &at, base_dir, source.as_ref())?;
        let keys = varied_keys(&spec, &at)?;
        // Varying arm parameters needs the arm as an inline table: materialise a file, preset
        // or default arm from the values it resolves to.
        let arm_override = arm.cloned();
        let varies_arm = keys.iter().any(|k| k.starts_with("arm."));
        if varies_arm
            && (arm_override.is_some()
                || !matches!(base.table.get("arm"), Some(toml::Value::Table(_))))
        {
            let inputs = Inputs {
                source: source.as_ref(),
                base: &base.dir,
                arm_override: arm_override.as_ref(),
                default_arm: None,
            };
            let sc = scenario::parse(&base.name, &base.text, &inputs)?;
            base.table
                .insert("arm".into(), toml::Value::Table(arm_table(&sc.arm)));
        }
        let random = is_random(&spec, &at)?;
        let (axes, ranges) = axes(&spec, random, &at)?;
        let total = if random {
            random_total(&spec, &at)?
        } else {
            grid_total(&axes, name)?
        };
        let seed = match &spec.seed {
            None => 1,
            Some(s) => u64::try_from(*s.get_ref())
                .map_err(|_| at.at(s.span(), "seed must be a whole number >= 0".into()))?,
        };
        let plan = Plan {
            name: name.to_string(),
            keys,
            total,
            axes,
            ranges: random.then_some(ranges),
            seed,
            base: base.table,
            scenario_dir: base.dir,
            varies_arm,
            arm_override,
            source,
        };
        plan.check_keys_apply()?;
        Ok(plan)
    }

    /// Every key must apply: a spec whose points all fail to build (a misspelt key, a key
    /// of another controller) is refused before anything runs. One point whose *values*
    /// are invalid is not the spec's fault: it gets an `invalid` row, so the check passes
    /// as soon as one of the first points builds (a random sweep must not run or fail
    /// depending on where its seed puts point 0).
    fn check_keys_apply(&self) -> Result<()> {
        if self.total == 0 {
            return Ok(());
        }
        match self.build(0) {
            Err(e) if !(1..self.total.min(64)).any(|i| self.build(i).is_ok()) => {
                Err(Error::input(format!("{}: {}", self.name, e.message)))
            }
            _ => Ok(()),
        }
    }

    /// Point `index`'s values, one per key.
    pub fn values(&self, index: u64) -> Vec<toml::Value> {
        match &self.ranges {
            Some(ranges) => ranges
                .iter()
                .enumerate()
                .map(|(j, [lo, hi])| {
                    // A counter-based generator: point i's values do not depend on the shards.
                    let mut z =
                        self.seed ^ (index << 8 ^ j as u64).wrapping_mul(0x9E37_79B9_7F4A_7C15);
                    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
                    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
                    z ^= z >> 31;
                    let u = (z >> 11) as f64 / (1u64 << 53) as f64;
                    let v = lo + (hi - lo) * u;
                    toml::Value::Float(if v.is_finite() {
                        v
                    } else {
                        lo * (1.0 - u) + hi * u
                    })
                })
                .collect(),
            None => {
                // The last key varies fastest.
                let mut rem = index;
                let mut values = vec![toml::Value::Float(0.0); self.axes.len()];
                for (j, ax) in self.axes.iter().enumerate().rev() {
                    values[j] = ax.value(rem % ax.len());
                    rem /= ax.len();
                }
                values
            }
        }
    }

    /// `key = value, ...` of a point, for messages.
    pub fn describe(&self, index: u64) -> String {
        let vals = self.values(index);
        let parts: Vec<String> = self
            .keys
            .iter()
            .zip(&vals)
            .map(|(k, v)| match v {
                toml::Value::Float(f) => format!("{k} = {}", num(*f)),
                other => format!("{k} = {other}"),
            })
            .collect();
        format!("point {index} ({})", parts.join(", "))
    }

    /// Point `index`'s scenario as a TOML table: the base scenario with the point's values
    /// set. Errors name the point and its values.
    fn table(&self, index: u64) -> Result<toml::Table> {
        let mut t = self.base.clone();
        for (k, v) in self.keys.iter().zip(self.values(index)) {
            set(&mut t, k, v)
                .map_err(|e| Error::input(format!("{}: {e}", self.describe(index))))?;
        }
        Ok(t)
    }

    /// The scenario of point `index`. Errors name the point and its values, not the text
    /// generated for it.
    pub fn build(&self, index: u64) -> Result<Scenario> {
        let t = self.table(index)?;
        let text = toml::to_string(&t)
            .map_err(|e| Error::input(format!("{}: {e}", self.describe(index))))?;
        // Once materialised, the (varied) inline arm is the one to use.
        let o = if self.varies_arm {
            None
        } else {
            self.arm_override.as_ref()
        };
        let inputs = Inputs {
            source: self.source.as_ref(),
            base: &self.scenario_dir,
            arm_override: o,
            default_arm: None,
        };
        scenario::parse("@", &text, &inputs).map_err(|e| {
            // "@:L:C: message" points into generated text: keep the message only.
            let msg = e
                .message
                .strip_prefix("@:")
                .and_then(|r| r.splitn(3, ':').nth(2))
                .map_or(e.message.as_str(), str::trim);
            Error::input(format!("{}: {msg}", self.describe(index)))
        })
    }

    /// Point `index`'s scenario as self-contained TOML text: the scenario file with the
    /// point's values set and the arm it runs with (the scenario's file or preset, or the
    /// `arm` override) written inline, so that the text reads the same in any folder and on
    /// any machine ([`scenario::parse`] of it builds the same scenario as [`Plan::build`]).
    /// An invalid point gives the error [`Plan::build`] gives.
    pub fn point_text(&self, index: u64) -> Result<String> {
        let sc = self.build(index)?;
        let mut t = self.table(index)?;
        t.insert("arm".into(), toml::Value::Table(arm_table(&sc.arm)));
        toml::to_string(&t).map_err(|e| Error::input(format!("{}: {e}", self.describe(index))))
    }
}

/// The spec's `scenario = "..."`, read from `source` relative to `base_dir`, with the spec's
/// `duration` set.
fn read_scenario(
    spec: &SweepSpec,
    at: &SpecText,
    base_dir: &Path,
    source: &dyn Source,
) -> Result<BaseScenario> {
    let path = base_dir.join(spec.scenario.get_ref());
    let text = source.read(&path).map_err(|e| {
        at.at(
            spec.scenario.span(),
            format!("scenario = \"{}\": {}", spec.scenario.get_ref(), e.message),
        )
    })?;
    let name = path.display().to_string();
    let mut table: toml::Table = toml::from_str(&text).map_err(|e| toml_error(&name, &text, &e))?;
    if let Some(d) = &spec.duration {
        table.insert("duration".into(), toml::Value::Float(*d.get_ref()));
    }
    let dir = path.parent().map(Path::to_path_buf).unwrap_or_default();
    Ok(BaseScenario {
        table,
        name,
        text,
        dir,
    })
}

/// The `[[vary]]` keys, in the spec's order, each varied once.
fn varied_keys(spec: &SweepSpec, at: &SpecText) -> Result<Vec<String>> {
    if spec.vary.is_empty() {
        return Err(Error::input(format!(
            "{}: add at least one [[vary]] table with key and values or range",
            at.name
        )));
    }
    let mut keys: Vec<String> = Vec::new();
    for v in &spec.vary {
        let k = v.get_ref().key.get_ref();
        if keys.contains(k) {
            return Err(at.at(
                v.get_ref().key.span(),
                format!("key = \"{k}\" is varied twice; give each key one [[vary]] table"),
            ));
        }
        keys.push(k.clone());
    }
    Ok(keys)
}

/// `mode = "random"` (or `"grid"`, the default).
fn is_random(spec: &SweepSpec, at: &SpecText) -> Result<bool> {
    match &spec.mode {
        None => Ok(false),
        Some(m) if m.get_ref() == "grid" => Ok(false),
        Some(m) if m.get_ref() == "random" => Ok(true),
        Some(m) => Err(at.at(
            m.span(),
            format!("mode = \"{}\": use \"grid\" or \"random\"", m.get_ref()),
        )),
    }
}

/// The grid's axes, or (random) one range per key.
fn axes(spec: &SweepSpec, random: bool, at: &SpecText) -> Result<(Vec<Axis>, Vec<[f64; 2]>)> {
    let mut axes = Vec::new();
    let mut ranges = Vec::new();
    for v in &spec.vary {
        let vr = v.get_ref();
        let lo_hi = vr.range.as_ref().map(|r| r.get_ref().0);
        if let Some([lo, hi]) = lo_hi {
            if !(lo.is_finite() && hi.is_finite() && lo <= hi) {
                return Err(at.at(
                    v.span(),
                    format!("range = [{lo}, {hi}] must be finite with lo <= hi"),
                ));
            }
        }
        if random {
            let (Some(r), None, None) = (lo_hi, &vr.values, &vr.steps) else {
                return Err(at.at(
                    v.span(),
                    "mode = \"random\" takes range = [lo, hi] (only) for every key".into(),
                ));
            };
            ranges.push(r);
            continue;
        }
        axes.push(axis(v, at)?);
    }
    Ok((axes, ranges))
}

/// One grid axis: `values = [...]`, or `range = [lo, hi]` with `steps = N`.
fn axis(v: &Spanned<Vary>, at: &SpecText) -> Result<Axis> {
    let vr = v.get_ref();
    if let Some(bad) = vr
        .values
        .iter()
        .flatten()
        .find(|x| matches!(x, toml::Value::Float(f) if !f.is_finite()))
    {
        return Err(at.at(
            v.span(),
            format!("values: {bad} is not a finite number; give finite values"),
        ));
    }
    let lo_hi = vr.range.as_ref().map(|r| r.get_ref().0);
    match (&vr.values, lo_hi, &vr.steps) {
        (Some(vals), None, None) if !vals.is_empty() => Ok(Axis::Values(vals.clone())),
        (None, Some([lo, hi]), Some(n)) => {
            let steps = *n.get_ref();
            if !(1..=MAX_POINTS as i64).contains(&steps) {
                return Err(at.at(
                    n.span(),
                    format!("steps = {steps}: must be from 1 to {MAX_POINTS}"),
                ));
            }
            Ok(Axis::Range {
                lo,
                hi,
                steps: steps as u64,
            })
        }
        _ => Err(at.at(
            v.span(),
            "give either values = [...] (not empty) or range = [lo, hi] with steps = N".into(),
        )),
    }
}

/// A random sweep's `samples = N`.
fn random_total(spec: &SweepSpec, at: &SpecText) -> Result<u64> {
    let Some(s) = &spec.samples else {
        return Err(Error::input(format!(
            "{}: mode = \"random\" needs samples = N",
            at.name
        )));
    };
    let n = *s.get_ref();
    if !(0..=MAX_POINTS as i64).contains(&n) {
        return Err(at.at(
            s.span(),
            format!("samples = {n}: must be from 0 to {MAX_POINTS}"),
        ));
    }
    Ok(n as u64)
}

/// A grid's point count, the product of its axes' lengths (at most [`MAX_POINTS`]).
fn grid_total(axes: &[Axis], name: &str) -> Result<u64> {
    axes.iter()
        .try_fold(1u64, |acc, a| acc.checked_mul(a.len()))
        .filter(|&n| n <= MAX_POINTS)
        .ok_or_else(|| {
            Error::input(format!(
                "{name}: the grid has more than {MAX_POINTS} points; shrink it or use mode = \"random\""
            ))
        })
}
