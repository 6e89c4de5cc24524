//! An output folder's commit: the new set of files replaces the old set as a whole.
//!
//! When the commit starts, every new file is already written to a hidden temporary beside
//! its name. The steps (the fault injector counts them, from 1):
//!
//! 1. each file is finished: flushed, on disk (`fsync`), given the replaced file's
//!    permission bits (one step a file);
//! 2. the new manifest is written to a temporary;
//! 3. the journal is written to a temporary: the renames (each temporary onto its name, the
//!    manifest last) and the old set's files that the new set does not have;
//! 4. the journal is renamed to `.elbow-commit` and the folder synced: the commit point;
//! 5. each rename (one step each, the manifest's last);
//! 6. each removal of an old file (one step each);
//! 7. the folders synced;
//! 8. the journal removed.
//!
//! Before step 4 ends, an interruption leaves the old set: on an error the process removes
//! its temporaries, and after a kill the next run into the folder does. From step 4 on the
//! journal says what is left to do: on an error the committing process goes through it
//! once more, and the next run that claims the folder completes it ([`recover`], rolling
//! forward: a rename whose temporary is gone was done) before it does anything else. Every
//! step is idempotent, so an interrupted recovery is recovered again.
//!
//! A second signal during a commit does not end it half done: [`exit_when_idle`] waits for
//! the commit (a [`Busy`] section) to end.
//!
//! Test seams, read from the environment: `ELBOW_TEST_COMMIT_FAULT=K` ends the process with
//! exit status 99 right after step K, cleaning nothing (as `kill -9` would);
//! `ELBOW_TEST_COMMIT_FAULT=K:enospc` makes step K fail as a full disk would;
//! `ELBOW_TEST_COMMIT_FAULT=claim` ends a run with 99 right after its claim of the folder
//! has recovered it. [`on_commit_step`] lets the CLI put a signal at a step.

use super::{hidden_sibling, io_error, own_regular_file, temp_suffix, OutFile, MANIFEST};
use crate::error::{Error, Result};
use serde::{Deserialize, Serialize};
use std::fs::{self, File, OpenOptions};
use std::io::{self, Read, Write};
use std::path::{Path, PathBuf};
use std::sync::{Condvar, Mutex, MutexGuard, OnceLock};

/// The journal of a commit under way, in the output folder.
const JOURNAL: &str = ".elbow-commit";
/// The journal's `format`.
const FORMAT: &str = "elbow-commit 1";
/// A journal is a few hundred bytes; anything much larger is not one.
const JOURNAL_MAX: u64 = 1 << 24;
/// The exit status of a process the fault injector stopped.
const FAULT_EXIT: i32 = 99;

/// What is left to do once the commit point is passed. Paths are relative to the output
/// folder (absolute for a file reached through a symlink that leads out of it).
#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct Journal {
    format: String,
    /// `(temporary, name)`, in order; the manifest's last.
    renames: Vec<(PathBuf, PathBuf)>,
    /// Files of the old set that the new set does not have.
    remove: Vec<PathBuf>,
}

/// How many commits are under way, and whether the process is about to exit.
struct Gate {
    busy: usize,
    exiting: bool,
}

static GATE: Mutex<Gate> = Mutex::new(Gate {
    busy: 0,
    exiting: false,
});
static GATE_CHANGED: Condvar = Condvar::new();

fn gate() -> MutexGuard<'static, Gate> {
    GATE.lock().unwrap_or_else(|e| e.into_inner())
}

/// A section that [`exit_when_idle`] waits for (a commit, or a caller's wrap-up that must
/// end whole). Sections may nest.
pub struct Busy(());

impl Busy {
    /// Enter; once the process is exiting, this waits for the exit instead.
    pub fn enter() -> Busy {
        let mut g = gate();
        while g.exiting {
            g = GATE_CHANGED.wait(g).unwrap_or_else(|e| e.into_inner());
        }
        g.busy += 1;
        Busy(())
    }
}

