//! Files: projects, autosave, imports and exports. Every file is written with
//! [`wlsub_core::io::write_atomic`], so a failed write leaves the old file intact.

pub mod autosave;
pub mod dialog;
pub mod export;
pub mod project;
pub mod recent;

pub use autosave::*;
pub use export::*;
pub use project::*;
pub use recent::*;

/// `path` for a message or a menu: its control characters escaped (`\n`) and, on Unix, its
/// bytes that are not UTF-8 written as `\xE9` (which every font draws, and which tells such
/// names apart, where a replacement character would not) and its backslashes doubled.
pub fn shown_path(path: &std::path::Path) -> String {
    // Control characters as the command line's messages escape them.
    let push = |shown: &mut String, text: &str| {
        shown.push_str(&wlsub_core::error::sanitize(text, usize::MAX));
    };
    let mut shown = String::new();
    #[cfg(unix)]
    {
        use std::os::unix::ffi::OsStrExt;
        for chunk in path.as_os_str().as_bytes().utf8_chunks() {
            // A backslash of the name itself is doubled, so that `caf\xE9` (written so) and
            // the name with that byte never look alike.
            push(&mut shown, &chunk.valid().replace('\\', "\\\\"));
            for b in chunk.invalid() {
                shown.push_str(&format!("\\x{b:02X}"));
            }
        }
    }
    #[cfg(not(unix))]
    push(&mut shown, &path.to_string_lossy());
    shown
}

/// The file name of `path` as [`shown_path`] shows it (the whole path where it has none, as
/// `/` or `..`).
pub fn shown_file_name(path: &std::path::Path) -> String {
    path.file_name()
        .map_or_else(|| shown_path(path), |n| shown_path(std::path::Path::new(n)))
}

#[cfg(test)]
mod tests {
    /// Names are shown on one line, each as itself: a byte that is not UTF-8 as `\xE9`, a
    /// backslash of the name doubled (so the two never look alike), a newline as `\n`.
    #[cfg(unix)]
    #[test]
    fn names_show_each_as_itself_on_one_line() {
        use std::os::unix::ffi::OsStrExt;
        use std::path::Path;
        let bytes = Path::new(std::ffi::OsStr::from_bytes(b"/tmp/caf\xe9.json"));
        assert_eq!(super::shown_path(bytes), "/tmp/caf\\xE9.json");
        assert_eq!(
            super::shown_path(Path::new("/tmp/caf\\xE9.json")),
            "/tmp/caf\\\\xE9.json"
        );
        assert_eq!(super::shown_path(Path::new("d\nir/é.csv")), "d\\nir/é.csv");
    }
}
