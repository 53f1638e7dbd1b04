//! Autosave: unsaved work written to a recovery file, offered again after a crash.
//!
//! Every running editor writes its own file in the autosave folder, named after the process and
//! the project (`untitled-<pid>.json`, `<stem>-<hash>-<pid>.json`), so two windows never
//! overwrite each other's recovery. At start, the files of editors that are no longer running
//! are offered for recovery, newest first. A running editor holds a lock on its own file in
//! the folder (`editor-<pid>.lock`), which the system releases when the process ends however it
//! ends, so neither a zombie nor another program that got the same process number later hides
//! a dead editor's work. A file that cannot be read (truncated, or written by a newer version)
//! is never deleted: it is renamed aside and the user is told.

use std::path::{Path, PathBuf};
use std::time::{SystemTime, UNIX_EPOCH};

use serde::{Deserialize, Serialize};
use wlsub_core::io::write_atomic;

use crate::files::project::{FileError, Project, io_err};

/// What an autosave file holds.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Autosave {
    /// When it was written (seconds since 1970).
    pub saved_at: u64,
    /// The process that wrote it.
    #[serde(default)]
    pub pid: u32,
    /// The project file the work belongs to, if it had one.
    pub project: Option<PathBuf>,
    /// That file's modification time and size when the editor last opened or saved it: a
    /// file that differs from it at recovery was changed by someone else since.
    #[serde(default)]
    pub project_stamp: Option<(Option<std::time::SystemTime>, u64)>,
    /// The unsaved project.
    pub document: Project,
    /// What an untitled project is named after (the file it was started from or imported):
    /// its name and folder, for Save and the exports to propose after a recovery. Left out of
    /// the file when there is none, so that such autosaves read as before.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub named_after: Option<NamedAfter>,
}

/// The name and folder an untitled project takes from the file it came from.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct NamedAfter {
    /// The file's stem.
    pub name: String,
    /// Its folder, if it is text (JSON holds no other).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub folder: Option<String>,
}

/// The folder of autosave files: `$XDG_STATE_HOME/wlsub/autosave`, else
/// `~/.local/state/wlsub/autosave` (on Windows `%LOCALAPPDATA%\wlsub\autosave`).
pub fn default_autosave_dir() -> Option<PathBuf> {
    Some(state_dir()?.join("autosave"))
}

/// The editor's folder in the user's state folder (`$XDG_STATE_HOME/wlsub`, else
/// `~/.local/state/wlsub`): its autosaves and its list of recent projects.
pub fn state_dir() -> Option<PathBuf> {
    let non_empty = |k: &str| {
        std::env::var_os(k)
            .filter(|v| !v.is_empty())
            .map(PathBuf::from)
    };
    let dir = non_empty("XDG_STATE_HOME")
        .or_else(|| non_empty("HOME").map(|h| h.join(".local").join("state")))
        .or_else(|| non_empty("LOCALAPPDATA"))?;
    Some(dir.join("wlsub"))
}

/// The autosave file of this process for `project` (None: an untitled project) in `dir`.
pub fn autosave_path(dir: &Path, project: Option<&Path>) -> PathBuf {
    let pid = std::process::id();
    match project {
        None => dir.join(format!("untitled-{pid}.json")),
        Some(p) => {
            let stem: String = p
                .file_stem()
                .map(|s| s.to_string_lossy().into_owned())
                .unwrap_or_default()
                .chars()
                .filter(|c| c.is_alphanumeric() || *c == '-' || *c == '_')
                .take(40)
                .collect();
            let full = std::fs::canonicalize(p).unwrap_or_else(|_| p.to_path_buf());
            let hash = fnv1a(full.to_string_lossy().as_bytes());
            dir.join(format!("{stem}-{hash:016x}-{pid}.json"))
        }
    }
}

/// 64-bit FNV-1a: a stable hash of a path for file names.
fn fnv1a(bytes: &[u8]) -> u64 {
    bytes.iter().fold(0xcbf2_9ce4_8422_2325, |h, &b| {
        (h ^ u64::from(b)).wrapping_mul(0x0000_0100_0000_01b3)
    })
}