impl Drop for Busy {
    fn drop(&mut self) {
        let mut g = gate();
        g.busy -= 1;
        GATE_CHANGED.notify_all();
    }
}

/// End the process with `code` as soon as no [`Busy`] section is under way (a commit in
/// progress is finished first, within the time its renames take), and let none start.
pub fn exit_when_idle(code: i32) -> ! {
    let mut g = gate();
    g.exiting = true;
    while g.busy > 0 {
        g = GATE_CHANGED.wait(g).unwrap_or_else(|e| e.into_inner());
    }
    std::process::exit(code)
}

/// A fault the test seam injects (see the module documentation).
#[derive(Clone, Copy, PartialEq)]
enum Fault {
    Stop(usize),
    NoSpace(usize),
    AtClaim,
}

fn fault() -> Option<Fault> {
    static FAULT: OnceLock<Option<Fault>> = OnceLock::new();
    *FAULT.get_or_init(|| {
        let v = std::env::var("ELBOW_TEST_COMMIT_FAULT").ok()?;
        match v.split_once(':') {
            _ if v == "claim" => Some(Fault::AtClaim),
            None => v.parse().ok().map(Fault::Stop),
            Some((k, "enospc")) => k.parse().ok().map(Fault::NoSpace),
            Some(_) => None,
        }
    })
}

/// The seam's `claim`: stop right after the folder was recovered.
pub(super) fn fault_at_claim() {
    if fault() == Some(Fault::AtClaim) {
        std::process::exit(FAULT_EXIT);
    }
}

