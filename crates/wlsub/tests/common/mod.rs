//! What the command-line tests share: running the built binary, its output as text, and a
//! temporary folder that is removed afterwards.

#![allow(dead_code)]

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

/// Runs `wlsub ARGS` and waits for it.
pub fn wlsub(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_wlsub"))
        .args(args)
        .output()
        .expect("run wlsub")
}

/// Runs `wlsub ARGS` with `input` on its standard input and waits for it.
pub fn wlsub_with_stdin(args: &[&str], input: &[u8]) -> Output {
    use std::io::Write;
    let mut child = Command::new(env!("CARGO_BIN_EXE_wlsub"))
        .args(args)
        .stdin(std::process::Stdio::piped())
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .expect("run wlsub");
    if let Some(mut stdin) = child.stdin.take() {
        stdin.write_all(input).expect("write stdin");
    }
    child.wait_with_output().expect("wait for wlsub")
}

/// Standard output as text.
pub fn stdout(o: &Output) -> String {
    String::from_utf8_lossy(&o.stdout).into_owned()
}

/// Standard error as text.
pub fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// A path as an argument.
/// Runs `wlsub ARGS`, which must succeed, and returns the peak resident memory it reports
/// (`WLSUB_REPORT_PEAK`), in bytes.
pub fn peak_bytes(args: &[&str]) -> u64 {
    let o = Command::new(env!("CARGO_BIN_EXE_wlsub"))
        .args(args)
        .env("WLSUB_REPORT_PEAK", "1")
        .output()
        .expect("run wlsub");
    let err = stderr(&o);
    assert!(o.status.success(), "{err}");
    err.lines()
        .find_map(|l| {
            l.strip_prefix("peak resident memory: ")?
                .strip_suffix(" bytes")?
                .parse()
                .ok()
        })
        .unwrap_or_else(|| panic!("no peak in: {err}"))
}

/// The bytes `wlsub ARGS` needs, from its refusal under a budget of one byte.
pub fn need_bytes(args: &[&str]) -> u64 {
    let o = wlsub(&[args, &["--max-memory", "1"]].concat());
    let err = stderr(&o);
    err.split_once("needs ")
        .and_then(|(_, rest)| rest.split_once(" bytes"))
        .and_then(|(n, _)| n.parse().ok())
        .unwrap_or_else(|| panic!("no need in: {err}"))
}

pub fn s(p: &Path) -> &str {
    p.to_str().expect("utf-8 path")
}

/// A folder of its own for one test, removed when dropped.
pub struct TempDir(pub PathBuf);

impl TempDir {
    /// A new empty folder named after the test.
    pub fn new(name: &str) -> Self {
        let p = std::env::temp_dir().join(format!("wlsub-test-{name}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&p);
        std::fs::create_dir_all(&p).expect("temp dir");
        TempDir(p)
    }

    /// Writes `content` to the file `name` in the folder.
    pub fn file(&self, name: &str, content: impl AsRef<[u8]>) -> PathBuf {
        let p = self.0.join(name);
        std::fs::write(&p, content).expect("write");
        p
    }

    /// The path of `name` in the folder.
    pub fn path(&self, name: &str) -> PathBuf {
        self.0.join(name)
    }
}

impl Drop for TempDir {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.0);
    }
}
