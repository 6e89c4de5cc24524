//! Writing outputs so that nothing is clobbered, half-written or mixed between runs.
//!
//! - A regular file (or a path that does not exist yet) is written to a temporary sibling
//!   and renamed over the target when complete ([`OutFile::commit`]); a temporary that is
//!   not committed is removed when the `OutFile` is dropped, whatever the reason.
//! - A symlink is written *through*: its target changes, the link stays.
//! - A device, a FIFO or `-` (standard output) is written directly, never replaced.
//! - A directory where a file is expected is an error.
//! - An output folder ([`OutputDir`]) is owned by one run at a time (an advisory lock on
//!   `.elbow.lock` in it), and holds one run's set of files: a manifest (`.elbow-manifest`)
//!   lists what elbow wrote there, so the next run removes its own old files that it does not
//!   write again, and never a file it did not write. Cleaning never follows a symlink: an
//!   old entry is removed only where every component of its path is a real folder or file
//!   inside the output folder, and a manifest that is a symlink is neither trusted nor written
//!   through (it is replaced by a regular file).
//! - The set is replaced as a whole ([`OutputDir::commit`]; the protocol is in `commit.rs`): a
//!   journal (`.elbow-commit`) renamed into place is the commit point; an interruption
//!   before it leaves the old set, one after it is completed by the next run's claim, so
//!   the folder never holds a mix. A second signal waits for a commit to end
//!   ([`exit_when_idle`]).
//! - A replaced file keeps its permission bits (a `0600` file stays `0600`, a `0444` file
//!   stays read-only). Replacing is a rename: a file with other hard links gets a new inode
//!   under this name, and its other names keep the old contents.
//! - An output is never one of the run's inputs (with [`guard_inputs`] on, as the CLI has
//!   it): every file read through [`crate::source::read_text`] or named to [`note_input`] is
//!   remembered by device and inode, and writing it is refused.
//! - Temporaries a killed run left (`kill -9`: nothing can remove them then) are removed by
//!   the next run that takes the same lock ([`stale_temporaries`], [`OutputDir::claim`]);
//!   `sweep --resume` first reads the rows they hold.
//! - Hidden siblings (`.NAME.tmp-PID-N`, `.NAME.lock`) fit the file system's 255-byte name
//!   limit whatever the length of `NAME`: a long name is cut and a hash of it appended.

mod commit;

pub use commit::{exit_when_idle, on_commit_step, Busy};

