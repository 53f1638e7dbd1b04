//! `wlsub bench`: how fast refinement runs on this machine, against the cost of copying its
//! output.
//!
//! Each figure is the median of several runs, all in one process: a refinement's time is set
//! against a `memcpy` of a buffer as large as its output (into a buffer written before), each
//! timed in a loop of its own (its steady state), the copy right before the refinement. A local
//! update is set against the full refinement it replaces. The whole run takes a few seconds;
//! on a machine shared with other work, run it twice.
//!
//! Memory is measured on real `wlsub refine` child processes (this executable), one per output
//! format, each reporting its own peak resident memory when it is done.

use std::hint::black_box;
use std::path::Path;
use std::process::Command;
use std::time::Instant;

use anyhow::Context;
use serde_json::{Value, json};
use wlsub_core::curve::refined_len;
use wlsub_core::local::{CurveRefinement, GridSpan, SurfaceRefinement};
use wlsub_core::surface::{Net, refine_net, refine_surface};
use wlsub_core::sweep::{curve_buffer_points, net_buffer_points};
use wlsub_core::{
    Combine, RefineOptions, Scheme, SchemeParams, SurfaceFit, SurfaceParams, SurfaceScheme,
    refine_curve,
};

/// Runs per timed figure (the median is reported).
/// How many times each measurement runs by default (the median is reported).
pub const DEFAULT_RUNS: usize = 15;

/// Runs `f` `runs` times after one warm-up and returns the median time in seconds.
fn median_seconds<T>(runs: usize, mut f: impl FnMut() -> anyhow::Result<T>) -> anyhow::Result<f64> {
    black_box(f()?);
    let mut times = Vec::with_capacity(runs);
    for _ in 0..runs {
        let start = Instant::now();
        let out = f()?;
        times.push(start.elapsed().as_secs_f64());
        black_box(out);
    }
    Ok(median(times))
}

