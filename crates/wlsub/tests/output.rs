//! `wlsub refine`'s output: streamed files byte-identical to the files the collecting writers
//! made (golden files written by the binary before streaming; the total-degree case rewritten
//! when its `b = 2` rules moved to the mirror basis, every number within one unit in the last
//! place of the earlier file, and all of them when rules came to be solved by QR instead of
//! SVD, every number within 4e-16 of the largest coordinate of the earlier file), the
//! memory budget, sizes refused before allocation, non-finite
//! results refused, and atomic writes under a killed run.

mod common;

use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant, SystemTime};

use common::{need_bytes, peak_bytes, s, stderr, wlsub};

fn golden(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/golden")
        .join(name)
}

/// The golden cases: input, arguments, name of the expected outputs (`NAME.csv` …).
const CASES: &[(&str, &[&str], &str)] = &[
    (
        "curve2.csv",
        &["--levels", "3", "--nu", "2", "--weight", "inverse"],
        "curve2-out",
    ),
    (
        "curve2.csv",
        &[
            "--levels", "2", "--window", "even", "--arity", "3", "--degree", "2", "--nu", "2",
        ],
        "curve2-even-out",
    ),
    (
        "curve3.csv",
        &["--levels", "2", "--closed", "--degree", "2", "--nu", "2"],
        "curve3-closed-out",
    ),
    (
        "net.csv",
        &[
            "--grid", "4x5", "--wrap", "u", "--levels", "2", "--fit", "tensor",
        ],
        "net-out",
    ),
    (
        "net.csv",
        &[
            "--grid", "4x5", "--levels", "1", "--fit", "total", "--weight", "inverse",
        ],
        "net-total-out",
    ),
];

#[test]
fn streamed_outputs_are_byte_identical_to_the_collected_ones() {
    let dir = tempfile::tempdir().expect("dir");
    for (input, args, name) in CASES {
        for format in ["csv", "obj", "json"] {
            let file = format!("{name}.{format}");
            let out = dir.path().join(&file);
            let mut all = vec!["refine", s(&golden(input)).to_owned().leak(), "-o", s(&out)];
            all.extend_from_slice(args);
            let o = wlsub(&all);
            assert!(o.status.success(), "{all:?}: {}", stderr(&o));
            let got = std::fs::read(&out).expect("output");
            let want = std::fs::read(golden(&file)).expect("golden file");
            assert!(got == want, "{file} differs from the golden file");
        }
    }
}

/// Runs a failing refine: non-zero exit, one line on stderr containing each of `needles`, and
/// no output file.
fn refuses(args: &[&str], needles: &[&str], output: &Path) {
    let o = wlsub(args);
    let err = stderr(&o);
    assert!(!o.status.success(), "expected failure for {args:?}");
    assert_eq!(err.trim_end().lines().count(), 1, "not one line: {err}");
    for needle in needles {
        assert!(err.contains(needle), "'{needle}' not in: {err}");
    }
    assert!(!err.contains("panicked"), "{err}");
    assert!(!output.exists(), "output written on failure");
}

fn eight_points(dir: &Path) -> PathBuf {
    let p = dir.join("p8.csv");
    let text: String = (0..8).map(|i| format!("{i},{}\n", i * i % 5)).collect();
    std::fs::write(&p, text).expect("input");
    p
}

