//! The projects opened or saved last (File › Open recent): a short list in the user's state
//! folder beside the autosaves, shared by the user's editors. Each change reads the list on
//! disk first and writes it back atomically, so two editors add to one list instead of
//! overwriting each other's; a list that cannot be read is an empty one (it holds nothing
//! that is not elsewhere), never a reason to refuse to start, and is kept aside
//! (`recent.json.unreadable`) with a word, as unreadable autosaves are.

use std::io;
use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};
use wlsub_core::io::write_atomic;

/// The most projects the list keeps.
pub const MAX_RECENT_FILES: usize = 10;

/// The largest list file read (ten paths take a few KiB): anything larger is not the list.
const MAX_LIST_BYTES: u64 = 256 * 1024;

/// The list's file in the user's state folder (`$XDG_STATE_HOME/wlsub/recent.json`).
pub fn default_recent_path() -> Option<PathBuf> {
    Some(super::autosave::state_dir()?.join("recent.json"))
}

#[derive(Serialize, Deserialize)]
struct ListFile {
    version: u32,
    files: Vec<Entry>,
}

/// A project of the list as JSON holds it: its path as text, or (a path that is not UTF-8,
/// which JSON text cannot hold) its bytes.
#[derive(Serialize, Deserialize)]
#[serde(untagged)]
enum Entry {
    Text(PathBuf),
    Bytes { bytes: Vec<u8> },
}

impl Entry {
    fn of(path: &Path) -> Option<Entry> {
        if path.to_str().is_some() {
            return Some(Entry::Text(path.to_path_buf()));
        }
        #[cfg(unix)]
        {
            use std::os::unix::ffi::OsStrExt;
            Some(Entry::Bytes {
                bytes: path.as_os_str().as_bytes().to_vec(),
            })
        }
        #[cfg(not(unix))]
        None
    }

    fn path(self) -> Option<PathBuf> {
        match self {
            Entry::Text(p) => Some(p),
            #[cfg(unix)]
            Entry::Bytes { bytes } => {
                use std::os::unix::ffi::OsStrExt;
                Some(PathBuf::from(std::ffi::OsStr::from_bytes(&bytes)))
            }
            #[cfg(not(unix))]
            Entry::Bytes { .. } => None,
        }
    }
}

/// The list file at `list`, if there is one that reads (not too large, JSON, the list).
fn read_list(list: &Path) -> Option<ListFile> {
    let file = std::fs::File::open(list).ok()?;
    let mut bytes = Vec::new();
    io::Read::read_to_end(&mut io::Read::take(file, MAX_LIST_BYTES + 1), &mut bytes).ok()?;
    if bytes.len() as u64 > MAX_LIST_BYTES {
        return None;
    }
    serde_json::from_slice::<ListFile>(&bytes).ok()
}

/// The projects of a list file: absolute paths, each once, at most [`MAX_RECENT_FILES`].
fn files_of(read: ListFile) -> Vec<PathBuf> {
    let mut files: Vec<PathBuf> = Vec::new();
    for f in read.files.into_iter().filter_map(Entry::path) {
        if f.is_absolute() && !files.contains(&f) && files.len() < MAX_RECENT_FILES {
            files.push(f);
        }
    }
    files
}

/// The projects of the list at `list`, most recent first: absolute paths, each once, at most
/// [`MAX_RECENT_FILES`]; empty if there is no list or it cannot be read.
pub fn read_recent(list: &Path) -> Vec<PathBuf> {
    read_list(list).map(files_of).unwrap_or_default()
}

