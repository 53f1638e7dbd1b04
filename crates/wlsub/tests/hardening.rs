//! The command line on bad and extreme input: one clear line on stderr, nothing written, never a
//! panic; and the inputs that once made it hang, abort or answer wrongly.

mod common;

use std::path::{Path, PathBuf};

use proptest::prelude::*;
use serde_json::Value;

use common::{TempDir, s, stderr, wlsub};

/// A clean failure: non-zero exit (not a signal), one short line on stderr that contains
/// `needle`, no control characters, and no output file.
fn fails(args: &[&str], needle: &str, output: &Path) -> String {
    let o = wlsub(args);
    let err = stderr(&o);
    assert!(
        matches!(o.status.code(), Some(1 | 2)),
        "{args:?}: status {:?}: {err}",
        o.status
    );
    assert_eq!(err.trim_end().lines().count(), 1, "not one line: {err}");
    assert!(err.starts_with("error: "), "{err}");
    assert!(err.len() < 600, "{} bytes: {err}", err.len());
    assert!(
        !err.trim_end().chars().any(char::is_control),
        "control characters: {err:?}"
    );
    assert!(err.contains(needle), "'{needle}' not in: {err}");
    assert!(!output.exists(), "output written on failure");
    err
}

const POINTS: &[u8] = b"0,0\n1,1\n2,0\n3,1\n4,0\n5,1\n6,0\n7,1\n";

