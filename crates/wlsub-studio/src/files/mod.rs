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
/// names apart, where a replacement character would not).
pub fn shown_path(path: &std::path::Path) -> String {
    fn push(shown: &mut String, text: &str) {
        for c in text.chars() {
            if c.is_control() {
                shown.extend(c.escape_default());
            } else {
                shown.push(c);
            }
        }
    }
    let mut shown = String::new();
    #[cfg(unix)]
    {
        use std::os::unix::ffi::OsStrExt;
        for chunk in path.as_os_str().as_bytes().utf8_chunks() {
            push(&mut shown, chunk.valid());
            for b in chunk.invalid() {
                shown.push_str(&format!("\\x{b:02X}"));
            }
        }
    }
    #[cfg(not(unix))]
    push(&mut shown, &path.to_string_lossy());
    shown
}