#[test]
fn sizes_are_refused_before_allocation_whatever_the_point_cap() {
    let dir = tempfile::tempdir().expect("dir");
    let input = eight_points(dir.path());
    let out = dir.path().join("o.csv");
    let max = u64::MAX.to_string();
    // 8 · 2^57 points: the byte count overflows 64 bits.
    refuses(
        &[
            "refine",
            s(&input),
            "-o",
            s(&out),
            "--levels",
            "57",
            "--max-points",
            &max,
        ],
        &["needs", "bytes", "more than the budget of"],
        &out,
    );
    // The budget lifted as far as it goes: the sizes still cannot be addressed or allocated.
    for levels in ["41", "48", "56", "57", "64", "4000000000"] {
        let o = wlsub(&[
            "refine",
            s(&input),
            "-o",
            s(&out),
            "--levels",
            levels,
            "--max-points",
            &max,
            "--max-memory",
            "16777215T",
        ]);
        let err = stderr(&o);
        assert!(!o.status.success(), "levels {levels}");
        assert_eq!(err.trim_end().lines().count(), 1, "{err}");
        assert!(
            [
                "more than can be allocated",
                "more than the limit of",
                "more than the budget of"
            ]
            .iter()
            .any(|m| err.contains(m)),
            "levels {levels}: {err}"
        );
        assert!(!out.exists());
    }
    // Nets too: a 4×4 net at 30 levels.
    let net = dir.path().join("net.csv");
    let text: String = (0..16)
        .map(|i| format!("{},{},0\n", i / 4, i % 4))
        .collect();
    std::fs::write(&net, text).expect("net");
    refuses(
        &[
            "refine",
            s(&net),
            "--grid",
            "4x4",
            "-o",
            s(&out),
            "--levels",
            "30",
        ],
        &["needs", "more than the budget of"],
        &out,
    );
    refuses(
        &[
            "refine",
            s(&net),
            "--grid",
            "4x4",
            "-o",
            s(&out),
            "--levels",
            "40",
            "--max-points",
            &max,
            "--max-memory",
            "16777215T",
        ],
        &["more than"],
        &out,
    );
}