/// [`read_recent`] at the editor's start: a list file that is there but cannot be read (not
/// JSON, not the list, too large) is renamed aside to `….unreadable`, and the message says so.
pub fn read_recent_at_start(list: &Path) -> (Vec<PathBuf>, Option<String>) {
    if let Some(read) = read_list(list) {
        return (files_of(read), None);
    }
    if !list.is_file() {
        return (Vec::new(), None);
    }
    // `….unreadable`, or `….unreadable.2`, `.3`… beside earlier ones, which stay.
    let aside = |k: usize| {
        let mut kept = list.as_os_str().to_owned();
        kept.push(".unreadable");
        if k > 1 {
            kept.push(format!(".{k}"));
        }
        PathBuf::from(kept)
    };
    let kept = (1..1000)
        .map(aside)
        .find(|p| std::fs::symlink_metadata(p).is_err())
        .unwrap_or_else(|| aside(1000));
    let message = match std::fs::rename(list, &kept) {
        Ok(()) => format!(
            "The list of recent projects could not be read; it was kept as {} and a new one \
             is started",
            super::shown_path(&kept)
        ),
        Err(e) => format!(
            "The list of recent projects {} could not be read (nor renamed aside: {e})",
            super::shown_path(list)
        ),
    };
    (Vec::new(), Some(message))
}

fn write_list(list: &Path, files: &[PathBuf]) -> io::Result<()> {
    if let Some(dir) = list.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir)?;
    }
    let json = serde_json::to_string_pretty(&ListFile {
        version: 1,
        files: files.iter().filter_map(|f| Entry::of(f)).collect(),
    })
    .map_err(io::Error::other)?;
    write_atomic(list, |w| w.write_all(json.as_bytes()))
}

/// Puts `project` first in the list at `list` (made absolute; a path that is not valid
/// Unicode is kept as its bytes, which JSON text cannot hold) and returns the list.
pub fn remember_recent(list: &Path, project: &Path) -> io::Result<Vec<PathBuf>> {
    let project = std::path::absolute(project)?;
    let mut files = read_recent(list);
    if Entry::of(&project).is_none() {
        return Ok(files);
    }
    // One file under two names (a link to it) is listed once, under the name used last.
    let real = std::fs::canonicalize(&project).ok();
    files.retain(|f| *f != project && (real.is_none() || std::fs::canonicalize(f).ok() != real));
    files.insert(0, project);
    files.truncate(MAX_RECENT_FILES);
    write_list(list, &files)?;
    Ok(files)
}

/// Takes `project` off the list at `list` and returns the list.
pub fn forget_recent(list: &Path, project: &Path) -> io::Result<Vec<PathBuf>> {
    let mut files = read_recent(list);
    files.retain(|f| f != project);
    write_list(list, &files)?;
    Ok(files)
}

/// Empties the list at `list`.
pub fn clear_recent(list: &Path) -> io::Result<()> {
    write_list(list, &[])
}