fn now_secs() -> u64 {
    SystemTime::now()
        .duration_since(UNIX_EPOCH)
        .map(|d| d.as_secs())
        .unwrap_or(0)
}

/// Writes an autosave file (creating its folder).
pub fn write_autosave(
    path: &Path,
    project: &Project,
    project_path: Option<&Path>,
) -> Result<(), FileError> {
    write_autosave_stamped(path, project, project_path, None)
}

/// [`write_autosave`] with the project file's stamp as the editor knew it
/// ([`Autosave::project_stamp`]).
pub fn write_autosave_stamped(
    path: &Path,
    project: &Project,
    project_path: Option<&Path>,
    project_stamp: Option<(Option<std::time::SystemTime>, u64)>,
) -> Result<(), FileError> {
    write_autosave_named(path, project, project_path, project_stamp, None)
}

/// [`write_autosave_stamped`] of an untitled project named after a file
/// ([`Autosave::named_after`]).
pub fn write_autosave_named(
    path: &Path,
    project: &Project,
    project_path: Option<&Path>,
    project_stamp: Option<(Option<std::time::SystemTime>, u64)>,
    named_after: Option<NamedAfter>,
) -> Result<(), FileError> {
    if let Some(dir) = path.parent() {
        std::fs::create_dir_all(dir).map_err(io_err(dir))?;
    }
    let data = Autosave {
        saved_at: now_secs(),
        pid: std::process::id(),
        project: project_path.map(Path::to_path_buf),
        project_stamp,
        document: project.clone(),
        named_after,
    };
    let json = serde_json::to_string(&data)
        .map_err(|e| FileError::Other(format!("cannot encode the autosave: {e}")))?;
    write_atomic(path, |w| w.write_all(json.as_bytes())).map_err(io_err(path))
}

/// Reads an autosave file; the message says why it cannot be used.
pub fn read_autosave(path: &Path) -> Result<Autosave, String> {
    let text = std::fs::read_to_string(path).map_err(|e| e.to_string())?;
    serde_json::from_str(&text).map_err(|e| {
        let m = e.to_string();
        if m.contains("newer wlsub") {
            m
        } else if e.is_eof() {
            "the file is truncated".to_owned()
        } else {
            format!("it is damaged ({m})")
        }
    })
}

/// An autosave found at start.
#[derive(Clone, Debug, PartialEq)]
pub enum Found {
    /// Usable: offer it.
    Usable {
        /// The file.
        path: PathBuf,
        /// What it holds.
        autosave: Box<Autosave>,
    },
    /// Unreadable: renamed aside.
    KeptAside {
        /// Where it is now.
        kept: PathBuf,
        /// Why it could not be used.
        reason: String,
    },
}

/// The lock a running editor holds in the autosave folder for as long as it runs (removed when
/// it is dropped; the system releases it anyway when the process ends).
#[derive(Debug)]
pub struct EditorLock {
    _file: std::fs::File,
    path: PathBuf,
}

impl Drop for EditorLock {
    fn drop(&mut self) {
        let _ = std::fs::remove_file(&self.path);
    }
}

fn lock_path(dir: &Path, pid: u32) -> PathBuf {
    dir.join(format!("editor-{pid}.lock"))
}

/// Takes this editor's lock in `dir` (creating the folder); None when that is not possible
/// (another editor of this process holds it, or the folder cannot be written), and then the
/// process number alone says that the editor runs.
pub fn lock_editor(dir: &Path) -> Option<EditorLock> {
    std::fs::create_dir_all(dir).ok()?;
    hold(lock_path(dir, std::process::id()))?.ok()
}

/// The lock file `path` (made if need be) held by this process: `None` if it cannot be
/// opened, the lock error if it cannot be held (another process holds it: `WouldBlock`).
fn hold(path: PathBuf) -> Option<Result<EditorLock, std::fs::TryLockError>> {
    let file = std::fs::OpenOptions::new()
        .create(true)
        .truncate(false)
        .write(true)
        .open(&path)
        .ok()?;
    Some(file.try_lock().map(|()| EditorLock { _file: file, path }))
}