#[test]
fn the_budget_refusal_names_the_bytes_needed_and_the_budget() {
    let dir = tempfile::tempdir().expect("dir");
    let input = eight_points(dir.path());
    let out = dir.path().join("o.json");
    // 8 · 2^16 = 524 288 2D points out: 8 388 608 bytes, with the 8 input points (a table of
    // 8 · 24 bytes and its 2D copy of 8 · 16 bytes).
    refuses(
        &[
            "refine",
            s(&input),
            "-o",
            s(&out),
            "--levels",
            "16",
            "--max-memory",
            "8M",
        ],
        &[
            "needs 8388928 bytes (8.00 MiB)",
            "output 8388608 bytes (8.00 MiB)",
            "more than the budget of 8388608 bytes (8.00 MiB) (--max-memory)",
        ],
        &out,
    );
    let o = wlsub(&[
        "refine",
        s(&input),
        "-o",
        s(&out),
        "--levels",
        "16",
        "--max-memory",
        "9M",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    // A net written with normals needs twice its positions.
    let net = dir.path().join("net.csv");
    let text: String = (0..16)
        .map(|i| format!("{},{},0\n", i / 4, i % 4))
        .collect();
    std::fs::write(&net, text).expect("net");
    let obj = dir.path().join("s.obj");
    // 4·2^6 = 256 per side: 65 536 points, 1 572 864 bytes of positions, as many of normals.
    refuses(
        &[
            "refine",
            s(&net),
            "--grid",
            "4x4",
            "-o",
            s(&obj),
            "--levels",
            "6",
            "--max-memory",
            "3M",
        ],
        &["output 3145728 bytes", "budget of 3145728 bytes"],
        &obj,
    );
    let csv = dir.path().join("s.csv");
    let o = wlsub(&[
        "refine",
        s(&net),
        "--grid",
        "4x4",
        "-o",
        s(&csv),
        "--levels",
        "6",
        "--max-memory",
        "3M",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let other = dir.path().join("other.json");
    refuses(
        &["refine", s(&input), "-o", s(&other), "--max-memory", "lots"],
        &["--max-memory takes a number of bytes"],
        &other,
    );
}

#[test]
fn a_result_that_overflows_is_an_error_not_an_output() {
    let dir = tempfile::tempdir().expect("dir");
    let input = dir.path().join("huge.csv");
    let text: String = (0..9)
        .map(|i| {
            let sign = if i % 2 == 0 { "" } else { "-" };
            format!("{i},{sign}1.7e308\n")
        })
        .collect();
    std::fs::write(&input, text).expect("input");
    for format in ["csv", "obj", "json"] {
        let out = dir.path().join(format!("o.{format}"));
        refuses(
            &[
                "refine",
                s(&input),
                "-o",
                s(&out),
                "--degree",
                "2",
                "--nu",
                "2",
            ],
            &["not finite", "scale", "1.7e308"],
            &out,
        );
    }
    let net = dir.path().join("net.csv");
    let text: String = (0..25)
        .map(|i| {
            let sign = |k: usize| if k.is_multiple_of(2) { "" } else { "-" };
            format!("{}1.7e308,{}1.7e308,1\n", sign(i / 5), sign(i % 5))
        })
        .collect();
    std::fs::write(&net, text).expect("net");
    for format in ["csv", "obj", "json"] {
        let out = dir.path().join(format!("s.{format}"));
        refuses(
            &[
                "refine",
                s(&net),
                "--grid",
                "5x5",
                "-o",
                s(&out),
                "--degree",
                "2",
                "--nu",
                "2",
                "--levels",
                "2",
            ],
            &["not finite", "scale"],
            &out,
        );
    }
    // An OBJ cube at ±1.7e308: its degree-2 odd-window fits overflow.
    let cube = dir.path().join("cube.obj");
    let mut text = String::new();
    for z in ["-", ""] {
        for y in ["-", ""] {
            for x in ["-", ""] {
                text += &format!("v {x}1.7e308 {y}1.7e308 {z}1.7e308\n");
            }
        }
    }
    text += "f 1 3 4 2\nf 5 6 8 7\nf 1 2 6 5\nf 3 7 8 4\nf 1 5 7 3\nf 2 4 8 6\n";
    std::fs::write(&cube, text).expect("cube");
    let out = dir.path().join("cube-out.obj");
    refuses(
        &[
            "refine",
            s(&cube),
            "-o",
            s(&out),
            "--window",
            "odd",
            "--degree",
            "2",
            "--levels",
            "1",
        ],
        &["refined vertex 1 is not finite", "scale the data down"],
        &out,
    );
    // Points 1e-320 apart refine to finite points whose curvature (about 1e320) is not:
    // refused, as CSV and JSON, to a file or to standard output, before anything is written.
    let tiny = dir.path().join("tiny.csv");
    std::fs::write(&tiny, "0,0\n1e-320,1e-320\n2e-320,0\n3e-320,1e-320\n").expect("tiny");
    for format in ["csv", "json"] {
        let out = dir.path().join(format!("k.{format}"));
        let args = [
            "refine",
            s(&tiny),
            "-o",
            s(&out),
            "--levels",
            "1",
            "--with",
            "curvature",
        ];
        refuses(
            &args,
            &["curvature at refined point", "past the range of f64"],
            &out,
        );
        let o = wlsub(&[
            "refine",
            s(&tiny),
            "-o",
            "-",
            "--format",
            format,
            "--levels",
            "1",
            "--with",
            "curvature",
        ]);
        assert!(!o.status.success());
        assert!(
            o.stdout.is_empty(),
            "{format}: {}",
            String::from_utf8_lossy(&o.stdout)
        );
        assert!(
            stderr(&o).contains("curvature at refined point"),
            "{}",
            stderr(&o)
        );
    }
}

/// A 16 × 16 net whose bottom rows are at ±1.7e308, refined 4 levels (ν = 2, degree 2) (256² points, two
/// blocks of 128 rows): the overflow is found in the second block, after the first has been
/// written, and the old output stays as it was, with no temporary file left.
#[test]
fn an_overflow_in_a_later_block_leaves_the_old_output() {
    let dir = tempfile::tempdir().expect("dir");
    let net = dir.path().join("net.csv");
    let text: String = (0..256)
        .map(|i| {
            let (r, c) = (i / 16, i % 16);
            let sign = |k: usize| if k.is_multiple_of(2) { "" } else { "-" };
            if r < 13 {
                format!("{r},{c},{}\n", (r * c) % 5)
            } else {
                format!("{}1.7e308,{}1.7e308,1\n", sign(r), sign(c))
            }
        })
        .collect();
    std::fs::write(&net, text).expect("net");
    // The first non-finite point of the refined grid, from the core.
    let table =
        wlsub_core::io::read_points_csv(std::fs::File::open(&net).expect("net")).expect("table");
    let grid = wlsub_core::surface::Net::new(16, 16, table.points, false, false).expect("grid");
    let scheme = wlsub_core::SurfaceScheme::new(wlsub_core::SurfaceParams {
        curve: wlsub_core::SchemeParams::default()
            .with_nu(2)
            .with_degree(2),
        fit: wlsub_core::SurfaceFit::Tensor,
        ..Default::default()
    })
    .expect("scheme");
    let refined = wlsub_core::surface::refine_net(
        &scheme,
        &grid,
        &wlsub_core::RefineOptions::default().with_levels(4),
    )
    .expect("refine");
    let first = wlsub_core::output::first_non_finite(&refined.points).expect("an overflow");
    assert!(
        first >= 128 * 256,
        "overflow at point {first}, in the first block"
    );
    let out = dir.path().join("s.csv");
    std::fs::write(&out, "old\n").expect("old output");
    let o = wlsub(&[
        "refine",
        s(&net),
        "--grid",
        "16x16",
        "-o",
        s(&out),
        "--levels",
        "4",
        "--fit",
        "tensor",
        "--nu",
        "2",
        "--degree",
        "2",
    ]);
    let err = stderr(&o);
    assert!(!o.status.success());
    assert_eq!(err.trim_end().lines().count(), 1, "not one line: {err}");
    let needle = format!("refined point {} is not finite", first + 1);
    assert!(err.contains(&needle), "'{needle}' not in: {err}");
    assert_eq!(std::fs::read_to_string(&out).expect("old output"), "old\n");
    assert_eq!(temps(dir.path()), Vec::<PathBuf>::new());
}

/// The memory a net refinement is refused for bounds what it holds: a 64 × 64 net refined
/// 5 levels as CSV (2048² points, 100 MB, never held whole) peaks, beyond the process itself
/// (the peak of refining 8 points), within the need the budget check computes and
/// `ALLOWANCE`.
#[test]
fn the_need_of_a_streamed_net_bounds_its_peak() {
    // What the need leaves out: the writer's 64 KiB buffer, the threads' stacks.
    const ALLOWANCE: u64 = 1 << 20;
    let dir = tempfile::tempdir().expect("dir");
    let net = dir.path().join("net.csv");
    let text: String = (0..64 * 64)
        .map(|i| {
            let (r, c) = (i / 64, i % 64);
            format!("{r},{c},{}\n", ((r * 7 + c * 3) % 11) as f64 / 8.0)
        })
        .collect();
    std::fs::write(&net, text).expect("net");
    let out = dir.path().join("s.csv");
    let args = [
        "refine",
        s(&net),
        "--grid",
        "64x64",
        "-o",
        s(&out),
        "--levels",
        "5",
        "--fit",
        "tensor",
    ];
    // The need, from the refusal under a budget of one byte.
    let need = need_bytes(&args);
    // Input 98 304 bytes; the level before, 1024², and the one before that, 512², at 24 bytes.
    assert_eq!(need, 98_304 + (1024 * 1024 + 512 * 512) * 24);
    let small = eight_points(dir.path());
    let small_out = dir.path().join("small.csv");
    let baseline = peak_bytes(&["refine", s(&small), "-o", s(&small_out), "--levels", "1"]);
    let run = peak_bytes(&args);
    assert!(
        run.saturating_sub(baseline) <= need + ALLOWANCE,
        "peak {run} bytes, {baseline} of them the process, need {need}"
    );
    let lines = std::fs::read(&out)
        .expect("output")
        .iter()
        .filter(|&&b| b == b'\n')
        .count();
    assert_eq!(lines, 2048 * 2048);
}

#[test]
fn a_250_character_output_name_works() {
    let dir = tempfile::tempdir().expect("dir");
    let input = eight_points(dir.path());
    let out = dir.path().join(format!("{}.obj", "o".repeat(246)));
    let o = wlsub(&["refine", s(&input), "-o", s(&out), "--levels", "2"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let text = std::fs::read_to_string(&out).expect("output");
    assert!(text.starts_with("# wlsub refined curve, 32 points\n"));
}

fn temps(dir: &Path) -> Vec<PathBuf> {
    std::fs::read_dir(dir)
        .expect("dir")
        .flatten()
        .filter(|e| e.file_name().to_string_lossy().starts_with(".wlsub-tmp-"))
        .map(|e| e.path())
        .collect()
}

/// A 20 000-point curve in `dir`: refined 8 levels it is 5.1M points, seconds of writing.
fn big_curve(dir: &Path) -> PathBuf {
    let input = dir.join("big.csv");
    let text: String = (0..20_000)
        .map(|i| format!("{},{}\n", i, (i as f64 * 0.37).sin()))
        .collect();
    std::fs::write(&input, text).expect("input");
    input
}

/// Starts `wlsub refine INPUT -o OUTPUT --levels 8` and waits until its temporary file in
/// `dir` holds more than a megabyte; the child, and that file (`None` if the run ended first).
fn refine_until_writing(input: &Path, output: &Path, dir: &Path) -> (Child, Option<PathBuf>) {
    let mut child = Command::new(env!("CARGO_BIN_EXE_wlsub"))
        .args(["refine", s(input), "-o", s(output), "--levels", "8"])
        .stderr(Stdio::null())
        .spawn()
        .expect("spawn");
    let start = Instant::now();
    while start.elapsed() < Duration::from_secs(120) {
        if let Some(t) = temps(dir)
            .into_iter()
            .find(|t| std::fs::metadata(t).is_ok_and(|m| m.len() > 1 << 20))
        {
            return (child, Some(t));
        }
        if child.try_wait().expect("wait").is_some() {
            break;
        }
        std::thread::sleep(Duration::from_millis(2));
    }
    (child, None)
}

#[cfg(unix)]
#[test]
fn a_run_killed_mid_write_leaves_the_old_file_and_the_next_run_cleans_up() {
    let dir = tempfile::tempdir().expect("dir");
    let input = big_curve(dir.path());
    let out = dir.path().join("out.csv");
    std::fs::write(&out, "old content\n").expect("old");
    let (mut child, seen) = refine_until_writing(&input, &out, dir.path());
    child.kill().expect("SIGKILL");
    let status = child.wait().expect("wait");
    let temp = seen.expect("the run was killed while writing its temporary file");
    assert!(!status.success());
    assert_eq!(
        std::fs::read_to_string(&out).expect("old file"),
        "old content\n"
    );
    assert!(temp.exists(), "the killed run leaves its temporary file");
    // Aged past the stale limit, the next write into the directory removes it.
    std::fs::File::options()
        .write(true)
        .open(&temp)
        .and_then(|f| f.set_modified(SystemTime::now() - Duration::from_secs(3600)))
        .expect("age");
    let small = eight_points(dir.path());
    let o = wlsub(&[
        "refine",
        s(&small),
        "-o",
        s(&dir.path().join("next.csv")),
        "--levels",
        "1",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(!temp.exists(), "the stale temporary file is removed");
    assert!(temps(dir.path()).is_empty());
    assert_eq!(
        std::fs::read_to_string(&out).expect("old file"),
        "old content\n"
    );
}

/// Ctrl-C or a `kill` (`SIGTERM`, `SIGHUP`) while a run writes its output: the old file is
/// left as it was, no temporary file is left behind, and the run ends as killed by the signal.
#[cfg(unix)]
#[test]
fn an_interrupted_write_leaves_the_old_file_and_no_temporary_file() {
    use std::os::unix::process::ExitStatusExt;
    let dir = tempfile::tempdir().expect("dir");
    let input = big_curve(dir.path());
    let out = dir.path().join("out.csv");
    for (name, number) in [("INT", 2), ("TERM", 15), ("HUP", 1)] {
        std::fs::write(&out, "old content\n").expect("old");
        let (mut child, seen) = refine_until_writing(&input, &out, dir.path());
        let writing = seen.is_some();
        let sent = Command::new("kill")
            .args([format!("-{name}"), child.id().to_string()])
            .status()
            .expect("kill");
        assert!(sent.success());
        let status = child.wait().expect("wait");
        assert!(writing, "SIG{name} came while the run wrote its output");
        assert_eq!(status.signal(), Some(number), "SIG{name}: {status:?}");
        assert_eq!(
            std::fs::read_to_string(&out).expect("old file"),
            "old content\n",
            "SIG{name}"
        );
        assert_eq!(temps(dir.path()), Vec::<PathBuf>::new(), "SIG{name}");
    }
}

/// `--start-level` plus `--levels` past the last level: one line, no output, for curves, nets
/// and meshes (a range that ends on the last level refines); `--levels 4294967295` is refused
/// for its memory.
#[test]
fn level_ranges_past_the_last_level_are_one_line() {
    let dir = tempfile::tempdir().expect("dir");
    let curve = eight_points(dir.path());
    let net = dir.path().join("net.csv");
    let text: String = (0..16)
        .map(|i| format!("{},{},0\n", i / 4, i % 4))
        .collect();
    std::fs::write(&net, text).expect("net");
    let cube = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../assets/meshes/cube.obj");
    let last = u32::MAX.to_string();
    let before_last = (u32::MAX - 1).to_string();
    let inputs: [(&Path, &[&str], &str); 3] = [
        (&curve, &[], "csv"),
        (&net, &["--grid", "4x4"], "csv"),
        (&cube, &[], "obj"),
    ];
    for (input, extra, ext) in inputs {
        let out = dir.path().join(format!("o.{ext}"));
        let mut args = vec!["refine", s(input), "-o", s(&out), "--levels", "2"];
        args.extend_from_slice(extra);
        let mut past = args.clone();
        past.extend(["--start-level", last.as_str()]);
        refuses(
            &past,
            &["2 levels from level 4294967295", "past the last level"],
            &out,
        );
        let mut ending = args.clone();
        ending.extend(["--start-level", before_last.as_str()]);
        let o = wlsub(&ending);
        assert!(o.status.success(), "{ending:?}: {}", stderr(&o));
        assert!(out.exists());
        std::fs::remove_file(&out).expect("remove");
        // The most levels a number can say: refused as more than memory holds.
        let mut most = vec!["refine", s(input), "-o", s(&out), "--levels", last.as_str()];
        most.extend_from_slice(extra);
        refuses(&most, &["any machine can address"], &out);
    }
}

#[test]
fn meshes_and_curves_write_to_devices_and_pipes_whatever_their_names() {
    let cube = concat!(env!("CARGO_MANIFEST_DIR"), "/../../assets/meshes/cube.obj");
    let circle = concat!(env!("CARGO_MANIFEST_DIR"), "/../../assets/data/circle8.csv");
    // The test's standard output is a pipe: `/dev/stdout` leads to it through `/proc`.
    let o = wlsub(&["refine", cube, "-o", "/dev/stdout", "--levels", "1"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let text = String::from_utf8_lossy(&o.stdout);
    assert!(
        text.starts_with("# wlsub refined mesh, 24 vertices, 26 faces"),
        "{text}"
    );
    assert_eq!(text.lines().filter(|l| l.starts_with("f ")).count(), 26);
    let o = wlsub(&["refine", cube, "-o", "/dev/null", "--levels", "1"]);
    assert!(o.status.success() && o.stdout.is_empty(), "{}", stderr(&o));
    let o = wlsub(&["export", "--preset", "cube", "-o", "/dev/null"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let args = [
        "refine",
        circle,
        "-o",
        "/dev/stdout",
        "--format",
        "csv",
        "--closed",
        "--levels",
        "1",
    ];
    let o = wlsub(&args);
    assert!(o.status.success(), "{}", stderr(&o));
    assert_eq!(String::from_utf8_lossy(&o.stdout).lines().count(), 16);
    // A folder is not an output file.
    let o = wlsub(&[
        "refine",
        cube,
        "-o",
        env!("CARGO_MANIFEST_DIR"),
        "--levels",
        "1",
    ]);
    assert!(
        stderr(&o).contains("is a folder: name the output .obj file"),
        "{}",
        stderr(&o)
    );
}

/// Past the file size limit (`ulimit -f`) the write fails with a message and an error status,
/// as any failed write does: the old output stays, and no temporary file is left (the limit's
/// signal used to end the process without a word, status 153, its temporary file behind).
#[cfg(unix)]
#[test]
fn a_write_past_the_file_size_limit_fails_with_a_message() {
    let dir = tempfile::tempdir().expect("dir");
    let out = dir.path().join("out.csv");
    std::fs::write(&out, "old\n").expect("seed");
    let script = format!(
        "ulimit -f 100; exec '{}' refine '{}' -o '{}' --levels 10",
        env!("CARGO_BIN_EXE_wlsub"),
        golden("curve2.csv").display(),
        out.display()
    );
    let o = Command::new("sh")
        .args(["-c", &script])
        .output()
        .expect("sh");
    assert_eq!(o.status.code(), Some(1), "{:?}: {}", o.status, stderr(&o));
    assert!(stderr(&o).contains("File too large"), "{}", stderr(&o));
    assert_eq!(std::fs::read_to_string(&out).expect("old"), "old\n");
    let left: Vec<_> = std::fs::read_dir(dir.path())
        .expect("dir")
        .flatten()
        .map(|e| e.file_name())
        .collect();
    assert_eq!(left.len(), 1, "{left:?}");
}