/// How the menu names a project of the list: its file name, and its folder (with the home
/// folder as `~`) so that two projects of one name in two folders can be told apart.
pub fn recent_label(project: &Path) -> String {
    let name = super::shown_file_name(project);
    let Some(folder) = project.parent().filter(|d| !d.as_os_str().is_empty()) else {
        return name;
    };
    let home = std::env::var_os("HOME")
        .filter(|h| !h.is_empty())
        .map(PathBuf::from);
    let folder = match home.as_deref().and_then(|h| folder.strip_prefix(h).ok()) {
        Some(rest) if rest.as_os_str().is_empty() => "~".to_owned(),
        Some(rest) => format!("~/{}", crate::files::shown_path(rest)),
        None => crate::files::shown_path(folder),
    };
    format!("{name} — {folder}")
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    fn temp_dir(name: &str) -> PathBuf {
        let dir = std::env::temp_dir().join(format!("wlsub-recent-{name}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).expect("temp dir");
        dir
    }

    #[test]
    fn the_list_keeps_the_last_ten_projects_most_recent_first_each_once() {
        let dir = temp_dir("order");
        // In a folder that does not exist yet, as on a first start.
        let list = dir.join("state").join("wlsub").join("recent.json");
        assert!(read_recent(&list).is_empty());
        for i in 0..12 {
            remember_recent(&list, &dir.join(format!("p{i}.json"))).expect("remember");
        }
        let again = remember_recent(&list, &dir.join("p5.json")).expect("remember");
        let names: Vec<String> = read_recent(&list)
            .iter()
            .map(|p| {
                p.file_name()
                    .unwrap_or_default()
                    .to_string_lossy()
                    .into_owned()
            })
            .collect();
        assert_eq!(
            names,
            ["p5", "p11", "p10", "p9", "p8", "p7", "p6", "p4", "p3", "p2"]
                .map(|n| format!("{n}.json"))
        );
        assert_eq!(again, read_recent(&list));
        let left = forget_recent(&list, &dir.join("p11.json")).expect("forget");
        assert_eq!(left.len(), 9);
        assert!(!left.contains(&dir.join("p11.json")));
        clear_recent(&list).expect("clear");
        assert!(read_recent(&list).is_empty());
        let _ = std::fs::remove_dir_all(&dir);
    }

    /// A project whose name is not UTF-8 is listed as its bytes, beside the others, and comes
    /// back as the same path (it was left off the list without a word).
    #[cfg(unix)]
    #[test]
    fn a_project_whose_name_is_not_utf8_is_listed() {
        use std::os::unix::ffi::OsStrExt;
        let dir = temp_dir("bytes");
        let list = dir.join("recent.json");
        let odd = dir.join(std::ffi::OsStr::from_bytes(b"caf\xe9.json"));
        let plain = dir.join("plain.json");
        remember_recent(&list, &plain).expect("remember");
        let files = remember_recent(&list, &odd).expect("remember");
        assert_eq!(files, [odd.clone(), plain.clone()]);
        assert_eq!(read_recent(&list), [odd.clone(), plain.clone()]);
        // The text file holds the plain path as text and the other as its bytes.
        let text = std::fs::read_to_string(&list).expect("JSON text");
        assert!(
            text.contains("plain.json") && text.contains("\"bytes\""),
            "{text}"
        );
        assert_eq!(forget_recent(&list, &odd).expect("forget"), [plain]);
        let _ = std::fs::remove_dir_all(&dir);
    }

    #[cfg(unix)]
    #[test]
    fn a_project_and_a_link_to_it_are_listed_once() {
        let dir = temp_dir("link");
        let list = dir.join("recent.json");
        let (file, link) = (dir.join("p.json"), dir.join("link.json"));
        std::fs::write(&file, "{}").expect("write");
        std::os::unix::fs::symlink(&file, &link).expect("link");
        remember_recent(&list, &file).expect("remember");
        let files = remember_recent(&list, &link).expect("remember");
        assert_eq!(files, [link]);
        let _ = std::fs::remove_dir_all(&dir);
    }

    #[test]
    fn a_relative_path_is_kept_absolute() {
        let dir = temp_dir("relative");
        let list = dir.join("recent.json");
        let files = remember_recent(&list, Path::new("some/where.json")).expect("remember");
        assert_eq!(files.len(), 1);
        assert!(files[0].is_absolute() && files[0].ends_with("some/where.json"));
        let _ = std::fs::remove_dir_all(&dir);
    }

    #[test]
    fn two_projects_of_one_name_are_told_apart_by_their_folders() {
        let a = recent_label(Path::new("/data/a/fit.json"));
        let b = recent_label(Path::new("/data/b/fit.json"));
        assert_eq!(a, "fit.json — /data/a");
        assert_ne!(a, b);
    }

    proptest! {
        /// Whatever the list's file holds, reading it gives at most ten absolute paths, each
        /// once, and a new project can still be remembered over it.
        #[test]
        fn any_bytes_read_as_a_list(bytes in proptest::collection::vec(any::<u8>(), 0..300)) {
            let dir = std::env::temp_dir().join(format!("wlsub-recent-any-{}", std::process::id()));
            let _ = std::fs::create_dir_all(&dir);
            let list = dir.join("recent.json");
            std::fs::write(&list, &bytes).expect("write");
            let files = read_recent(&list);
            prop_assert!(files.len() <= MAX_RECENT_FILES);
            prop_assert!(files.iter().all(|f| f.is_absolute()));
            let files = remember_recent(&list, &dir.join("p.json")).expect("remember");
            prop_assert_eq!(files.first(), Some(&dir.join("p.json")));
        }

    }
}