/// Whether the editor of process `pid` that wrote autosaves into `dir` still runs: its lock is
/// held, or (without a lock file, as older versions wrote none) the process runs.
fn editor_running(dir: &Path, pid: u32) -> bool {
    if pid == std::process::id() {
        return true;
    }
    let path = lock_path(dir, pid);
    let Ok(file) = std::fs::File::open(&path) else {
        return process_running(pid);
    };
    match file.try_lock() {
        Ok(()) => {
            // Nobody holds it: the editor is gone, and so is its lock file.
            drop(file);
            let _ = std::fs::remove_file(&path);
            false
        }
        Err(std::fs::TryLockError::WouldBlock) => true,
        Err(std::fs::TryLockError::Error(_)) => process_running(pid),
    }
}

/// Whether process `pid` is running and not a zombie (on systems with `/proc`; elsewhere every
/// other process is taken as gone, so its autosave is offered).
fn process_running(pid: u32) -> bool {
    if pid == std::process::id() {
        return true;
    }
    let Ok(stat) = std::fs::read_to_string(Path::new("/proc").join(pid.to_string()).join("stat"))
    else {
        return false;
    };
    // `pid (name) S …`: the state follows the name, which may hold spaces and parentheses.
    let state = stat
        .rsplit_once(')')
        .and_then(|(_, rest)| rest.trim_start().chars().next());
    !matches!(state, Some('Z' | 'X') | None)
}

/// The pid in an autosave file name (`…-<pid>.json`).
fn pid_of(path: &Path) -> Option<u32> {
    path.file_stem()?.to_str()?.rsplit('-').next()?.parse().ok()
}

/// The autosave files in `dir` left by editors that are no longer running, newest first; the
/// unreadable ones are renamed aside (`….unreadable`) and reported.
pub fn find_orphans(dir: &Path) -> Vec<Found> {
    find_orphans_claimed(dir).0
}

/// The claims an editor holds on the autosaves it offers for recovery, by autosave file: a
/// lock beside each (`claim-<file>.lock`), so that another editor started meanwhile does not
/// offer the same work too (two Recovers made two copies of it that went their own ways).
/// The system releases a claim when its editor ends, however it ends.
#[derive(Debug, Default)]
pub struct Claims(Vec<(PathBuf, EditorLock)>);

impl Claims {
    /// Lets go of the claims on every autosave but those in `offered` (the ones answered:
    /// recovered, discarded, or left for later).
    pub fn keep_only(&mut self, offered: &[Found]) {
        self.0.retain(|(path, _)| {
            offered
                .iter()
                .any(|f| matches!(f, Found::Usable { path: p, .. } if p == path))
        });
    }
}

fn claim_path(autosave: &Path) -> Option<PathBuf> {
    let name = autosave.file_name()?.to_str()?;
    Some(autosave.with_file_name(format!("claim-{name}.lock")))
}

/// The claim on `autosave`: `Ok(None)` where no claim can be made (a folder that cannot be
/// written: the autosave is offered unclaimed, as before claims), `Err` when another running
/// editor holds it.
fn claim(autosave: &Path) -> Result<Option<EditorLock>, ()> {
    match claim_path(autosave).and_then(hold) {
        Some(Ok(lock)) => Ok(Some(lock)),
        Some(Err(std::fs::TryLockError::WouldBlock)) => Err(()),
        Some(Err(std::fs::TryLockError::Error(_))) | None => Ok(None),
    }
}

