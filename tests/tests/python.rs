//! The Python package end to end: `pip install ./crates/wlsub-py` into a virtual environment
//! under the target directory, then its pytest suite (`crates/wlsub-py/tests`).
//!
//! Needs `python3` (3.9 or newer, with `venv`) and the network the first time (maturin, numpy,
//! pytest from PyPI); later runs reuse the environment and the build directory. Without Python
//! this test fails, it does not skip. `WLSUB_PYTHON` picks another interpreter.

use std::ffi::OsStr;
use std::path::{Path, PathBuf};
use std::process::Command;

/// The PyPI packages the build and the tests need.
const REQUIREMENTS: &[&str] = &["maturin>=1.9,<2", "numpy>=1.21", "pytest>=7"];

fn run(what: &str, cmd: &mut Command) {
    let status = cmd.status().unwrap_or_else(|e| {
        panic!(
            "{what}: cannot run {:?}: {e}. The Python tests need Python 3.9 or newer with venv and pip \
             (Debian: apt-get install python3 python3-venv python3-pip)",
            cmd.get_program()
        )
    });
    assert!(status.success(), "{what} failed ({status}): {cmd:?}");
}

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .expect("the tests crate sits in the workspace root")
        .to_path_buf()
}

#[test]
fn python_package_installs_and_passes_its_tests() {
    let tmp = Path::new(env!("CARGO_TARGET_TMPDIR"));
    let venv = tmp.join("python-venv");
    let bin = venv.join("bin");
    let python = bin.join("python");
    if !python.exists() {
        let interpreter = std::env::var_os("WLSUB_PYTHON").unwrap_or_else(|| "python3".into());
        run(
            "creating the virtual environment",
            Command::new(&interpreter)
                .args([OsStr::new("-m"), OsStr::new("venv")])
                .arg(&venv),
        );
    }
    // maturin is found on PATH by the build backend, as in an activated environment.
    let path = std::env::join_paths(std::iter::once(bin.clone()).chain(std::env::split_paths(
        &std::env::var_os("PATH").unwrap_or_default(),
    )))
    .expect("PATH");
    let pip = |args: &[&str]| {
        let mut c = Command::new(&python);
        c.args(["-m", "pip", "--disable-pip-version-check", "--quiet"])
            .args(args)
            .env("PATH", &path)
            .env("VIRTUAL_ENV", &venv)
            .current_dir(root());
        c
    };
    run(
        "installing maturin, numpy and pytest",
        pip(&["install"]).args(REQUIREMENTS),
    );
    // The documented command, with the build in its own directory (the outer cargo owns
    // target/'s lock) and the backend from the environment rather than a fresh download.
    run(
        "pip install ./crates/wlsub-py",
        pip(&[
            "install",
            "--no-build-isolation",
            "--no-deps",
            "--force-reinstall",
            "./crates/wlsub-py",
        ])
        .env("CARGO_TARGET_DIR", tmp.join("wlsub-py-build")),
    );
    run(
        "pytest crates/wlsub-py/tests",
        Command::new(&python)
            .args([
                "-m",
                "pytest",
                "-q",
                "-p",
                "no:cacheprovider",
                "crates/wlsub-py/tests",
            ])
            .env("PATH", &path)
            .current_dir(root()),
    );
}