static STEP_HOOK: OnceLock<fn(usize, &'static str)> = OnceLock::new();

/// A test seam: call `hook(k, what)` after step `k` of every commit in this process (`what`
/// names the step: `finish`, `manifest`, `journal`, `journal in place`, `rename`,
/// `remove`, `sync`, `done`). Only the first hook set counts.
pub fn on_commit_step(hook: fn(usize, &'static str)) {
    let _ = STEP_HOOK.set(hook);
}

/// The steps of one commit, for the seams (a recovery or a retry counts none).
struct Steps {
    done: usize,
    live: bool,
}

impl Steps {
    fn after(&mut self, what: &'static str) -> io::Result<()> {
        if !self.live {
            return Ok(());
        }
        self.done += 1;
        if let Some(hook) = STEP_HOOK.get() {
            hook(self.done, what);
        }
        match fault() {
            Some(Fault::Stop(k)) if k == self.done => std::process::exit(FAULT_EXIT),
            // ENOSPC.
            Some(Fault::NoSpace(k)) if k == self.done => Err(io::Error::from_raw_os_error(28)),
            _ => Ok(()),
        }
    }
}

/// A temporary this module wrote; removed on drop unless kept.
struct Temp {
    path: PathBuf,
    keep: bool,
}

impl Temp {
    /// `bytes` on disk as a new temporary for `dir/name` (never through a link: the
    /// temporary is a new file, and renaming it replaces a link at `name`, not its target).
    fn write(dir: &Path, name: &str, bytes: &[u8]) -> Result<Temp> {
        let path = dir.join(hidden_sibling(name, &temp_suffix()));
        let mut f = OpenOptions::new()
            .write(true)
            .create_new(true)
            .open(&path)
            .map_err(|e| io_error(&dir.join(name), &e))?;
        let t = Temp { path, keep: false };
        f.write_all(bytes)
            .and_then(|()| f.sync_all())
            .map_err(|e| io_error(&dir.join(name), &e))?;
        Ok(t)
    }
}

impl Drop for Temp {
    fn drop(&mut self) {
        if !self.keep {
            let _ = fs::remove_file(&self.path);
        }
    }
}

/// The commit of `files` (relative path, file being written) into `dir`, whose lock the
/// caller holds. Returns the relative paths written.
pub(super) fn commit(dir: &Path, mut files: Vec<(PathBuf, OutFile)>) -> Result<Vec<PathBuf>> {
    let _busy = Busy::enter();
    let mut steps = Steps {
        done: 0,
        live: true,
    };
    let written: Vec<PathBuf> = files.iter().map(|(rel, _)| rel.clone()).collect();
    // Until the journal is in place, an error drops the temporaries: the old set stays.
    let (journal, mut temps) = prepare(dir, &mut files, &written, &mut steps)?;
    let at = dir.join(JOURNAL);
    fs::rename(&temps[1].path, &at).map_err(|e| io_error(&at, &e))?;
    // From here on the journal owns every temporary.
    for t in &mut temps {
        t.keep = true;
    }
    for (_, f) in &mut files {
        f.rename = None;
    }
    sync_folder(dir);
    if let Err(first) = apply(dir, &journal, &mut steps) {
        let mut retry = Steps {
            done: 0,
            live: false,
        };
        apply(dir, &journal, &mut retry).map_err(|_| {
            Error::io(format!(
                "{first}; {} is left half replaced, and the next elbow run into it completes the replacement",
                dir.display()
            ))
        })?;
    }
    Ok(written)
}

/// Steps 1 to 3: the files finished, the manifest and the journal written. Returns the
/// journal and the temporaries of the manifest and the journal.
fn prepare(
    dir: &Path,
    files: &mut [(PathBuf, OutFile)],
    written: &[PathBuf],
    steps: &mut Steps,
) -> Result<(Journal, [Temp; 2])> {
    let mut renames = Vec::with_capacity(files.len() + 1);
    for (_, f) in files.iter_mut() {
        f.finish()?;
        steps.after("finish").map_err(|e| io_error(&f.shown, &e))?;
        if let Some((tmp, dest)) = &f.rename {
            renames.push((in_folder(dir, tmp), in_folder(dir, dest)));
        }
    }
    let remove = old_files(dir, written);
    let mut list = String::new();
    for w in written {
        list.push_str(&w.to_string_lossy());
        list.push('\n');
    }
    let manifest = Temp::write(dir, MANIFEST, list.as_bytes())?;
    steps
        .after("manifest")
        .map_err(|e| io_error(&dir.join(MANIFEST), &e))?;
    renames.push((in_folder(dir, &manifest.path), PathBuf::from(MANIFEST)));
    let journal = Journal {
        format: FORMAT.into(),
        renames,
        remove,
    };
    let text = serde_json::to_vec(&journal)
        .map_err(|e| Error::io(format!("cannot write {}: {e}", dir.join(JOURNAL).display())))?;
    let journal_tmp = Temp::write(dir, JOURNAL, &text)?;
    steps
        .after("journal")
        .map_err(|e| io_error(&dir.join(JOURNAL), &e))?;
    Ok((journal, [manifest, journal_tmp]))
}

/// `p` relative to `dir` when it is inside it, else absolute.
fn in_folder(dir: &Path, p: &Path) -> PathBuf {
    match p.strip_prefix(dir) {
        Ok(rel) => rel.to_path_buf(),
        Err(_) => std::path::absolute(p).unwrap_or_else(|_| p.to_path_buf()),
    }
}

/// The files the manifest lists that `written` does not, where they are elbow's to remove
/// (regular files reached through real folders; none when the manifest is a link).
fn old_files(dir: &Path, written: &[PathBuf]) -> Vec<PathBuf> {
    let manifest = dir.join(MANIFEST);
    if fs::symlink_metadata(&manifest).is_ok_and(|m| m.is_symlink()) {
        // Not elbow's: it could list anyone's files.
        return Vec::new();
    }
    let Ok(old) = fs::read_to_string(&manifest) else {
        return Vec::new();
    };
    old.lines()
        .filter(|l| !l.is_empty())
        .map(PathBuf::from)
        .filter(|rel| !written.contains(rel) && own_regular_file(dir, rel).is_some())
        .collect()
}

/// Steps 4 (its count) to 8: what the journal says, each step done once whatever was done
/// before.
fn apply(dir: &Path, j: &Journal, steps: &mut Steps) -> Result<()> {
    let at = dir.join(JOURNAL);
    steps
        .after("journal in place")
        .map_err(|e| io_error(&at, &e))?;
    for (tmp, name) in &j.renames {
        let (tmp, name) = (dir.join(tmp), dir.join(name));
        // A temporary that is gone was renamed already.
        if fs::symlink_metadata(&tmp).is_ok_and(|m| m.is_file()) {
            fs::rename(&tmp, &name).map_err(|e| io_error(&name, &e))?;
        }
        steps.after("rename").map_err(|e| io_error(&name, &e))?;
    }
    for rel in &j.remove {
        if let Some(p) = own_regular_file(dir, rel) {
            remove_if_there(&p)?;
        }
        steps
            .after("remove")
            .map_err(|e| io_error(&dir.join(rel), &e))?;
    }
    let mut folders: Vec<PathBuf> = j
        .renames
        .iter()
        .filter_map(|(_, name)| dir.join(name).parent().map(Path::to_path_buf))
        .collect();
    folders.sort();
    folders.dedup();
    for f in &folders {
        sync_folder(f);
    }
    steps.after("sync").map_err(|e| io_error(dir, &e))?;
    remove_if_there(&at)?;
    sync_folder(dir);
    steps.after("done").map_err(|e| io_error(&at, &e))?;
    Ok(())
}

fn remove_if_there(p: &Path) -> Result<()> {
    match fs::remove_file(p) {
        Err(e) if e.kind() != io::ErrorKind::NotFound => Err(io_error(p, &e)),
        _ => Ok(()),
    }
}

/// Put a folder's entries (renames, removals) on disk; best effort (not every file system
/// syncs a folder).
fn sync_folder(dir: &Path) {
    let dir = if dir.as_os_str().is_empty() {
        Path::new(".")
    } else {
        dir
    };
    if let Ok(f) = File::open(dir) {
        let _ = f.sync_all();
    }
}

/// Complete a commit that a killed process (or one whose commit failed past its commit
/// point) left in `dir`, whose lock the caller holds.
pub(super) fn recover(dir: &Path) -> Result<()> {
    let at = dir.join(JOURNAL);
    let Ok(m) = fs::symlink_metadata(&at) else {
        return Ok(());
    };
    let foreign = |why: &str| {
        Error::io(format!(
            "{}: {why}; elbow keeps a file of this name only while it replaces the folder's files: if it is yours, move it away",
            at.display()
        ))
    };
    if !m.is_file() {
        return Err(foreign("not a regular file"));
    }
    let mut text = String::new();
    File::open(&at)
        .and_then(|f| f.take(JOURNAL_MAX).read_to_string(&mut text))
        .map_err(|e| Error::io(format!("cannot read {}: {e}", at.display())))?;
    let journal: Journal =
        serde_json::from_str(&text).map_err(|_| foreign("not an elbow commit record"))?;
    let renames_temporaries = journal
        .renames
        .iter()
        .all(|(tmp, name)| is_temporary_of(tmp, name));
    if journal.format != FORMAT || !renames_temporaries {
        return Err(foreign("not an elbow commit record"));
    }
    let _busy = Busy::enter();
    apply(
        dir,
        &journal,
        &mut Steps {
            done: 0,
            live: false,
        },
    )
}

/// Whether `tmp` is named as a temporary of `name` (`.NAME.tmp-PID-N`, shortened as
/// [`hidden_sibling`] does): a journal renames nothing else.
fn is_temporary_of(tmp: &Path, name: &Path) -> bool {
    let (Some(t), Some(n)) = (
        tmp.file_name().and_then(|t| t.to_str()),
        name.file_name().and_then(|n| n.to_str()),
    ) else {
        return false;
    };
    t.rfind(".tmp-")
        .is_some_and(|at| hidden_sibling(n, &t[at..]) == t)
}