/// [`find_orphans`], each usable autosave claimed for this editor (see [`Claims`]); the ones
/// another running editor claimed are left to it.
pub fn find_orphans_claimed(dir: &Path) -> (Vec<Found>, Claims) {
    let mut claims = Claims::default();
    let Ok(read) = std::fs::read_dir(dir) else {
        return (Vec::new(), claims);
    };
    let mut usable = Vec::new();
    let mut aside = Vec::new();
    // The lock files, and the editors that left autosaves.
    let (mut locks, mut autosaved) = (Vec::new(), std::collections::HashSet::new());
    for entry in read.flatten() {
        let path = entry.path();
        let lock = entry.file_name().to_str().and_then(|n| {
            n.strip_prefix("editor-")?
                .strip_suffix(".lock")?
                .parse::<u32>()
                .ok()
        });
        if let Some(pid) = lock {
            locks.push(pid);
            continue;
        }
        // A claim of an autosave that is gone, held by nobody, goes.
        if let Some(target) = entry
            .file_name()
            .to_str()
            .and_then(|n| n.strip_prefix("claim-")?.strip_suffix(".lock"))
        {
            if !dir.join(target).exists() {
                drop(claim(&dir.join(target)));
            }
            continue;
        }
        if path.extension().and_then(|e| e.to_str()) != Some("json") {
            continue;
        }
        let pid = pid_of(&path);
        autosaved.extend(pid);
        if pid.is_some_and(|pid| editor_running(dir, pid)) {
            continue;
        }
        match read_autosave(&path) {
            Ok(autosave) => match claim(&path) {
                Err(()) => {}
                Ok(held) => {
                    if let Some(lock) = held {
                        claims.0.push((path.clone(), lock));
                    }
                    usable.push(Found::Usable {
                        path,
                        autosave: Box::new(autosave),
                    });
                }
            },
            Err(reason) => {
                let mut kept = path.clone().into_os_string();
                kept.push(".unreadable");
                let kept = PathBuf::from(kept);
                let reason = match std::fs::rename(&path, &kept) {
                    Ok(()) => reason,
                    Err(e) => format!("{reason}; it could not be renamed ({e})"),
                };
                aside.push(Found::KeptAside { kept, reason });
            }
        }
    }
    usable.sort_by_key(|f| match f {
        Found::Usable { autosave, .. } => std::cmp::Reverse(autosave.saved_at),
        Found::KeptAside { .. } => std::cmp::Reverse(0),
    });
    aside.extend(usable);
    // Locks that no running editor holds and no autosave belongs to (editors killed before
    // they autosaved anything) go; a lock with an autosave of its editor stays, to say that
    // the editor is gone (and `editor_running` above removed those nobody holds).
    for pid in locks.into_iter().filter(|p| !autosaved.contains(p)) {
        // Removes the file when nobody holds the lock.
        editor_running(dir, pid);
    }
    (aside, claims)
}

/// Removes an autosave file (after a save, or when the user discards it).
pub fn remove_autosave(path: &Path) {
    let _ = std::fs::remove_file(path);
}

/// How long ago `saved_at` was, in words: "less than a minute ago", "1 minute ago",
/// "5 minutes ago", "2 hours ago", "3 days ago".
pub fn format_age(saved_at: u64, now: u64) -> String {
    let age = now.saturating_sub(saved_at);
    let (n, unit) = match age {
        0..=59 => return "less than a minute ago".to_owned(),
        60..=3599 => (age / 60, "minute"),
        3600..=86_399 => (age / 3600, "hour"),
        _ => (age / 86_400, "day"),
    };
    format!("{n} {unit}{} ago", if n == 1 { "" } else { "s" })
}