use crate::error::{Error, Result};
use std::fs::{self, File, OpenOptions};
use std::io::{self, BufWriter, Write};
use std::os::unix::fs::MetadataExt;
use std::path::{Component, Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::Mutex;

/// The inputs read so far, `(device, inode, path)`, once [`guard_inputs`] has switched the
/// guard on (`None`: off, as in the Python package, where a program may well rewrite a file
/// it read earlier).
static INPUTS: Mutex<Option<Vec<(u64, u64, PathBuf)>>> = Mutex::new(None);

/// Refuse, from now on in this process, to write any file read as an input (the CLI calls
/// this first thing: `elbow sweep s.toml --out s.toml` must not replace its own spec).
pub fn guard_inputs() {
    let mut inputs = INPUTS.lock().unwrap_or_else(|e| e.into_inner());
    inputs.get_or_insert_with(Vec::new);
}

/// Remember `path` as an input (a no-op while the guard is off, or for a path that does
/// not exist).
pub fn note_input(path: &Path) {
    let mut inputs = INPUTS.lock().unwrap_or_else(|e| e.into_inner());
    if let (Some(list), Ok(m)) = (inputs.as_mut(), fs::metadata(path)) {
        list.push((m.dev(), m.ino(), path.to_path_buf()));
    }
}

/// Refuse to write `real` (what `shown` resolves to) when it is an input.
fn refuse_input(shown: &Path, real: &Path) -> Result<()> {
    let Ok(m) = fs::metadata(real) else {
        return Ok(());
    };
    let inputs = INPUTS.lock().unwrap_or_else(|e| e.into_inner());
    let found = inputs
        .iter()
        .flatten()
        .find(|(dev, ino, _)| *dev == m.dev() && *ino == m.ino());
    match found {
        Some((_, _, input)) => Err(Error::input(format!(
            "cannot write {}: it is the input {}; an output never replaces an input, so choose another output path",
            shown.display(),
            input.display()
        ))),
        None => Ok(()),
    }
}

/// The longest file name most file systems take (bytes).
const NAME_MAX: usize = 255;

/// `.NAME` + `suffix`, the name of a hidden sibling of `NAME`, within [`NAME_MAX`]: a name
/// too long for that keeps its first bytes (at a character boundary) and gains `~` and a
/// hash of the whole name, so two long names that share a prefix still differ.
fn hidden_sibling(name: &str, suffix: &str) -> String {
    fitted_name(".", name, suffix)
}

/// `path` with `suffix` appended to its file name (`rows.csv` → `rows.csv.study.json`),
/// shortened as [`hidden_sibling`] does when that passes the 255-byte limit.
pub fn sibling(path: &Path, suffix: &str) -> PathBuf {
    let (_, name) = dir_and_name(path);
    path.with_file_name(fitted_name("", &name, suffix))
}

/// `prefix + name + suffix` within [`NAME_MAX`] bytes (see [`hidden_sibling`]).
fn fitted_name(prefix: &str, name: &str, suffix: &str) -> String {
    let full = format!("{prefix}{name}{suffix}");
    if full.len() <= NAME_MAX {
        return full;
    }
    use std::hash::{Hash, Hasher};
    // `DefaultHasher::new()` has fixed keys: the same name gives the same lock name in every
    // process, which the lock needs.
    let mut h = std::collections::hash_map::DefaultHasher::new();
    name.hash(&mut h);
    let tag = format!("~{:016x}", h.finish());
    let mut cut = NAME_MAX
        .saturating_sub(prefix.len() + tag.len() + suffix.len())
        .min(name.len());
    while !name.is_char_boundary(cut) {
        cut -= 1;
    }
    format!("{prefix}{}{tag}{suffix}", &name[..cut])
}

/// Where the bytes for a path really go.
enum Target {
    Stdout,
    /// Written in place (devices, FIFOs).
    Direct(PathBuf),
    /// Written to a temporary next to this path, then renamed onto it.
    Atomic(PathBuf),
}

fn io_error(path: &Path, e: &io::Error) -> Error {
    Error::io(format!("cannot write {}: {e}", path.display()))
}

/// Follow symlinks (also dangling ones) to the path that is really written.
fn target_of(path: &Path) -> Result<Target> {
    if path.as_os_str() == "-" {
        return Ok(Target::Stdout);
    }
    let mut p = path.to_path_buf();
    for _ in 0..40 {
        match fs::symlink_metadata(&p) {
            Err(e) if e.kind() == io::ErrorKind::NotFound => return Ok(Target::Atomic(p)),
            Err(e) => return Err(io_error(path, &e)),
            Ok(m) if m.file_type().is_symlink() => {
                let link = fs::read_link(&p).map_err(|e| io_error(path, &e))?;
                p = match p.parent() {
                    Some(dir) if link.is_relative() => dir.join(link),
                    _ => link,
                };
            }
            Ok(m) if m.is_dir() => {
                return Err(Error::io(format!(
                    "cannot write {}: it is a directory; give a file name",
                    path.display()
                )))
            }
            Ok(m) if m.is_file() => {
                refuse_input(path, &p)?;
                return Ok(Target::Atomic(p));
            }
            Ok(_) => return Ok(Target::Direct(p)),
        }
    }
    Err(Error::io(format!(
        "cannot write {}: too many levels of symbolic links",
        path.display()
    )))
}

/// A file's folder (`.` for a bare name) and its name: where its temporary and lock go.
fn dir_and_name(p: &Path) -> (&Path, String) {
    let dir = p
        .parent()
        .filter(|d| !d.as_os_str().is_empty())
        .unwrap_or(Path::new("."));
    let name = p
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    (dir, name)
}

static TEMP_COUNTER: AtomicU64 = AtomicU64::new(0);

/// `.tmp-PID-N`, unique in this process: a temporary's name is `.NAME` + this.
fn temp_suffix() -> String {
    let n = TEMP_COUNTER.fetch_add(1, Ordering::Relaxed);
    format!(".tmp-{}-{n}", std::process::id())
}

enum Sink {
    Stdout(io::Stdout),
    File(File),
}

impl Write for Sink {
    fn write(&mut self, buf: &[u8]) -> io::Result<usize> {
        match self {
            Sink::Stdout(s) => s.write(buf),
            Sink::File(f) => f.write(buf),
        }
    }
    fn flush(&mut self) -> io::Result<()> {
        match self {
            Sink::Stdout(s) => s.flush(),
            Sink::File(f) => f.flush(),
        }
    }
}

/// One output being written; see the module documentation.
pub struct OutFile {
    /// The path the user named (for messages).
    shown: PathBuf,
    /// `(temporary, final)` for an atomic write.
    rename: Option<(PathBuf, PathBuf)>,
    w: BufWriter<Sink>,
    /// The first write error, kept to report at commit.
    error: Option<io::Error>,
}

impl OutFile {
    /// Start writing `path` (nothing is visible at `path` until [`OutFile::commit`] for a
    /// regular file).
    pub fn create(path: &Path) -> Result<OutFile> {
        let (sink, rename) = match target_of(path)? {
            Target::Stdout => (Sink::Stdout(io::stdout()), None),
            Target::Direct(p) => {
                let f = OpenOptions::new()
                    .write(true)
                    .open(&p)
                    .map_err(|e| io_error(path, &e))?;
                (Sink::File(f), None)
            }
            Target::Atomic(p) => {
                let (dir, name) = dir_and_name(&p);
                let tmp = dir.join(hidden_sibling(&name, &temp_suffix()));
                let f = OpenOptions::new()
                    .write(true)
                    .create_new(true)
                    .open(&tmp)
                    .map_err(|e| io_error(path, &e))?;
                (Sink::File(f), Some((tmp, p)))
            }
        };
        Ok(OutFile {
            shown: path.to_path_buf(),
            rename,
            w: BufWriter::with_capacity(1 << 16, sink),
            error: None,
        })
    }

    /// Append bytes; the first error is kept and reported by [`OutFile::commit`].
    pub fn write(&mut self, bytes: &[u8]) {
        if self.error.is_none() {
            if let Err(e) = self.w.write_all(bytes) {
                self.error = Some(e);
            }
        }
    }

    /// Whether the bytes go to a temporary that [`OutFile::commit`] renames into place (a
    /// regular file), rather than straight to standard output or a device.
    pub fn is_atomic(&self) -> bool {
        self.rename.is_some()
    }

    /// Whether a write has failed (so a caller can stop early).
    pub fn failed(&self) -> bool {
        self.error.is_some()
    }

    /// Push buffered bytes to the file (for a run that may be interrupted: rows so far are
    /// then whole lines on disk).
    pub fn flush(&mut self) {
        if self.error.is_none() {
            if let Err(e) = self.w.flush() {
                self.error = Some(e);
            }
        }
    }

    /// Finish: flush, and for a regular file rename the temporary onto the target.
    /// On any error the temporary is removed and the first error is returned. A second
    /// signal waits for this to end ([`exit_when_idle`]).
    pub fn commit(mut self) -> Result<()> {
        let _busy = commit::Busy::enter();
        self.finish()?;
        if let Some((tmp, dest)) = self.rename.take() {
            if let Err(e) = fs::rename(&tmp, &dest) {
                let _ = fs::remove_file(&tmp);
                return Err(io_error(&self.shown, &e));
            }
        }
        Ok(())
    }

    /// Everything of [`OutFile::commit`] but the rename: flush, report the first write
    /// error, put the data on disk and give the temporary the replaced file's permission
    /// bits. The temporary stays (and is still removed on drop).
    fn finish(&mut self) -> Result<()> {
        self.flush();
        if let Some(e) = self.error.take() {
            return Err(io_error(&self.shown, &e));
        }
        let Some((tmp, dest)) = &self.rename else {
            return Ok(());
        };
        if let Sink::File(f) = self.w.get_ref() {
            // Data on disk before the name points at it.
            f.sync_all().map_err(|e| io_error(&self.shown, &e))?;
        }
        // A replaced file keeps its permission bits (the temporary has the umask's).
        if let Ok(m) = fs::metadata(dest) {
            if m.is_file() {
                fs::set_permissions(tmp, m.permissions()).map_err(|e| io_error(&self.shown, &e))?;
            }
        }
        Ok(())
    }
}

impl Drop for OutFile {
    fn drop(&mut self) {
        // Not committed: leave nothing behind.
        if let Some((tmp, _)) = self.rename.take() {
            let _ = fs::remove_file(tmp);
        }
    }
}

/// Write `bytes` to `path` whole or not at all (see the module documentation).
pub fn write_file(path: &Path, bytes: &[u8]) -> Result<()> {
    let mut f = OutFile::create(path)?;
    f.write(bytes);
    f.commit()
}

/// A time series (`elbow simulate`'s CSV, `elbow.simulate`'s arrays) is refused beyond
/// this size (GB, as CSV) unless the user allows more.
pub const DEFAULT_MAX_OUTPUT_GB: f64 = 4.0;
/// Bytes per time-series CSV row, at most (14 shortest-round-trip numbers and commas).
pub const MAX_ROW_BYTES: f64 = 14.0 * 25.0;

/// A run's time-series rows at most (the first sample, every `record_every`-th, the last)
/// and their size as CSV (GB, at [`MAX_ROW_BYTES`] a row): `(rows, gb)`.
pub fn timeseries_size(config: &elbow::sim::SimConfig) -> (u64, f64) {
    let rows = (config.steps() / config.record_every.max(1) as u64).saturating_add(2);
    (rows, rows as f64 * MAX_ROW_BYTES / 1e9)
}

/// A lock on an output: `.NAME.lock` beside a file, or `.elbow.lock` in a folder. Held until
/// dropped; a second holder is refused at once.
pub struct Lock {
    _file: File,
}

impl Lock {
    /// Take the lock in `lock_path`, or fail at once naming `what` is busy.
    pub fn take(lock_path: &Path, what: &Path) -> Result<Lock> {
        let file = OpenOptions::new()
            .create(true)
            .truncate(false)
            .write(true)
            .open(lock_path)
            .map_err(|e| match lock_path.parent() {
                // Name what the user gave, not the lock beside it: the usual cause is a
                // folder that does not exist.
                Some(dir) if e.kind() == io::ErrorKind::NotFound && !dir.as_os_str().is_empty() => {
                    Error::io(format!(
                        "cannot write {}: the folder {} does not exist; create it or choose another path",
                        what.display(),
                        dir.display()
                    ))
                }
                _ => io_error(lock_path, &e),
            })?;
        match file.try_lock() {
            Ok(()) => Ok(Lock { _file: file }),
            Err(fs::TryLockError::WouldBlock) => Err(Error::io(format!(
                "{} is in use by another elbow run; wait for it to finish or choose another output",
                what.display()
            ))),
            Err(fs::TryLockError::Error(e)) => Err(io_error(lock_path, &e)),
        }
    }

    /// The lock for a single output file `path`: `.NAME.lock` in its folder (none for
    /// standard output or a device).
    pub fn for_file(path: &Path) -> Result<Option<Lock>> {
        match target_of(path)? {
            Target::Atomic(p) => {
                let (dir, name) = dir_and_name(&p);
                Lock::take(&dir.join(hidden_sibling(&name, ".lock")), path).map(Some)
            }
            _ => Ok(None),
        }
    }
}

/// The list of the files of the folder's current set (one relative path a line).
const MANIFEST: &str = ".elbow-manifest";
const DIR_LOCK: &str = ".elbow.lock";

/// An output folder owned by this run until dropped (see the module documentation).
pub struct OutputDir {
    dir: PathBuf,
    _lock: Lock,
    files: Vec<(PathBuf, OutFile)>,
}

impl OutputDir {
    /// Create the folder if needed and take its lock.
    pub fn claim(dir: &Path) -> Result<OutputDir> {
        // Follows symlinks: a link to a folder is that folder.
        if let Ok(m) = fs::metadata(dir) {
            if !m.is_dir() {
                let what = if m.is_file() {
                    "a file"
                } else {
                    "a device or FIFO"
                };
                return Err(Error::io(format!(
                    "--out {}: it is {what}; give a folder",
                    dir.display()
                )));
            }
        }
        fs::create_dir_all(dir).map_err(|e| io_error(dir, &e))?;
        let lock = Lock::take(&dir.join(DIR_LOCK), dir)?;
        // With the lock held no live run is committing here: a commit a killed run left
        // half done is completed first (it needs the temporaries it names), then the
        // temporaries of runs killed before their commit are removed.
        commit::recover(dir)?;
        remove_stale_temporaries(dir);
        commit::fault_at_claim();
        Ok(OutputDir {
            dir: dir.to_path_buf(),
            _lock: lock,
            files: Vec::new(),
        })
    }

    /// The folder.
    pub fn path(&self) -> &Path {
        &self.dir
    }

    /// Start writing `rel` (a relative path inside the folder); the file becomes visible at
    /// [`OutputDir::commit`]. Returns its index for [`OutputDir::file`].
    pub fn create(&mut self, rel: &str) -> Result<usize> {
        let path = self.dir.join(rel);
        if let Some(parent) = path.parent() {
            fs::create_dir_all(parent).map_err(|e| io_error(parent, &e))?;
        }
        let f = OutFile::create(&path)?;
        self.files.push((PathBuf::from(rel), f));
        Ok(self.files.len() - 1)
    }

    /// A file started with [`OutputDir::create`].
    pub fn file(&mut self, index: usize) -> &mut OutFile {
        &mut self.files[index].1
    }

    /// Write a whole file `rel` with `bytes` (visible at commit).
    pub fn put(&mut self, rel: &str, bytes: &[u8]) -> Result<()> {
        let i = self.create(rel)?;
        self.file(i).write(bytes);
        Ok(())
    }

    /// Make this run's files visible and the previous run's files that this one does not
    /// write go, as one step: after an interruption at any point the folder holds the old
    /// set or (once the next run has rolled the commit forward) the new one, never a mix.
    /// The protocol is in `output/commit.rs` (and `docs/cli.md`). Returns the files written
    /// (relative paths).
    pub fn commit(mut self) -> Result<Vec<PathBuf>> {
        let files = std::mem::take(&mut self.files);
        commit::commit(&self.dir, files)
    }
}

/// `dir/rel` when it is a regular file reached through real folders only: every component
/// of `rel` a plain name, none of them a symlink (else cleaning would reach outside the
/// output folder, into a folder a link points to).
fn own_regular_file(dir: &Path, rel: &Path) -> Option<PathBuf> {
    let parts: Vec<_> = rel.components().collect();
    let mut p = dir.to_path_buf();
    for (i, c) in parts.iter().enumerate() {
        let Component::Normal(part) = c else {
            return None;
        };
        p.push(part);
        let m = fs::symlink_metadata(&p).ok()?;
        let last = i + 1 == parts.len();
        if m.is_symlink() || (last && !m.is_file()) || (!last && !m.is_dir()) {
            return None;
        }
    }
    (!parts.is_empty()).then_some(p)
}

/// The temporaries beside `path` (where [`OutFile::create`] puts them) that another process
/// left: a run killed before its commit. Call it while holding `path`'s [`Lock`]: then no
/// live elbow is writing them. Newest first.
pub fn stale_temporaries(path: &Path) -> Vec<PathBuf> {
    let Ok(Target::Atomic(p)) = target_of(path) else {
        return Vec::new();
    };
    let (dir, name) = dir_and_name(&p);
    let mut found: Vec<(std::time::SystemTime, PathBuf)> = temporaries_in(dir)
        .into_iter()
        .filter(|(entry, suffix)| hidden_sibling(&name, suffix) == *entry)
        .filter_map(|(entry, _)| {
            let at = dir.join(&entry);
            let modified = fs::symlink_metadata(&at).ok()?.modified().ok()?;
            Some((modified, at))
        })
        .collect();
    found.sort_by_key(|b| std::cmp::Reverse(b.0));
    found.into_iter().map(|(_, p)| p).collect()
}

/// Regular files in `dir` named like another process's temporary (`….tmp-PID-N`, PID not
/// this one): `(name, ".tmp-PID-N")`.
fn temporaries_in(dir: &Path) -> Vec<(String, String)> {
    let Ok(entries) = fs::read_dir(dir) else {
        return Vec::new();
    };
    let me = std::process::id().to_string();
    entries
        .flatten()
        .filter(|e| e.file_type().is_ok_and(|t| t.is_file()))
        .filter_map(|e| {
            let name = e.file_name().into_string().ok()?;
            let at = name.rfind(".tmp-")?;
            let (pid, n) = name[at + 5..].split_once('-')?;
            let digits = |t: &str| !t.is_empty() && t.bytes().all(|b| b.is_ascii_digit());
            let ours = pid == me;
            (name.starts_with('.') && digits(pid) && digits(n) && !ours)
                .then(|| (name.clone(), name[at..].to_string()))
        })
        .collect()
}

/// Remove other processes' temporaries in `dir` and its subfolders (not through symlinks):
/// for an output folder whose lock this process holds.
fn remove_stale_temporaries(dir: &Path) {
    for (name, _) in temporaries_in(dir) {
        let _ = fs::remove_file(dir.join(name));
    }
    let Ok(entries) = fs::read_dir(dir) else {
        return;
    };
    for e in entries.flatten() {
        if e.file_type().is_ok_and(|t| t.is_dir()) {
            remove_stale_temporaries(&e.path());
        }
    }
}

#[cfg(test)]
mod tests {
    use super::hidden_sibling;

    #[test]
    fn hidden_siblings_fit_the_name_limit() {
        let short = hidden_sibling("a.csv", ".lock");
        assert_eq!(short, ".a.csv.lock");
        for len in [200, 240, 250, 255] {
            let name = "é".repeat(len / 2) + &"x".repeat(len % 2);
            let sib = hidden_sibling(&name, ".tmp-4194304-18446744073709551615");
            assert!(sib.len() <= 255, "{len}: {}", sib.len());
            assert!(sib.starts_with(".é"));
        }
        let (a, b) = ("x".repeat(250) + "a", "x".repeat(250) + "b");
        assert_ne!(hidden_sibling(&a, ".lock"), hidden_sibling(&b, ".lock"));
        assert_eq!(hidden_sibling(&a, ".lock"), hidden_sibling(&a, ".lock"));
    }
}