/// A refinement's time against a `memcpy` of its output.
struct Paired {
    /// The median time of the refinement.
    seconds: f64,
    /// The median time of the copy.
    copy_seconds: f64,
    /// `seconds / copy_seconds`.
    ratio: f64,
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

/// Times a loop of copies of `bytes` bytes (between two buffers written before), then a loop of
/// `f`, `runs` times each after one warm-up: both in their steady state, one right after the
/// other.
fn paired<T>(
    runs: usize,
    bytes: usize,
    mut f: impl FnMut() -> anyhow::Result<T>,
) -> anyhow::Result<Paired> {
    let copy_seconds = copy_seconds(runs, bytes)?;
    let seconds = median_seconds(runs, &mut f)?;
    Ok(Paired {
        seconds,
        copy_seconds,
        ratio: seconds / copy_seconds,
    })
}

/// The median time of copying `bytes` between two buffers already in memory.
fn copy_seconds(runs: usize, bytes: usize) -> anyhow::Result<f64> {
    let words = bytes.div_ceil(8);
    let src: Vec<f64> = (0..words).map(|i| i as f64).collect();
    let mut dst = vec![0.0; words];
    median_seconds(runs, || {
        dst.copy_from_slice(black_box(&src));
        Ok(black_box(dst[words / 2]))
    })
}

/// [`paired`] on a pool of one thread.
fn paired_one_thread<T>(
    runs: usize,
    bytes: usize,
    f: impl FnMut() -> anyhow::Result<T> + Send,
) -> anyhow::Result<Paired> {
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .build()
        .context("a one-thread pool")?;
    pool.install(|| paired(runs, bytes, f))
}

/// A wiggly closed-looking open curve of `n` points, the same on every run.
fn test_curve(n: usize) -> Vec<[f64; 2]> {
    (0..n)
        .map(|i| {
            let t = i as f64 / n as f64 * std::f64::consts::TAU;
            let r = 1.0 + 0.1 * (37.0 * t).sin();
            [r * t.cos(), r * t.sin()]
        })
        .collect()
}

/// A wavy `rows × cols` open net.
fn test_net(rows: usize, cols: usize) -> anyhow::Result<Net> {
    let points = (0..rows)
        .flat_map(|r| {
            (0..cols).map(move |c| {
                let (x, y) = (r as f64 / rows as f64, c as f64 / cols as f64);
                [x, y, 0.2 * (6.0 * x).sin() * (5.0 * y).cos()]
            })
        })
        .collect();
    Ok(Net::new(rows, cols, points, false, false)?)
}

fn refinement_figures(
    points_out: usize,
    point_bytes: usize,
    all: Paired,
    one: Paired,
    buffer_points: u128,
) -> serde_json::Map<String, Value> {
    let output_bytes = points_out * point_bytes;
    let peak_bytes = buffer_points as f64 * point_bytes as f64;
    let mut m = serde_json::Map::new();
    m.insert("points_out".into(), json!(points_out));
    m.insert("seconds".into(), json!(all.seconds));
    m.insert("copy_seconds".into(), json!(all.copy_seconds));
    m.insert("ratio".into(), json!(all.ratio));
    m.insert(
        "ns_per_point".into(),
        json!(all.seconds * 1e9 / points_out as f64),
    );
    m.insert("one_thread_seconds".into(), json!(one.seconds));
    m.insert("one_thread_ratio".into(), json!(one.ratio));
    m.insert("output_bytes".into(), json!(output_bytes));
    m.insert("peak_bytes".into(), json!(peak_bytes));
    m.insert("peak_ratio".into(), json!(peak_bytes / output_bytes as f64));
    m
}

/// A 2D curve refined to 1M points (ν = 2, b = 2, 4 levels from 62 500 points).
fn curve_refine(runs: usize) -> anyhow::Result<Value> {
    let scheme = Scheme::new(SchemeParams::default().with_nu(2))?;
    let points = test_curve(62_500);
    let opts = RefineOptions::default().with_levels(4);
    let points_out = refine_curve(&scheme, &points, &opts)?.len();
    let bytes = points_out * 16;
    let all = paired(runs, bytes, || Ok(refine_curve(&scheme, &points, &opts)?))?;
    let one = paired_one_thread(runs, bytes, || Ok(refine_curve(&scheme, &points, &opts)?))?;
    let threads = rayon::current_num_threads();
    let window = scheme.window();
    let buffers = curve_buffer_points(window, 2, points.len(), false, opts.levels, threads);
    Ok(Value::Object(refinement_figures(
        points_out, 16, all, one, buffers,
    )))
}

fn surface_scheme(fit: SurfaceFit) -> anyhow::Result<SurfaceScheme> {
    Ok(SurfaceScheme::new(SurfaceParams {
        curve: SchemeParams::default(),
        fit,
        combine: Combine::Product,
    })?)
}

/// A 64 × 64 net refined 4 levels (ν = 1, b = 2) by `fit`: positions, then with normals.
fn surface_refine(fit: SurfaceFit, runs: usize) -> anyhow::Result<Value> {
    let scheme = surface_scheme(fit)?;
    let net = test_net(64, 64)?;
    let opts = RefineOptions::default().with_levels(4);
    let points_out = refine_net(&scheme, &net, &opts)?.points.len();
    let bytes = points_out * 24;
    let all = paired(runs, bytes, || Ok(refine_net(&scheme, &net, &opts)?))?;
    let one = paired_one_thread(runs, bytes, || Ok(refine_net(&scheme, &net, &opts)?))?;
    let window = scheme.window();
    let buffers = net_buffer_points(window, 2, 64, 64, (false, false), opts.levels, false);
    let mut m = refinement_figures(points_out, 24, all, one, buffers);
    let mesh_seconds = median_seconds(runs, || Ok(refine_surface(&scheme, &net, &opts)?))?;
    m.insert("with_normals_seconds".into(), json!(mesh_seconds));
    let with_normals = net_buffer_points(window, 2, 64, 64, (false, false), opts.levels, true);
    m.insert(
        "with_normals_peak_bytes".into(),
        json!(with_normals as f64 * 24.0),
    );
    Ok(Value::Object(m))
}

/// The mesh scheme of the mesh measurements: even `ν = 2`, degree 2.
fn mesh_scheme() -> anyhow::Result<wlsub_core::mesh::MeshScheme> {
    Ok(wlsub_core::mesh::MeshScheme::new(SurfaceParams {
        curve: SchemeParams::default()
            .with_window(wlsub_core::WindowKind::Even)
            .with_nu(2)
            .with_degree(2),
        ..SurfaceParams::default()
    })?)
}

/// A quad sphere of 20 184 faces (eight valence-3 vertices, so triangles after the first step)
/// refined 3 levels to 1.29M vertices by the even ν = 2, degree 2 mesh scheme.
fn mesh_refine(runs: usize) -> anyhow::Result<Value> {
    use wlsub_core::mesh::{refine_mesh, shapes};
    let scheme = mesh_scheme()?;
    let mesh = shapes::quad_sphere(58)?;
    let opts = RefineOptions::default().with_levels(3);
    let fine = refine_mesh(&scheme, &mesh, &opts)?;
    let points_out = fine.vertices().len();
    // The whole output mesh: positions, and the faces as corner lists with their starts.
    let mesh_bytes = points_out * 24 + (fine.corner_count() + fine.face_count() + 1) * 4;
    let faces_out = fine.face_count();
    drop(fine);
    let runs = runs.clamp(1, 5);
    let all = paired(runs, points_out * 24, || {
        Ok(refine_mesh(&scheme, &mesh, &opts)?)
    })?;
    let whole = copy_seconds(runs, mesh_bytes)?;
    Ok(json!({
        "faces_in": mesh.face_count(),
        "points_out": points_out,
        "faces_out": faces_out,
        "seconds": all.seconds,
        "copy_seconds": all.copy_seconds,
        "ratio": all.ratio,
        "mesh_copy_seconds": whole,
        "mesh_copy_ratio": all.seconds / whole,
        "ns_per_point": all.seconds * 1e9 / points_out as f64,
        "cached_shapes": scheme.cached_shapes(),
    }))
}

/// One moved point of a 100 000-point curve at 4 levels, against refining it all; likewise one
/// vertex of the 64 × 64 net.
fn local_update(runs: usize) -> anyhow::Result<Value> {
    let scheme = Scheme::new(SchemeParams::default().with_nu(2))?;
    let points = test_curve(100_000);
    let opts = RefineOptions::default().with_levels(4);
    let full = median_seconds(runs, || Ok(refine_curve(&scheme, &points, &opts)?))?;
    let mut refinement = CurveRefinement::new(&scheme, &points, &opts)?;
    let moves = 1000;
    let mut i = 0usize;
    let mut changed = 0;
    let local = median_seconds(runs, || {
        let start = Instant::now();
        for _ in 0..moves {
            // Points spread over the curve, each nudged.
            i = (i + 7919) % points.len();
            let p = points[i];
            let change = refinement.move_point(i, [p[0] + 1e-3, p[1]])?;
            changed = change.finest().len();
        }
        Ok(start.elapsed())
    })? / moves as f64;

    let (small, small_changed) = surface_local_update(SurfaceFit::Tensor, 64, &opts, runs)?;
    let (large, large_changed) = surface_local_update(SurfaceFit::Tensor, 128, &opts, runs)?;
    Ok(json!({
        "full_seconds": full,
        "local_seconds": local,
        "speedup": full / local,
        "points": points.len(),
        "points_out": refinement.finest().len(),
        "changed_points": changed,
        "surface_64": small,
        "surface_64_changed_points": small_changed,
        "surface_128": large,
        "surface_128_changed_points": large_changed,
    }))
}

/// One moved vertex of a `size × size` net at 4 levels (positions and normals), refined by
/// `fit`, against [`refine_surface`] of it: moves all over the net (`local_seconds`), and one
/// vertex moved back and forth (`same_vertex_seconds`).
fn surface_local_update(
    fit: SurfaceFit,
    size: usize,
    opts: &RefineOptions,
    runs: usize,
) -> anyhow::Result<(Value, usize)> {
    let scheme = surface_scheme(fit)?;
    let net = test_net(size, size)?;
    let full_runs = if size > 64 { runs.min(7) } else { runs };
    let full = median_seconds(full_runs, || Ok(refine_surface(&scheme, &net, opts)?))?;
    let mut refinement = SurfaceRefinement::new(&scheme, &net, opts)?;
    let moves = 100;
    let mut v = 0usize;
    let mut changed = 0;
    let local = median_seconds(runs, || {
        for _ in 0..moves {
            v = (v + 977) % net.points.len();
            let p = net.points[v];
            let change = refinement.move_vertex(v / size, v % size, [p[0], p[1], p[2] + 1e-3])?;
            changed = change.finest().len();
        }
        Ok(())
    })? / moves as f64;
    // A drag: one vertex back and forth, its rectangles staying in cache (the moves above
    // go all over the net and meet the rectangles' rows in memory).
    let (r, c) = (size / 2, size / 3);
    let home = net.points[r * size + c];
    let mut lift = 0.0;
    let same = median_seconds(runs, || {
        for _ in 0..moves {
            lift = 1e-3 - lift;
            refinement.move_vertex(r, c, [home[0], home[1], home[2] + lift])?;
        }
        Ok(())
    })? / moves as f64;
    let floor = memory_floor(&mut refinement, &net, size, moves, runs)?;
    let figures = json!({
        "full_seconds": full,
        "local_seconds": local,
        "speedup": full / local,
        "points_out": refinement.finest().points.len(),
        "changed_points": changed,
        "same_vertex_seconds": same,
        "same_vertex_speedup": full / same,
        "memory_floor_seconds": floor,
        "memory_floor_speedup": full / floor,
    });
    Ok((figures, changed))
}

/// The time per move of only writing what the moves all over the net of
/// [`surface_local_update`] change (each level's rectangle and the normals', in buffers as
/// large as the refinement's, no arithmetic): what a move costs at the least with the grids
/// stored row by row, as every consumer reads them, however fast its sums.
fn memory_floor(
    refinement: &mut SurfaceRefinement,
    net: &Net,
    size: usize,
    moves: usize,
    runs: usize,
) -> anyhow::Result<f64> {
    let mut v = 0usize;
    let mut changes = Vec::with_capacity(moves);
    for _ in 0..moves {
        v = (v + 977) % net.points.len();
        let p = net.points[v];
        changes.push(refinement.move_vertex(v / size, v % size, [p[0], p[1], p[2] + 1e-3])?);
    }
    let widths: Vec<usize> = refinement.levels().iter().map(|l| l.cols).collect();
    let mut levels: Vec<Vec<[f64; 3]>> = refinement
        .levels()
        .iter()
        .map(|l| vec![[0.0; 3]; l.points.len()])
        .collect();
    let finest = widths.len() - 1;
    let mut normals = vec![[0.0; 3]; levels[finest].len()];
    let mut stamp = 0.0;
    let write = |points: &mut [[f64; 3]], width: usize, span: &GridSpan, x: f64| {
        for rows in span.rows.ranges() {
            for r in rows {
                for cols in span.cols.ranges() {
                    points[r * width + cols.start..r * width + cols.end].fill([x; 3]);
                }
            }
        }
    };
    let seconds = median_seconds(runs, || {
        for change in &changes {
            stamp += 1.0;
            for (k, span) in change.levels.iter().enumerate().skip(1) {
                write(&mut levels[k], widths[k], span, stamp);
            }
            write(&mut normals, widths[finest], &change.normals, stamp);
        }
        Ok(())
    })? / moves as f64;
    black_box((&levels, &normals));
    Ok(seconds)
}

/// One moved vertex of the 64 × 64 and 128 × 128 nets refined by the total-degree fit, as
/// [`surface_local_update`] (the tensor-product figures are in `local_update`).
fn total_local_update(runs: usize) -> anyhow::Result<Value> {
    let opts = RefineOptions::default().with_levels(4);
    let (small, _) = surface_local_update(SurfaceFit::Total, 64, &opts, runs)?;
    let (large, _) = surface_local_update(SurfaceFit::Total, 128, &opts, runs)?;
    Ok(json!({ "surface_64": small, "surface_128": large }))
}

/// The figures a reader compares first: each surface sweep's time over the copy of its output,
/// and each local update's speed-up over refining it all.
fn print_summary(report: &Value) {
    println!(
        "surface sweeps over the copy of their output: tensor {:.2}×, total degree {:.2}×",
        number(&report["surface_tensor"], "ratio"),
        number(&report["surface_total"], "ratio"),
    );
    let tensor = &report["local_update"];
    let total = &report["total_local_update"];
    println!(
        "surface local update speed-ups: tensor 64² {:.0}×, 128² {:.0}×; total degree 64² {:.0}×, 128² {:.0}×",
        number(&tensor["surface_64"], "speedup"),
        number(&tensor["surface_128"], "speedup"),
        number(&total["surface_64"], "speedup"),
        number(&total["surface_128"], "speedup"),
    );
    println!(
        "  at most, writing only what a move changes: 64² {:.0}×, 128² {:.0}×",
        number(&tensor["surface_64"], "memory_floor_speedup"),
        number(&tensor["surface_128"], "memory_floor_speedup"),
    );
}

/// Runs `wlsub refine ARGS` (this executable) and returns its peak resident memory in bytes,
/// which the child reads from its own `VmHWM` (`/proc/self/status`) when it is done and prints
/// on stderr ([`crate::commands::REPORT_PEAK_VAR`]): the high-water mark of the whole run,
/// whatever the timing, with no polling that could miss a short peak.
fn refine_peak(args: &[&str]) -> anyhow::Result<u64> {
    let exe = std::env::current_exe().context("the path of this executable")?;
    let out = Command::new(exe)
        .arg("refine")
        .args(args)
        .env(crate::commands::REPORT_PEAK_VAR, "1")
        .output()
        .context("running wlsub refine")?;
    let stderr = String::from_utf8_lossy(&out.stderr);
    anyhow::ensure!(
        out.status.success(),
        "wlsub refine {} failed: {}",
        args.join(" "),
        stderr.trim()
    );
    stderr
        .lines()
        .find_map(|l| {
            l.strip_prefix("peak resident memory: ")?
                .strip_suffix(" bytes")?
                .parse()
                .ok()
        })
        .with_context(|| format!("wlsub refine reported no peak memory (stderr: {stderr:?})"))
}

/// One output format's figures: the peak against the arrays the run must hold.
fn memory_figures(points_out: u128, peak: u64, minimum: u128) -> Value {
    json!({
        "points_out": points_out,
        "peak_bytes": peak,
        "minimum_bytes": minimum,
        "ratio": peak as f64 / minimum as f64,
    })
}

/// Input points of the curve runs of [`cli_memory`] (refined 3 levels: 2M points out).
const MEMORY_CURVE_POINTS: usize = 250_000;
/// Side of the net of [`cli_memory`] (refined 4 levels: 1024² points out).
const MEMORY_NET_SIDE: usize = 64;

/// Peak resident memory of real `wlsub refine` runs, for each output format, against the
/// minimum arrays (input points at 24 bytes, output points at 8 bytes per coordinate, normals
/// where written): a 2D curve of 250 000 points refined 3 levels, and a 64 × 64 net 4 levels.
/// Returns `(curve, net, baseline)`, the baseline being the peak of refining 8 points.
fn cli_memory() -> anyhow::Result<(Value, Value, u64)> {
    let dir = tempfile::tempdir().context("a temporary directory")?;
    let path = |name: &str| dir.path().join(name).to_string_lossy().into_owned();
    let write_csv = |name: &str, points: &[[f64; 3]], dimension: usize| -> anyhow::Result<()> {
        wlsub_core::io::write_atomic(Path::new(&path(name)), |w| {
            wlsub_core::io::write_points_csv(w, points, dimension)
        })
        .context("writing a bench input")
    };
    let curve: Vec<[f64; 3]> = test_curve(MEMORY_CURVE_POINTS)
        .into_iter()
        .map(|p| [p[0], p[1], 0.0])
        .collect();
    write_csv("curve.csv", &curve, 2)?;
    write_csv("small.csv", &curve[..8], 2)?;
    let net = test_net(MEMORY_NET_SIDE, MEMORY_NET_SIDE)?;
    write_csv("net.csv", &net.points, 3)?;
    let (small, small_out) = (path("small.csv"), path("small-out.csv"));
    let baseline = refine_peak(&[small.as_str(), "-o", &small_out, "--levels", "1"])?;
    let (curve_in, net_in) = (path("curve.csv"), path("net.csv"));

    let window = Scheme::new(SchemeParams::default())?.window();
    let curve_out = refined_len(window, 2, MEMORY_CURVE_POINTS, false, 3);
    let side_out = refined_len(window, 2, MEMORY_NET_SIDE, false, 4);
    let net_out = side_out * side_out;
    let grid = format!("{MEMORY_NET_SIDE}x{MEMORY_NET_SIDE}");
    let mut curves = serde_json::Map::new();
    let mut nets = serde_json::Map::new();
    for format in ["csv", "obj", "json"] {
        let out = path(&format!("curve-out.{format}"));
        let peak = refine_peak(&[curve_in.as_str(), "-o", &out, "--levels", "3"])?;
        let minimum = MEMORY_CURVE_POINTS as u128 * 24 + curve_out * 16;
        curves.insert(format.into(), memory_figures(curve_out, peak, minimum));
        std::fs::remove_file(&out).context("removing a bench output")?;

        let out = path(&format!("net-out.{format}"));
        let peak = refine_peak(&[
            net_in.as_str(),
            "-o",
            &out,
            "--levels",
            "4",
            "--grid",
            &grid,
            "--fit",
            "tensor",
        ])?;
        let normals = if format == "csv" { 0 } else { net_out * 24 };
        let minimum = net.points.len() as u128 * 24 + net_out * 24 + normals;
        nets.insert(format.into(), memory_figures(net_out, peak, minimum));
        std::fs::remove_file(&out).context("removing a bench output")?;
    }
    Ok((Value::Object(curves), Value::Object(nets), baseline))
}

/// Peak resident memory of a real `wlsub refine cage.obj` run: the quad sphere of
/// [`mesh_refine`] refined 3 levels to 1.29M vertices, written as OBJ with normals, against
/// the arrays the run must hold (the cage's vertices and corners, the refined positions, normals
/// and faces as corner lists with their starts).
fn cli_memory_mesh() -> anyhow::Result<Value> {
    use wlsub_core::mesh::{obj::write_mesh_obj, refine_mesh, shapes};
    let dir = tempfile::tempdir().context("a temporary directory")?;
    let path = |name: &str| dir.path().join(name).to_string_lossy().into_owned();
    let cage = shapes::quad_sphere(58)?;
    let input = path("cage.obj");
    wlsub_core::io::write_atomic(Path::new(&input), |w| write_mesh_obj(w, "cage", &cage))
        .context("writing a bench input")?;
    let scheme = mesh_scheme()?;
    let fine = refine_mesh(&scheme, &cage, &RefineOptions::default().with_levels(3))?;
    let arrays = |m: &wlsub_core::mesh::PolyMesh, normals: bool| {
        let per_vertex = if normals { 48 } else { 24 };
        m.vertices().len() as u128 * per_vertex
            + (m.corner_count() + m.face_count() + 1) as u128 * 4
    };
    let minimum = arrays(&cage, false) + arrays(&fine, true);
    let points_out = fine.vertices().len() as u128;
    drop(fine);
    let out = path("cage-out.obj");
    let peak = refine_peak(&[
        input.as_str(),
        "-o",
        &out,
        "--levels",
        "3",
        "--window",
        "even",
        "--nu",
        "2",
        "--degree",
        "2",
    ])?;
    Ok(json!({ "obj": memory_figures(points_out, peak, minimum) }))
}

fn number(v: &Value, key: &str) -> f64 {
    v.get(key).and_then(Value::as_f64).unwrap_or(f64::NAN)
}

fn print_table(report: &Value) {
    println!(
        "{:<16} {:>10} {:>10} {:>10} {:>7} {:>9} {:>10} {:>7} {:>6}",
        "refinement", "points", "ms", "copy ms", "ratio", "ns/point", "1-thr ms", "ratio", "peak"
    );
    for key in ["curve_refine", "surface_tensor", "surface_total"] {
        let r = &report[key];
        println!(
            "{:<16} {:>10} {:>10.3} {:>10.3} {:>7.2} {:>9.2} {:>10.3} {:>7.2} {:>5.2}×",
            key,
            number(r, "points_out"),
            number(r, "seconds") * 1e3,
            number(r, "copy_seconds") * 1e3,
            number(r, "ratio"),
            number(r, "ns_per_point"),
            number(r, "one_thread_seconds") * 1e3,
            number(r, "one_thread_ratio"),
            number(r, "peak_ratio"),
        );
    }
    let m = &report["mesh_refine"];
    println!(
        "{:<16} {:>10} {:>10.3} {:>10.3} {:>7.2} {:>9.2}",
        "mesh_refine",
        number(m, "points_out"),
        number(m, "seconds") * 1e3,
        number(m, "copy_seconds") * 1e3,
        number(m, "ratio"),
        number(m, "ns_per_point"),
    );
    for key in ["surface_tensor", "surface_total"] {
        println!(
            "{key}: with normals {:.3} ms",
            number(&report[key], "with_normals_seconds") * 1e3
        );
    }
    println!(
        "total-degree / tensor cost per point: {:.2}×",
        number(&report["surface_total"], "ns_per_point")
            / number(&report["surface_tensor"], "ns_per_point")
    );
    let l = &report["local_update"];
    println!(
        "local update, curve of {} points ({} refined): full {:.3} ms, one move {:.2} µs ({} points changed), {:.0}× faster",
        number(l, "points"),
        number(l, "points_out"),
        number(l, "full_seconds") * 1e3,
        number(l, "local_seconds") * 1e6,
        number(l, "changed_points"),
        number(l, "speedup"),
    );
    for size in [64, 128] {
        let s = &l[format!("surface_{size}")];
        println!(
            "local update, {size}×{size} net ({} refined): full {:.3} ms, one move {:.2} µs ({} points changed), {:.0}× faster",
            number(s, "points_out"),
            number(s, "full_seconds") * 1e3,
            number(s, "local_seconds") * 1e6,
            number(l, &format!("surface_{size}_changed_points")),
            number(s, "speedup"),
        );
    }
    for (key, what) in [
        ("cli_memory", "curve"),
        ("cli_memory_net", "net"),
        ("cli_memory_mesh", "mesh"),
    ] {
        for format in ["csv", "obj", "json"] {
            let m = &report[key][format];
            if m.is_null() {
                continue;
            }
            println!(
                "wlsub refine, {what} → {format}: {} points, peak {:.1} MB, minimum {:.1} MB, {:.2}×",
                number(m, "points_out"),
                number(m, "peak_bytes") / 1e6,
                number(m, "minimum_bytes") / 1e6,
                number(m, "ratio"),
            );
        }
    }
    println!(
        "wlsub refine of 8 points: peak {:.1} MB",
        number(report, "cli_memory_baseline_bytes") / 1e6
    );
    for scene in ["curve", "surface", "mesh"] {
        let d = &report["studio_drag"][scene];
        if d.is_null() {
            continue;
        }
        println!(
            "studio drag, {scene} of {} points: one event {:.3} ms, full refinement {:.1} ms ({:.0}×), {} vertices uploaded (view limit {})",
            number(d, "points"),
            number(d, "drag_seconds") * 1e3,
            number(d, "full_seconds") * 1e3,
            number(d, "ratio"),
            number(d, "uploaded_vertices"),
            number(d, "upload_limit"),
        );
    }
    println!("threads: {}", report["threads"]);
}

/// The studio's own work per drag event on its heavy curve and surface scenes
/// (`wlsub_studio::drag_bench`), against a full refinement of each scene. `upload_limit` is
/// what a view of that size can show: 4 points per pixel of width for a curve, one vertex per
/// 4 pixels for a surface.
#[cfg(feature = "studio")]
fn studio_drag(events: usize) -> anyhow::Result<Value> {
    let curve = wlsub_studio::drag_bench::curve_drag(events).map_err(anyhow::Error::msg)?;
    let surface = wlsub_studio::drag_bench::surface_drag(events).map_err(anyhow::Error::msg)?;
    let mesh = wlsub_studio::drag_bench::mesh_drag(events).map_err(anyhow::Error::msg)?;
    let figures = |f: &wlsub_studio::drag_bench::DragFigures, limit: u64| {
        json!({
            "points": f.points,
            "drag_seconds": f.drag_seconds,
            "full_seconds": f.full_seconds,
            "ratio": f.full_seconds / f.drag_seconds,
            "uploaded_vertices": f.uploaded_vertices,
            "upload_limit": limit,
            "view_pixels": f.view_pixels,
        })
    };
    let [w, h] = curve.view_pixels.map(u64::from);
    Ok(json!({
        "curve": figures(&curve, 4 * w),
        "surface": figures(&surface, w * h / 4),
        "mesh": figures(&mesh, w * h / 4),
    }))
}

/// The most runs per measurement `wlsub bench` takes: 1000 already take hours.
pub const MAX_RUNS: usize = 1000;

/// Measures the refinement sweeps and local updates and prints the figures, as JSON when
/// `json`, else as a table; each measurement is the median of `runs` runs.
pub fn run(json: bool, runs: usize) -> anyhow::Result<()> {
    anyhow::ensure!(
        (1..=MAX_RUNS).contains(&runs),
        "--runs must be between 1 and {MAX_RUNS} (a run of every measurement takes seconds), got {runs}"
    );
    let (cli_curve, cli_net, baseline) = cli_memory().context("command-line memory")?;
    let report = json!({
        "cli_memory": cli_curve,
        "cli_memory_net": cli_net,
        "cli_memory_mesh": cli_memory_mesh().context("command-line memory of a mesh")?,
        "cli_memory_baseline_bytes": baseline,
        "curve_refine": curve_refine(runs).context("curve refinement")?,
        "surface_tensor": surface_refine(SurfaceFit::Tensor, runs).context("tensor-product surface")?,
        "surface_total": surface_refine(SurfaceFit::Total, runs).context("total-degree surface")?,
        "local_update": local_update(runs).context("local update")?,
        "total_local_update": total_local_update(runs).context("total-degree local update")?,
        "mesh_refine": mesh_refine(runs).context("mesh refinement")?,
        "threads": rayon::current_num_threads(),
    });
    #[cfg(feature = "studio")]
    let report = {
        let mut report = report;
        report["studio_drag"] = studio_drag(runs.max(5) * 4).context("studio drag")?;
        report
    };
    if json {
        println!("{}", serde_json::to_string_pretty(&report)?);
    } else {
        print_table(&report);
        print_summary(&report);
    }
    Ok(())
}