/// [`format_age`] against the clock.
pub fn age_of(saved_at: u64) -> String {
    format_age(saved_at, now_secs())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::document::{Document, Workspace};

    fn temp_dir(name: &str) -> PathBuf {
        let dir =
            std::env::temp_dir().join(format!("wlsub-autosave-{name}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).expect("temp dir");
        dir
    }

    #[test]
    fn ages_read_as_people_say_them() {
        assert_eq!(format_age(1000, 1030), "less than a minute ago");
        assert_eq!(format_age(1000, 1060), "1 minute ago");
        assert_eq!(format_age(1000, 1119), "1 minute ago");
        assert_eq!(format_age(1000, 1000 + 300), "5 minutes ago");
        assert_eq!(format_age(0, 3600), "1 hour ago");
        assert_eq!(format_age(0, 3 * 86_400), "3 days ago");
    }

    #[test]
    fn each_process_and_project_has_its_own_file() {
        let dir = Path::new("/tmp/x");
        let a = autosave_path(dir, Some(Path::new("/home/u/a.json")));
        let b = autosave_path(dir, Some(Path::new("/home/v/a.json")));
        let u = autosave_path(dir, None);
        assert_ne!(a, b);
        assert_ne!(a, u);
        assert_eq!(pid_of(&a), Some(std::process::id()));
        assert_eq!(pid_of(&u), Some(std::process::id()));
    }

    #[test]
    fn orphans_are_offered_and_unreadable_files_kept_aside() {
        let dir = temp_dir("orphans");
        let project = Project::new(Document::example(), Workspace::Curves);
        // A file of a process that is not running (pid 0 never names a user process).
        let gone = dir.join("untitled-0.json");
        write_autosave(&gone, &project, None).expect("write");
        // One of this process: not an orphan.
        let mine = autosave_path(&dir, None);
        write_autosave(&mine, &project, None).expect("write");
        // A truncated one.
        let broken = dir.join("b-0000000000000001-0.json");
        std::fs::write(&broken, r#"{"saved_at": 5, "pid": 0, "proj"#).expect("write");
        let found = find_orphans(&dir);
        assert_eq!(found.len(), 2, "{found:?}");
        assert!(
            matches!(&found[0], Found::KeptAside { reason, .. } if reason.contains("truncated"))
        );
        assert!(matches!(&found[1], Found::Usable { path, .. } if *path == gone));
        assert!(!broken.exists());
        assert!(dir.join("b-0000000000000001-0.json.unreadable").exists());
        let _ = std::fs::remove_dir_all(&dir);
    }

    /// An editor whose lock is held runs; once nothing holds it, the editor is gone even when
    /// its process number names a running process (here process 1, always there), and its lock
    /// file goes. Without a lock file a zombie counts as gone, a live process as running.
    #[test]
    fn a_held_lock_and_not_the_process_number_says_an_editor_runs() {
        let dir = temp_dir("locks");
        let project = Project::new(Document::example(), Workspace::Curves);
        let autosave = dir.join("untitled-1.json");
        write_autosave(&autosave, &project, None).expect("write");
        let lock = lock_path(&dir, 1);
        let held = std::fs::File::create(&lock).expect("lock file");
        held.lock().expect("lock");
        assert!(find_orphans(&dir).is_empty(), "its editor runs");
        drop(held);
        let found = find_orphans(&dir);
        assert!(matches!(&found[..], [Found::Usable { path, .. }] if *path == autosave));
        assert!(!lock.exists(), "the dead editor's lock file is removed");

        // No lock file (an older editor): the process decides, and a zombie is gone.
        let _ = std::fs::remove_file(&autosave);
        let Ok(mut child) = std::process::Command::new("sleep").arg("30").spawn() else {
            eprintln!("no sleep: the process case is not tested");
            return;
        };
        let of_child = dir.join(format!("untitled-{}.json", child.id()));
        write_autosave(&of_child, &project, None).expect("write");
        assert!(find_orphans(&dir).is_empty(), "the process runs");
        let _ = child.kill();
        // Killed but not waited for: a zombie until `wait`.
        std::thread::sleep(std::time::Duration::from_millis(200));
        let found = find_orphans(&dir);
        assert!(matches!(&found[..], [Found::Usable { path, .. }] if *path == of_child));
        let _ = child.wait();

        // This editor's own lock: taken once, and released when dropped.
        let mine = lock_editor(&dir).expect("lock");
        assert!(lock_editor(&dir).is_none(), "held");
        drop(mine);
        assert!(!lock_path(&dir, std::process::id()).exists());
        let _ = std::fs::remove_dir_all(&dir);
    }

    /// Lock files of editors that died before they autosaved anything go at the next start;
    /// held ones stay.
    #[test]
    fn lock_files_nobody_holds_are_removed_at_start() {
        let dir = temp_dir("stale-locks");
        std::fs::create_dir_all(&dir).expect("dir");
        let dead = lock_path(&dir, 999_999_999);
        std::fs::File::create(&dead).expect("dead lock");
        let live = lock_path(&dir, 1);
        let held = std::fs::File::create(&live).expect("live lock");
        held.lock().expect("lock");
        assert!(find_orphans(&dir).is_empty());
        assert!(!dead.exists(), "the lock nobody holds is still there");
        assert!(live.exists(), "a held lock was removed");
        drop(held);
        let _ = std::fs::remove_dir_all(&dir);
    }
}