#[test]
fn options_that_do_not_apply_are_refused_and_robust_studies_say_what_they_are() {
    let dir = TempDir::new("inapplicable");
    let input = dir.file("in.csv", POINTS);
    let out = dir.path("out.csv");
    fails(
        &["refine", s(&input), "-o", s(&out), "--flip-normals"],
        "--flip-normals turns surfaces over",
        &out,
    );
    fails(
        &["refine", s(&input), "-o", s(&out), "--robust-levels", "5"],
        "--robust-levels applies to robust schemes",
        &out,
    );
    fails(&["mask", "--robust-levels", "2"], "--robust-levels", &out);
    // The defaults said out loud are no mistake (as in Python): one robust level of no robust
    // mode, and extrapolated ends for a net and a mesh, which always extrapolate.
    for args in [
        &["mask", "--robust", "none", "--robust-levels", "1"][..],
        &[
            "mask",
            "--mesh",
            "--face-sides",
            "5",
            "--ends",
            "extrapolate",
        ][..],
        &[
            "analyze",
            "--mesh",
            "--face-sides",
            "5",
            "--ends",
            "Extrapolate",
        ][..],
    ] {
        let o = wlsub(args);
        assert!(o.status.success(), "{args:?}: {}", stderr(&o));
    }
    let net = dir.file(
        "net.csv",
        "0,0,0\n1,0,0\n2,0,1\n0,1,0\n1,1,1\n2,1,0\n0,2,0\n1,2,0\n2,2,1\n",
    );
    let (plain, said) = (dir.path("plain.csv"), dir.path("said.csv"));
    for (out, extra) in [(&plain, &[][..]), (&said, &["--ends", "extrapolate"][..])] {
        let mut args = vec!["refine", s(&net), "-o", s(out), "--grid", "3x3"];
        args.extend_from_slice(extra);
        let o = wlsub(&args);
        assert!(o.status.success(), "{args:?}: {}", stderr(&o));
    }
    assert_eq!(
        std::fs::read(&plain).expect("plain"),
        std::fs::read(&said).expect("said")
    );
    let o = wlsub(&[
        "refine",
        s(&input),
        "-o",
        s(&out),
        "--robust",
        "bisquare",
        "--robust-levels",
        "2",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    // The analysis and mask of a robust scheme are of its linear scheme, and say so.
    let note = "the robust mode is non-linear; these are the numbers of its linear scheme";
    for args in [
        &["analyze", "--robust", "bisquare"][..],
        &["mask", "--robust", "l1"][..],
    ] {
        let o = wlsub(args);
        assert!(o.status.success(), "{args:?}: {}", stderr(&o));
        let text = String::from_utf8_lossy(&o.stdout).to_string();
        assert!(text.contains(&format!("note: {note}")), "{args:?}: {text}");
        let json_args: Vec<&str> = args.iter().copied().chain(["--json"]).collect();
        let o = wlsub(&json_args);
        let v: Value = serde_json::from_slice(&o.stdout).expect("json");
        assert_eq!(v["note"], note, "{json_args:?}");
    }
    let o = wlsub(&["analyze", "--json"]);
    let v: Value = serde_json::from_slice(&o.stdout).expect("json");
    assert!(v.get("note").is_none(), "a linear scheme has no note");
}

#[test]
fn csv_reader_errors_on_the_command_line() {
    let dir = TempDir::new("csv");
    let out = dir.path("out.csv");
    let o = s(&out);
    let bom = dir.file("bom.csv", b"\xef\xbb\xbf0,0\n1,1\n2,0\n3,1\n");
    let r = wlsub(&["refine", s(&bom), "-o", o, "--levels", "1", "--closed"]);
    assert!(r.status.success(), "{}", stderr(&r));
    let text = std::fs::read_to_string(&out).expect("out");
    assert_eq!(
        text.lines().count(),
        8,
        "a BOM must not drop the first point"
    );
    std::fs::remove_file(&out).expect("rm");

    let typo = dir.file("typo.csv", b"1,2,x\n3,4\n5,6\n7,8\n");
    fails(
        &["refine", s(&typo), "-o", o],
        "line 1: 'x' is not a number",
        &out,
    );
    let json = dir.file("p.json", br#"{"points": [[0,0],[1,1],[2,0],[3,1]]}"#);
    fails(&["refine", s(&json), "-o", o], "JSON, not CSV", &out);
    let huge = dir.file("huge.csv", b"1,2\n1e309,4\n");
    fails(
        &["refine", s(&huge), "-o", o],
        "line 2: '1e309' is out of the range of f64",
        &out,
    );
    let err = fails(&["refine", s(&dir.0), "-o", o], "Is a directory", &out);
    assert_eq!(err.matches("Is a directory").count(), 1, "{err}");
    fails(
        &["refine", "/dev/zero", "-o", o],
        "line 1: the line is longer than 65536 bytes",
        &out,
    );
    // (No CR: a lone CR ends a line.)
    let token = format!("1,{}\n", "x\u{7}\u{1d}".repeat(20_000));
    let long = dir.file("long.csv", token.as_bytes());
    fails(&["refine", s(&long), "-o", o], "characters)", &out);
}

#[test]
fn wide_exact_surface_masks_are_fast_and_say_fractions_were_skipped() {
    let o = wlsub(&[
        "mask",
        "--surface",
        "--fit",
        "total",
        "--weight",
        "inverse",
        "--nu",
        "32",
        "--arity",
        "16",
        "--json",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let v: Value = serde_json::from_slice(&o.stdout).expect("JSON");
    let warnings = v["warnings"].as_array().expect("warnings");
    assert!(
        warnings.iter().any(|w| w
            .as_str()
            .is_some_and(|w| w.contains("exact fractions were skipped"))),
        "{warnings:?}"
    );
    let o = wlsub(&[
        "mask",
        "--surface",
        "--weight",
        "inverse",
        "--nu",
        "8",
        "--degree",
        "16",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let text = String::from_utf8_lossy(&o.stdout);
    assert!(
        text.contains("warning: level 0: exact fractions were skipped"),
        "{text}"
    );
}

#[test]
fn levels_and_combinations_are_refused_or_handled() {
    let dir = TempDir::new("levels");
    let out = dir.path("out.csv");
    let o = s(&out);
    // cosine at 4294967295 is the stationary limit (LS), not level -1's rules.
    let at = |level: &str| -> Value {
        let r = wlsub(&["mask", "--weight", "cosine", "--level", level, "--json"]);
        assert!(r.status.success(), "{}", stderr(&r));
        serde_json::from_slice(&r.stdout).expect("JSON")
    };
    let far = at("4294967295");
    assert_eq!(far["level"], 4294967295u64);
    let w = far["rules"][0]["weights"].as_array().expect("weights");
    let want = [11.0 / 24.0, 8.0 / 24.0, 5.0 / 24.0];
    for (w, e) in w.iter().zip(want) {
        assert!((w.as_f64().expect("f64") - e).abs() < 1e-12, "{w}");
    }
    let r = wlsub(&["mask", "--basis", "trig:0.5", "--level", "600"]);
    assert!(r.status.success(), "{}", stderr(&r));
    let points = dir.file("p.csv", POINTS);
    fails(
        &[
            "refine",
            s(&points),
            "-o",
            o,
            "--weight",
            "cosine",
            "--start-level",
            "4294967295",
            "--levels",
            "2",
        ],
        "past the last level",
        &out,
    );
    fails(
        &[
            "mask",
            "--surface",
            "--fit",
            "tensor",
            "--combine",
            "radial",
        ],
        "radial weights are for total-degree fits",
        &out,
    );
    let circle: String = (0..12)
        .map(|i| {
            let t = std::f64::consts::TAU * i as f64 / 12.0;
            format!("{},{}\n", t.cos(), t.sin())
        })
        .collect();
    let circle = dir.file("circle.csv", circle.as_bytes());
    fails(
        &[
            "refine",
            s(&circle),
            "-o",
            o,
            "--basis",
            "trig:auto",
            "--closed",
            "--start-level",
            "3",
        ],
        "ω = 2π·2^3/12 = 4.18879",
        &out,
    );
}

#[test]
fn echoed_tokens_are_short_and_escaped() {
    let out = PathBuf::from("never-written.csv");
    let err = fails(&["mask", "--weight", "tricube:1e-300"], "1e-300", &out);
    assert!(err.len() < 300, "{err}");
    let token = "z".repeat(100_000);
    fails(&["mask", "--weight", &token], "(100000 characters)", &out);
    fails(&["mask", "--window", "od\r\u{1d}d"], "\\r\\u{1d}", &out);
    fails(&["mask", "--nu", &"9".repeat(100_000)], "--nu", &out);
    fails(&["mask", "--nu", "x\ry"], "'x\\ry'", &out);
    fails(&["mask", "--bogus\u{1b}[31m"], "unexpected argument", &out);
    fails(&["mask", "--nu"], "--nu", &out);
}

/// Usage errors say what is missing or expected, suggest the option meant, and point at the
/// subcommand's own help.
#[test]
fn usage_errors_name_what_is_wrong_and_the_subcommand_help() {
    let out = PathBuf::from("never-written.csv");
    let input = concat!(env!("CARGO_MANIFEST_DIR"), "/../../assets/data/circle8.csv");
    let err = fails(
        &["refine", input, "--levels", "1"],
        "missing --output",
        &out,
    );
    assert!(err.contains("see 'wlsub refine --help'"), "{err}");
    fails(&["export", "-o", "x.obj"], "missing <PROJECT>", &out);
    fails(
        &["refine", input, "-o", "-", "--format", "xml"],
        "(one of csv, obj, json)",
        &out,
    );
    fails(
        &["refine", input, "-o", "x.csv", "--level", "3"],
        "(did you mean '--levels'?)",
        &out,
    );
    fails(
        &["refine", input, "-o"],
        "'--output <OUTPUT>' needs a value",
        &out,
    );
    fails(&["mask", "--bogus"], "see 'wlsub mask --help'", &out);
    // A hidden name is no extension, and the message says so (and writes nothing).
    let hidden = PathBuf::from(".csv");
    fails(
        &["refine", input, "-o", ".csv"],
        "a name that starts with a dot has no extension; name the file, e.g. out.csv",
        &hidden,
    );
    fails(
        &["refine", input, "-o", "x.txt"],
        "use a .csv, .obj or .json file name",
        &PathBuf::from("x.txt"),
    );
    // Options of curves are refused for a mesh, as --closed is.
    let cube = concat!(env!("CARGO_MANIFEST_DIR"), "/../../assets/meshes/cube.obj");
    let obj = PathBuf::from("never-written.obj");
    fails(
        &[
            "refine",
            cube,
            "-o",
            "never-written.obj",
            "--with",
            "curvature",
        ],
        "--with curvature is for curves",
        &obj,
    );
    fails(
        &["refine", cube, "-o", "never-written.obj", "--ends", "clamp"],
        "--ends applies to curves",
        &obj,
    );
}

/// Counts say what is wrong with them: negative, not whole, not in digits, too large, not a
/// number; a mistyped subcommand is named as one, with the nearest, instead of opening the
/// editor on a missing project file.
#[test]
fn counts_and_subcommands_say_what_is_wrong_with_them() {
    let out = PathBuf::from("never-written.csv");
    let input = concat!(env!("CARGO_MANIFEST_DIR"), "/../../assets/data/circle8.csv");
    let refine = |levels: &str, needle: &str| {
        fails(
            &[
                "refine",
                input,
                "-o",
                "never-written.csv",
                "--levels",
                levels,
            ],
            needle,
            &out,
        )
    };
    refine(
        "-1",
        "invalid value '-1' for '--levels <LEVELS>': must be 0 or more",
    );
    refine("1.5", "must be a whole number");
    refine("1e3", "must be written in digits only");
    refine("+2", "must be written in digits only");
    refine("4294967296", "must be at most 4294967295");
    refine("four", "is not a number");
    refine(" 2", "has spaces around it");
    fails(
        &["mask", "--nu", "-2"],
        "'--nu <NU>': ν must be between 1 and 32",
        &out,
    );
    // The other refusals of a parameter with a range end with it.
    fails(
        &["mask", "--degree", "2.5"],
        "'--degree <DEGREE>': must be a whole number; the degree must be between 0 and 16",
        &out,
    );
    fails(
        &["mask", "--arity", "-3"],
        "'--arity <ARITY>': the arity b must be between 2 and 16",
        &out,
    );
    fails(&["conics", "--points", "-3"], "must be 0 or more", &out);
    // A count the run could not finish in years is refused at once.
    fails(
        &["noise", "--draws", "1000000000"],
        "--draws must be from 1 to 1000",
        &out,
    );
    fails(
        &["noise", "--draws", "0"],
        "--draws must be from 1 to 1000",
        &out,
    );
    fails(
        &["refine", input, "-o", "x.csv", "--max-points", "-5"],
        "must be 0 or more",
        &out,
    );
    fails(&["analyze", "--level", "-1"], "must be 0 or more", &out);
    // The count is still read: 0 levels copies the polygon.
    let dir = TempDir::new("counts");
    let copy = dir.path("copy.csv");
    let o = wlsub(&[
        "refine",
        input,
        "-o",
        copy.to_str().expect("utf-8"),
        "--levels",
        "0",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert_eq!(
        std::fs::read_to_string(&copy)
            .expect("written")
            .lines()
            .count(),
        8
    );

    // Options of nets refused for curves, and of curves for nets.
    let net = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../assets/data/heightfield6x6.csv"
    );
    let obj = PathBuf::from("never-written.obj");
    fails(
        &[
            "refine",
            input,
            "-o",
            "never-written.csv",
            "--fit",
            "tensor",
        ],
        "--fit and --combine are for surfaces",
        &out,
    );
    fails(
        &[
            "refine",
            input,
            "-o",
            "never-written.csv",
            "--combine",
            "radial",
        ],
        "--fit and --combine are for surfaces",
        &out,
    );
    fails(
        &["refine", input, "-o", "never-written.csv", "--wrap", "uv"],
        "--wrap is for control nets",
        &out,
    );
    fails(
        &[
            "refine",
            net,
            "--grid",
            "6x6",
            "-o",
            "never-written.obj",
            "--closed",
        ],
        "--closed is for curves; a control net closes with --wrap",
        &obj,
    );

    // conics checks its sizes before sampling the circle (a 4-billion-point circle aborted).
    fails(
        &["conics", "--points", "4294967295", "--levels", "1"],
        "4294967295 points refined 1 level make 8589934590 points, more than the 50000000",
        &out,
    );
    fails(&["conics", "--points", "3"], "give at least 5", &out);

    // An OBJ given where CSV is read says so (its `o` line was taken as a header).
    let cube = concat!(env!("CARGO_MANIFEST_DIR"), "/../../assets/meshes/cube.obj");
    let dir = TempDir::new("obj-as-csv");
    let unnamed = dir.path("cube-without-extension");
    std::fs::copy(cube, &unnamed).expect("copy");
    fails(
        &["refine", s(&unnamed), "-o", "never-written.csv"],
        "this is OBJ, not CSV: a mesh is read from a file whose name ends in .obj",
        &out,
    );
    fails(
        &["refine", cube, "--grid", "2x4", "-o", "never-written.csv"],
        "--grid is for control nets in CSV; an .obj file is refined as a mesh: drop --grid",
        &out,
    );
    fails(
        &[
            "refine",
            net,
            "--grid",
            "6x6",
            "-o",
            "never-written.csv",
            "--with",
            "curvature",
        ],
        "--with curvature is for curves; a net refines to a surface",
        &out,
    );
    // Options that would do nothing are refused.
    fails(&["mask", "--face-sides", "4"], "missing --mesh", &out);
    fails(&["analyze", "--face-sides", "4"], "missing --mesh", &out);
    fails(
        &["mask", "--robust", "bisquare", "--robust-levels", "0"],
        "robust levels 0 would refit no level with the bisquare weights",
        &out,
    );

    let err = fails(&["refin"], "(did you mean 'refine'?)", &out);
    assert!(
        err.contains("'refin' is neither a subcommand nor a project file"),
        "{err}"
    );
    assert!(err.contains("mask, refine, analyze"), "{err}");
    let o = wlsub(&["refin"]);
    assert_eq!(o.status.code(), Some(2));
    fails(&["anlyze"], "(did you mean 'analyze'?)", &out);
    let err = fails(
        &["frobnicate"],
        "neither a subcommand nor a project file",
        &out,
    );
    assert!(!err.contains("did you mean"), "{err}");
}

/// `refine` says what `mask` says about the rules it applies: a fit near a singular basis (a
/// trigonometric basis with ω close to π over a unit spacing) is badly conditioned.
#[test]
fn refine_warns_of_badly_conditioned_rules_as_mask_does() {
    let dir = TempDir::new("conditioning");
    let out = dir.path("o.csv");
    let input = concat!(env!("CARGO_MANIFEST_DIR"), "/../../assets/data/circle8.csv");
    let args = ["--basis", "trig:3.14159265", "--closed", "--levels", "2"];
    let mask = wlsub(&[&["mask"][..], &args[..2]].concat());
    let said = stderr(&mask).to_string() + &String::from_utf8_lossy(&mask.stdout);
    assert!(said.contains("badly conditioned"), "{said}");
    let o = wlsub(
        &[
            &["refine", input, "-o", out.to_str().expect("path")][..],
            &args[..],
        ]
        .concat(),
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let err = stderr(&o);
    assert!(
        err.contains("warning: level 0: the fit is badly conditioned"),
        "{err}"
    );
    assert_eq!(err.matches("badly conditioned").count(), 1, "once: {err}");
    // A well-conditioned scheme says nothing.
    let o = wlsub(&[
        "refine",
        input,
        "-o",
        out.to_str().expect("path"),
        "--levels",
        "2",
    ]);
    assert!(
        o.status.success() && stderr(&o).is_empty(),
        "{}",
        stderr(&o)
    );
}

/// A reader that stops early (`| head`) is no failure for any subcommand that prints.
#[cfg(unix)]
#[test]
fn a_closed_pipe_ends_every_printing_subcommand_quietly() {
    use std::process::{Command, Stdio};
    for args in [
        &["presets"][..],
        &["mask", "--json"],
        &["analyze", "--json"],
        &["conics"],
    ] {
        let mut child = Command::new(env!("CARGO_BIN_EXE_wlsub"))
            .args(args)
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .expect("spawn");
        // Close the reading end at once: every write the command makes meets a closed pipe.
        drop(child.stdout.take());
        let out = child.wait_with_output().expect("wait");
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(out.status.success(), "{args:?}: {:?} {err}", out.status);
        assert!(
            !err.contains("Broken pipe") && !err.contains("panicked"),
            "{args:?}: {err}"
        );
    }
}

#[test]
fn robust_fallbacks_are_a_warning_not_a_failure() {
    let dir = TempDir::new("robust");
    let out = dir.path("o.csv");
    // Seven points, one far outlier: a 3-point quadratic fit loses rank when bisquare drops it.
    let data = dir.file(
        "noisy.csv",
        b"0,0\n1,0.1\n2,-0.1\n3,9\n4,0.05\n5,0\n6,0.1\n",
    );
    let r = wlsub(&[
        "refine",
        s(&data),
        "-o",
        s(&out),
        "--levels",
        "2",
        "--degree",
        "2",
        "--robust",
        "bisquare",
    ]);
    assert!(r.status.success(), "{}", stderr(&r));
    let err = stderr(&r);
    assert!(
        err.starts_with("warning: the robust fit fell back in "),
        "{err}"
    );
    assert_eq!(
        std::fs::read_to_string(&out).expect("out").lines().count(),
        28
    );
}

fn arg_strategy() -> impl Strategy<Value = Vec<String>> {
    let value = prop_oneof![
        (0u64..40).prop_map(|v| v.to_string()),
        any::<u32>().prop_map(|v| v.to_string()),
        any::<f64>().prop_map(|v| v.to_string()),
        Just("-1".to_owned()),
        Just("1e-300".to_owned()),
        "[a-z:0-9.\\-]{0,12}",
        // No NUL: an argument cannot hold one.
        "[^\\x00]{0,8}",
    ];
    let weight = prop_oneof![
        Just("uniform".to_owned()),
        Just("cosine".to_owned()),
        (
            prop_oneof![
                Just("inverse"),
                Just("exponential"),
                Just("gaussian"),
                Just("tricube")
            ],
            value.clone()
        )
            .prop_map(|(k, v)| format!("{k}:{v}")),
        value.clone(),
    ];
    let option = prop_oneof![
        (Just("--weight"), weight),
        (
            Just("--nu"),
            prop_oneof![(0u64..12).prop_map(|v| v.to_string()), value.clone()]
        ),
        (
            Just("--arity"),
            prop_oneof![(0u64..6).prop_map(|v| v.to_string()), value.clone()]
        ),
        (
            Just("--degree"),
            prop_oneof![(0u64..8).prop_map(|v| v.to_string()), value.clone()]
        ),
        (
            Just("--window"),
            prop_oneof![
                Just("odd".to_owned()),
                Just("even".to_owned()),
                value.clone()
            ]
        ),
        (
            Just("--basis"),
            prop_oneof![
                Just("trig:auto".to_owned()),
                (0.0..4.0f64).prop_map(|w| format!("trig:{w}")),
                (0.0..4.0f64).prop_map(|w| format!("hyperbolic:{w}")),
                value.clone()
            ]
        ),
        (
            Just("--robust"),
            prop_oneof![
                Just("bisquare".to_owned()),
                Just("l1".to_owned()),
                value.clone()
            ]
        ),
        (
            Just("--level"),
            prop_oneof![(0u64..5).prop_map(|v| v.to_string()), value.clone()]
        ),
        (
            Just("--fit"),
            prop_oneof![Just("tensor".to_owned()), value.clone()]
        ),
        (
            Just("--combine"),
            prop_oneof![Just("radial".to_owned()), value.clone()]
        ),
    ];
    proptest::collection::vec(option, 0..5).prop_map(|opts| {
        opts.into_iter()
            .flat_map(|(k, v)| [k.to_owned(), v])
            .collect()
    })
}

/// A run of the binary ends cleanly: success, or one clear error line; never a signal or panic.
fn assert_clean(args: &[String], output: Option<&Path>) {
    let refs: Vec<&str> = args.iter().map(String::as_str).collect();
    let o = wlsub(&refs);
    let err = stderr(&o);
    assert!(!err.contains("panicked"), "{args:?}: {err}");
    match o.status.code() {
        Some(0) => {}
        Some(1 | 2) => {
            let errors: Vec<&str> = err.lines().filter(|l| l.starts_with("error: ")).collect();
            assert_eq!(errors.len(), 1, "{args:?}: {err}");
            assert_eq!(err.lines().count(), 1, "{args:?}: {err}");
            assert!(err.len() < 600, "{args:?}: {} bytes", err.len());
            if let Some(out) = output {
                assert!(!out.exists(), "{args:?}: output written on failure");
            }
        }
        other => panic!("{args:?}: status {other:?}: {err}"),
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(24))]

    #[test]
    fn mask_arguments_never_panic(args in arg_strategy(), surface in any::<bool>()) {
        let mut all = vec!["mask".to_owned()];
        if surface {
            all.push("--surface".to_owned());
        }
        all.extend(args.into_iter().filter(|a| a != "--fit" || surface));
        assert_clean(&all, None);
    }

    #[test]
    fn analyze_arguments_never_panic(args in arg_strategy()) {
        let mut all = vec!["analyze".to_owned()];
        // `--fit` and `--combine` are not analyze's: clap refuses them, cleanly.
        all.extend(args);
        assert_clean(&all, None);
    }

    #[test]
    fn refine_arguments_and_inputs_never_panic(
        args in arg_strategy(),
        bytes in proptest::collection::vec(any::<u8>(), 0..120),
        good in any::<bool>(),
        closed in any::<bool>(),
        levels in 0u32..4,
    ) {
        let dir = TempDir::new("prop");
        let input = dir.file("in.csv", if good { POINTS } else { &bytes });
        let out = dir.path("out.csv");
        let mut all: Vec<String> = vec![
            "refine".into(),
            s(&input).into(),
            "-o".into(),
            s(&out).into(),
            "--levels".into(),
            levels.to_string(),
        ];
        if closed {
            all.push("--closed".into());
        }
        all.extend(args.into_iter().filter(|a| a != "--level"));
        assert_clean(&all, Some(&out));
    }
}

/// Data at 1e±300 is written with exponents (short fields, as JSON already does), and reads
/// back as the refinement of the same polygon at unit scale, scaled: the schemes are linear.
#[test]
fn extreme_scales_are_written_with_exponents_and_read_back() {
    let dir = TempDir::new("scales");
    let unit = [[0.0, 0.0], [1.0, 1.0], [2.0, 0.0], [3.0, 1.0], [4.0, 0.0]];
    let refine = |scale: f64, name: &str| -> Vec<Vec<f64>> {
        let input = dir.path(&format!("{name}.csv"));
        let text: String = unit
            .iter()
            .map(|p| format!("{:e},{:e}\n", p[0] * scale, p[1] * scale))
            .collect();
        std::fs::write(&input, text).expect("input");
        let mut rows = Vec::new();
        for ext in ["csv", "obj"] {
            let out = dir.path(&format!("{name}-out.{ext}"));
            let o = wlsub(&["refine", s(&input), "-o", s(&out), "--levels", "2"]);
            assert!(o.status.success(), "{}", stderr(&o));
            let text = std::fs::read_to_string(&out).expect("output");
            let longest = text.lines().map(str::len).max().unwrap_or(0);
            assert!(longest < 80, "{name}.{ext}: a line of {longest} characters");
            let points: Vec<Vec<f64>> = text
                .lines()
                .filter_map(|l| match ext {
                    "csv" => Some(l.split(',').map(|c| c.parse().expect("number")).collect()),
                    _ => l.strip_prefix("v ").map(|v| {
                        v.split(' ')
                            .take(2)
                            .map(|c| c.parse().expect("number"))
                            .collect()
                    }),
                })
                .collect();
            if ext == "csv" {
                rows = points.clone();
            } else {
                assert_eq!(points, rows, "{name}: OBJ and CSV hold the same points");
            }
        }
        rows
    };
    let plain = refine(1.0, "unit");
    assert_eq!(plain.len(), 20);
    for scale in [1e300, 1e-300, 1e25, 1e-25] {
        let scaled = refine(scale, &format!("{scale:e}"));
        assert_eq!(scaled.len(), plain.len());
        for (a, b) in scaled.iter().zip(&plain) {
            for (x, y) in a.iter().zip(b) {
                assert!(
                    (x / scale - y).abs() <= 1e-12 * (1.0 + y.abs()),
                    "{scale:e}: {x} against {y}"
                );
            }
        }
    }
}

/// `-o /dev/stdout` (and `/proc/self/fd/1`) with stdout redirected to a file writes where the
/// shell put stdout, as `-o -` does, instead of replacing the file under the redirection:
/// what was in it (`>>`) stays, and the CSV follows it.
#[test]
fn output_to_dev_stdout_writes_into_the_redirected_file() {
    let dir = TempDir::new("dev-stdout");
    let input = concat!(env!("CARGO_MANIFEST_DIR"), "/../../assets/data/circle8.csv");
    let reference = dir.path("reference.csv");
    let o = wlsub(&["refine", input, "-o", s(&reference), "--levels", "1"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let refined = std::fs::read_to_string(&reference).expect("reference");
    for name in ["/dev/stdout", "/proc/self/fd/1"] {
        let log = dir.path("log.txt");
        std::fs::write(&log, "old line\n").expect("log");
        let append = std::fs::OpenOptions::new()
            .append(true)
            .open(&log)
            .expect("open log");
        let o = std::process::Command::new(env!("CARGO_BIN_EXE_wlsub"))
            .args([
                "refine", input, "-o", name, "--format", "csv", "--levels", "1",
            ])
            .stdout(append)
            .output()
            .expect("run");
        assert!(o.status.success(), "{name}: {}", stderr(&o));
        assert_eq!(
            std::fs::read_to_string(&log).expect("log"),
            format!("old line\n{refined}"),
            "{name}"
        );
    }
}

/// The reading of a CSV stops where the table alone is over the memory budget (24 bytes a
/// point, past the first 2^20 points) or the points over `--max-points`, naming the line,
/// instead of after the table has grown past them (a 100 MB file peaked at 593 MB under
/// `--max-memory 50M`).
#[test]
fn reading_stops_at_the_points_the_budget_holds() {
    let dir = TempDir::new("read-budget");
    let input = dir.path("many.csv");
    std::fs::write(&input, "1,2\n".repeat(1_200_000)).expect("input");
    let out = dir.path("out.csv");
    let err = fails(
        &["refine", s(&input), "-o", s(&out), "--max-memory", "10M"],
        "line 1048577: the input has more than 1048576 points, more than the memory budget of \
         10485760 bytes (10.00 MiB) (--max-memory) holds",
        &out,
    );
    assert!(err.contains("raise --max-memory"), "{err}");
    fails(
        &["refine", s(&input), "-o", s(&out), "--max-points", "5000"],
        "line 5001: the input has more than 5000 points, more than --max-points allows",
        &out,
    );
    // Within both, the same file refines.
    let o = wlsub(&[
        "refine",
        s(&input),
        "-o",
        s(&out),
        "--levels",
        "1",
        "--max-memory",
        "400M",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
}

#[test]
fn a_process_limit_that_allows_no_threads_runs_the_work_on_the_calling_thread() {
    // Only root can run the binary as another user under a process limit that user is at.
    let root = std::process::Command::new("id")
        .arg("-u")
        .output()
        .is_ok_and(|o| o.stdout == b"0\n");
    let setpriv = std::process::Command::new("setpriv")
        .arg("--version")
        .output()
        .is_ok_and(|o| o.status.success());
    if !(root && setpriv) {
        eprintln!("skipped: needs root and setpriv");
        return;
    }
    let dir = TempDir::new("no-threads");
    use std::os::unix::fs::PermissionsExt;
    std::fs::set_permissions(&dir.0, std::fs::Permissions::from_mode(0o777)).expect("chmod");
    let cube = concat!(env!("CARGO_MANIFEST_DIR"), "/../../assets/meshes/cube.obj");
    let (limited, free) = (dir.path("limited.obj"), dir.path("free.obj"));
    // One process for the user: the process itself, no thread more.
    let o = std::process::Command::new("bash")
        .arg("-c")
        .arg(format!(
            "ulimit -u 1 && exec setpriv --reuid=65534 --regid=65534 --clear-groups \"$0\" refine {cube} -o {} --levels 2",
            s(&limited)
        ))
        .arg(env!("CARGO_BIN_EXE_wlsub"))
        .output()
        .expect("run");
    assert!(o.status.success(), "{:?}: {}", o.status, stderr(&o));
    let o = wlsub(&["refine", cube, "-o", s(&free), "--levels", "2"]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert_eq!(
        std::fs::read(&limited).expect("limited"),
        std::fs::read(&free).expect("free")
    );
}

#[test]
fn an_address_space_limit_is_a_budget_not_an_abort() {
    let dir = TempDir::new("address-space");
    let cube = concat!(env!("CARGO_MANIFEST_DIR"), "/../../assets/meshes/cube.obj");
    let cage = dir.path("cage.obj");
    let o = wlsub(&["refine", cube, "-o", s(&cage), "--levels", "5"]);
    assert!(o.status.success(), "{}", stderr(&o));
    // 5 more levels are 6.3M vertices, about 1 GB: more than a 500 MB address space holds.
    let out = dir.path("fine.obj");
    let o = std::process::Command::new("bash")
        .arg("-c")
        .arg(format!(
            "ulimit -v 500000 && exec \"$0\" refine {} -o {} --levels 5",
            s(&cage),
            s(&out)
        ))
        .arg(env!("CARGO_BIN_EXE_wlsub"))
        .output()
        .expect("run");
    let err = stderr(&o);
    assert_eq!(o.status.code(), Some(1), "{:?}: {err}", o.status);
    assert!(err.starts_with("error: this refinement needs "), "{err}");
    assert!(err.contains("ulimit -v"), "{err}");
    assert_eq!(err.trim_end().lines().count(), 1, "{err}");
    assert!(!out.exists());
    // Reading a cage of more than 1 MiB holds about three times its bytes, checked before it
    // is read.
    let big = dir.path("big.obj");
    let o = wlsub(&["refine", cube, "-o", s(&big), "--levels", "6"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let cage = big;
    let bytes = std::fs::metadata(&cage).expect("size").len();
    assert!(bytes > 1 << 20, "{bytes}");
    let budget = format!("{}", bytes * 2);
    let o = wlsub(&[
        "refine",
        s(&cage),
        "-o",
        s(&out),
        "--levels",
        "0",
        "--max-memory",
        &budget,
    ]);
    let err = stderr(&o);
    assert!(err.starts_with("error: cannot read "), "{err}");
    assert!(err.contains(&format!("input {} bytes", bytes * 3)), "{err}");
    assert!(!out.exists());
}

/// Under an address-space limit the worker threads do not eat the budget: glibc reserved
/// 64 MiB of address space per thread for its allocator, which left a 250 MB limit a budget of
/// 9 MiB on 2 cores (a 16 MiB refinement was refused while a 150 MB limit let it run) and a
/// 1 GB limit 1 MiB on 32. Each run's output is the one without a limit.
#[test]
fn an_address_space_limit_is_not_spent_on_the_threads() {
    let dir = TempDir::new("address-space-threads");
    let circle = concat!(env!("CARGO_MANIFEST_DIR"), "/../../assets/data/circle8.csv");
    let free = dir.path("free.csv");
    let o = wlsub(&[
        "refine",
        circle,
        "-o",
        s(&free),
        "--closed",
        "--levels",
        "17",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    for (limit_kb, threads) in [(250_000, "2"), (150_000, "2"), (1_000_000, "32")] {
        let out = dir.path(&format!("limited-{limit_kb}-{threads}.csv"));
        let o = std::process::Command::new("bash")
            .arg("-c")
            .arg(format!(
                "ulimit -v {limit_kb} && exec \"$0\" refine {circle} -o {} --closed --levels 17",
                s(&out)
            ))
            .arg(env!("CARGO_BIN_EXE_wlsub"))
            .env("RAYON_NUM_THREADS", threads)
            .env_remove("MALLOC_ARENA_MAX")
            .output()
            .expect("run");
        assert!(
            o.status.success(),
            "ulimit -v {limit_kb}, {threads} threads: {}",
            stderr(&o)
        );
        assert_eq!(
            std::fs::read(&out).expect("limited"),
            std::fs::read(&free).expect("free")
        );
    }
}
