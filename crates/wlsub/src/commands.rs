//! The subcommands.

use std::fs::File;
use std::io::Write;
use std::path::{Path, PathBuf};

use anyhow::{Context, Result, anyhow, bail};
use num_bigint::BigInt;
use num_traits::{One, Zero};
use serde_json::{Value, json};
use wlsub_core::curve::check_finite_refinement;
use wlsub_core::ends::{EndRule, end_rules};
use wlsub_core::error::{quote, quote_limited};
use wlsub_core::exact::{self, Rational};
use wlsub_core::io as wio;
use wlsub_core::output;
use wlsub_core::surface::{Net, SurfaceRules, refine_net_rows, surface_rules};
use wlsub_core::{
    Combine, CurveRules, Ends, RefineOptions, Scheme, SchemeParams, SurfaceFit, SurfaceParams,
    SurfaceScheme, Wrap, curve_rules, option_text, refine_curve, refine_surface,
};

use crate::memory;
use crate::options::SchemeArgs;

fn surface_params(scheme: &SchemeArgs, fit: &str, combine: &str) -> Result<SurfaceParams> {
    let params = SurfaceParams {
        curve: scheme.params()?,
        fit: option_text("fit", fit)?.parse::<SurfaceFit>()?,
        combine: option_text("combine", combine)?.parse::<Combine>()?,
    };
    params.validate()?;
    Ok(params)
}

/// `wlsub mask`.
pub fn mask(
    scheme: &SchemeArgs,
    level: u32,
    surface: bool,
    fit: &str,
    combine: &str,
    json_out: bool,
) -> Result<()> {
    let note = linear_note(scheme.params()?.robust);
    let text = if surface {
        let params = surface_params(scheme, fit, combine)?;
        let rules = surface_rules(&params, level)?;
        if json_out {
            serde_json::to_string_pretty(&surface_json(&params, &rules, level))?
        } else {
            surface_text(&params, &rules, level)
        }
    } else {
        let params = scheme.params()?;
        let rules = curve_rules(&params, level)?;
        // End rules that cannot be made (a weight that does not reach far enough at the
        // ends) are reported beside the rules, which stand on their own.
        let built = Scheme::new(params.clone());
        let ends = built
            .as_ref()
            .map_err(|e| e.clone())
            .and_then(|s| end_rules(s, level, END_RULE_STEPS))
            .map_err(|e| e.to_string());
        let end_warnings: Vec<String> = built
            .ok()
            .and_then(|s| wlsub_core::ends::end_warnings(&s, level, END_RULE_STEPS).ok())
            .unwrap_or_default()
            .iter()
            .map(|w| w.to_string())
            .collect();
        if json_out {
            let mut v = curve_json(&params, &rules, level);
            if let Some(list) = v["warnings"].as_array_mut() {
                list.extend(end_warnings.iter().map(|w| json!(w)));
            }
            v["ends"] = json!(params.ends.name());
            match &ends {
                Ok(r) => v["end_rules"] = end_rules_json(r),
                Err(e) => {
                    v["end_rules"] = json!([]);
                    v["end_rules_error"] = json!(e);
                }
            }
            if let Some(note) = note {
                v["note"] = json!(note);
            }
            serde_json::to_string_pretty(&v)?
        } else if scheme.ends.is_some() {
            let mut tail = match &ends {
                Ok(r) => end_rules_text(params.ends, r),
                Err(e) => format!("end rules ({} ends): cannot be made: {e}", params.ends),
            };
            for w in &end_warnings {
                tail.push_str(&format!("\nwarning: {w}"));
            }
            curve_text(&params, &rules, level) + "\n" + &tail
        } else {
            curve_text(&params, &rules, level)
        }
    };
    let mut out = stdout();
    writeln!(out, "{text}")?;
    if let (Some(note), false) = (note, json_out) {
        writeln!(out, "note: {note}")?;
    }
    Ok(())
}

/// What the rules, mask or analysis of a robust scheme are: its fits are not linear, so they
/// are the numbers of its linear scheme (the same weights without the refitting).
pub(crate) fn linear_note(robust: wlsub_core::Robust) -> Option<&'static str> {
    wlsub_core::robust::linear_note(robust)
}

/// The refinement steps whose end rules `wlsub mask` shows (the second shows how the end
/// condition carries on from a refined polygon).
const END_RULE_STEPS: u32 = 2;

fn end_rules_json(rules: &[EndRule]) -> Value {
    rules
        .iter()
        .map(|r| {
            json!({
                "step": r.step,
                "point": r.point,
                "parameter": r.parameter,
                "window": r.window,
                "nodes": r.nodes,
                "weights": r.weights,
            })
        })
        .collect()
}

fn end_rules_text(ends: Ends, rules: &[EndRule]) -> String {
    let mut s = format!("end rules ({ends} ends; the last points mirror the first):");
    for r in rules {
        let terms: Vec<String> = r
            .weights
            .iter()
            .zip(&r.window)
            .filter(|(w, _)| **w != 0.0)
            .map(|(w, j)| format!("{w:.6} f[{j}]"))
            .collect();
        s += &format!(
            "\nstep {}, point {:<2} (t = {:>8.4}) = {}",
            r.step,
            r.point,
            r.parameter,
            terms.join(" + ").replace("+ -", "- ")
        );
    }
    s
}

fn exact_strings(e: &Option<Vec<Rational>>) -> Value {
    match e {
        Some(v) => json!(v.iter().map(exact::format_fraction).collect::<Vec<_>>()),
        None => Value::Null,
    }
}

/// The exact mask `a_j` from exact rules, if every rule is exact.
fn exact_mask(rules: &CurveRules) -> Option<Vec<Rational>> {
    rules.exact_mask().map(|m| m.coeffs)
}

fn curve_json(params: &SchemeParams, rules: &CurveRules, level: u32) -> Value {
    let list: Vec<Value> = rules
        .rules
        .iter()
        .map(|r| {
            json!({
                "offset": r.offset,
                "weights": r.weights,
                "exact": exact_strings(&r.exact),
                "paper": r.paper_notation(),
                "condition": r.condition,
            })
        })
        .collect();
    json!({
        "kind": "curve",
        "arity": rules.arity,
        "degree": params.basis.degree(),
        "basis": params.basis.to_string(),
        "weight": params.weight.to_string(),
        "level": level,
        "window": rules.nodes,
        "rules": list,
        "mask": rules.mask.coeffs,
        "mask_start": rules.mask.start,
        "mask_exact": exact_strings(&exact_mask(rules)),
        "warnings": rules.warnings.iter().map(|w| w.to_string()).collect::<Vec<_>>(),
    })
}

fn node_label(lambda: i64) -> String {
    match lambda {
        0 => "f[i]".to_owned(),
        l if l > 0 => format!("f[i+{l}]"),
        l => format!("f[i{l}]"),
    }
}

fn new_point_label(b: usize, alpha: usize) -> String {
    if alpha == 0 {
        format!("f[{b}i]")
    } else {
        format!("f[{b}i+{alpha}]")
    }
}

/// A rule as the paper writes it: `1/16 (5 f[i-1] + 10 f[i] + f[i+1])`.
fn rule_expression(weights: &[f64], exact_rule: &Option<Vec<Rational>>, nodes: &[i64]) -> String {
    let mut terms = Vec::new();
    let prefix = match exact_rule {
        Some(e) => {
            let den = e.iter().fold(BigInt::one(), |acc, r| {
                num_integer::Integer::lcm(&acc, r.denom())
            });
            for (r, &l) in e.iter().zip(nodes) {
                let n = (r * Rational::from_integer(den.clone())).to_integer();
                if n.is_zero() {
                    continue;
                }
                let coef = if n == BigInt::one() {
                    String::new()
                } else if n == -BigInt::one() {
                    "-".to_owned()
                } else {
                    format!("{n} ")
                };
                terms.push(format!("{coef}{}", node_label(l)));
            }
            if den.is_one() {
                String::new()
            } else {
                format!("1/{den} ")
            }
        }
        None => {
            for (w, &l) in weights.iter().zip(nodes) {
                terms.push(format!("{} {}", decimal(*w), node_label(l)));
            }
            String::new()
        }
    };
    format!("{prefix}({})", terms.join(" + ").replace("+ -", "- "))
}

/// `x` with 10 decimals, without the sign of a value that rounds to zero (the rounding residue
/// `-1e-17` of an interpolating rule reads `0.0000000000`, not `-0.0000000000`).
fn decimal(x: f64) -> String {
    let s = format!("{x:.10}");
    match s.strip_prefix('-') {
        Some(digits) if digits.bytes().all(|b| b == b'0' || b == b'.') => digits.to_owned(),
        _ => s,
    }
}

/// An evaluation point `x` as a reader writes it, from its fraction `(num, den)`
/// ([`wlsub_core::Window::offset_fraction`]): a short decimal where it has one (`-0.25`), else
/// the fraction in lowest terms (`-1/3`, not `-0.3333333333333333`).
fn offset_text(x: f64, (num, den): (i64, i64)) -> String {
    let g = num_integer::gcd(num, den).max(1);
    let (n, d) = (num / g, den / g);
    // Decimals end where the denominator has no prime factor but 2 and 5.
    let mut rest = d;
    for p in [2, 5] {
        while rest % p == 0 {
            rest /= p;
        }
    }
    if rest == 1 {
        x.to_string()
    } else {
        format!("{n}/{d}")
    }
}

/// The rules as text, under the level asked for (a stationary scheme's rules, made once, are
/// every level's).
fn curve_text(params: &SchemeParams, rules: &CurveRules, level: u32) -> String {
    let mut s = format!(
        "scheme: {} (level {})\nwindow: {} nodes {:?}\n",
        params.describe(),
        level,
        rules.window,
        rules.nodes
    );
    for (alpha, r) in rules.rules.iter().enumerate() {
        s += &format!(
            "{:<9} = {}    (x = {})\n",
            new_point_label(rules.arity, alpha),
            rule_expression(&r.weights, &r.exact, &rules.nodes),
            offset_text(r.offset, rules.window.offset_fraction(rules.arity, alpha))
        );
    }
    let mask = match exact_mask(rules) {
        Some(e) => exact::format_common(&e),
        None => format!(
            "({})",
            rules
                .mask
                .coeffs
                .iter()
                .map(|c| decimal(*c))
                .collect::<Vec<_>>()
                .join(", ")
        ),
    };
    s += &format!(
        "mask a[{}..{}] = {mask}",
        rules.mask.start,
        rules.mask.end()
    );
    for w in &rules.warnings {
        s += &format!("\nwarning: {w}");
    }
    s
}

fn matrix(weights: &[f64], m: usize) -> Vec<Vec<f64>> {
    weights.chunks(m).map(|r| r.to_vec()).collect()
}

fn surface_json(params: &SurfaceParams, rules: &SurfaceRules, level: u32) -> Value {
    let m = rules.nodes.len();
    let list: Vec<Value> = rules
        .rules
        .iter()
        .map(|r| {
            json!({
                "offset": r.offset,
                "weights": matrix(&r.weights, m),
                "exact": r.exact.as_ref().map(|e| {
                    e.chunks(m)
                        .map(|row| row.iter().map(exact::format_fraction).collect::<Vec<_>>())
                        .collect::<Vec<_>>()
                }),
                "condition": r.condition,
            })
        })
        .collect();
    // The bivariate mask a_{α - bλ, β - bδ}.
    let b = rules.arity as i64;
    let lo = rules.nodes[0];
    let hi = rules.nodes[m - 1];
    let start = -b * hi;
    let size = (b * (hi - lo) + b) as usize;
    let mut mask = vec![vec![0.0; size]; size];
    for (k, r) in rules.rules.iter().enumerate() {
        let (alpha, beta) = ((k as i64) / b, (k as i64) % b);
        for (i, &l) in rules.nodes.iter().enumerate() {
            for (j, &d) in rules.nodes.iter().enumerate() {
                let (x, y) = (alpha - b * l - start, beta - b * d - start);
                mask[x as usize][y as usize] += r.weights[i * m + j];
            }
        }
    }
    json!({
        "kind": "surface",
        "arity": rules.arity,
        "degree": params.curve.basis.degree(),
        "fit": params.fit.to_string(),
        "combine": params.combine.to_string(),
        "weight": params.curve.weight.to_string(),
        "level": level,
        "window": rules.nodes,
        "rules": list,
        "mask": mask,
        "mask_start": [start, start],
        "warnings": rules.warnings.iter().map(|w| w.to_string()).collect::<Vec<_>>(),
    })
}

/// As [`curve_text`], for surfaces.
fn surface_text(params: &SurfaceParams, rules: &SurfaceRules, level: u32) -> String {
    let m = rules.nodes.len();
    let mut s = format!(
        "scheme: {} (level {})\nwindow: {}×{} nodes {:?} along each axis (rows: λ, columns: δ)\n",
        params.describe(),
        level,
        m,
        m,
        rules.nodes
    );
    let b = rules.arity;
    for (k, r) in rules.rules.iter().enumerate() {
        let (alpha, beta) = (k / b, k % b);
        s += &format!(
            "f[{b}i+{alpha}, {b}j+{beta}]  at (x, y) = ({}, {}):\n",
            r.offset[0], r.offset[1]
        );
        match &r.exact {
            Some(e) => {
                let den = e.iter().fold(BigInt::one(), |acc, q| {
                    num_integer::Integer::lcm(&acc, q.denom())
                });
                if !den.is_one() {
                    s += &format!("  1/{den} ×\n");
                }
                for row in e.chunks(m) {
                    let cells: Vec<String> = row
                        .iter()
                        .map(|q| {
                            format!(
                                "{:>8}",
                                (q * Rational::from_integer(den.clone())).to_integer()
                            )
                        })
                        .collect();
                    s += &format!("  [{}]\n", cells.join(""));
                }
            }
            None => {
                for row in r.weights.chunks(m) {
                    let cells: Vec<String> = row.iter().map(|w| format!("{w:>14.10}")).collect();
                    s += &format!("  [{}]\n", cells.join(""));
                }
            }
        }
    }
    for w in &rules.warnings {
        s += &format!("warning: {w}\n");
    }
    s.trim_end().to_owned()
}

/// The arguments of `wlsub refine`.
pub struct RefineArgs {
    pub input: PathBuf,
    pub output: PathBuf,
    /// `--format`: the output format whatever the output's name says.
    pub format: Option<String>,
    pub levels: u32,
    pub start_level: u32,
    pub closed: bool,
    pub grid: Option<String>,
    /// `--wrap` as given (`None`: an open net).
    pub wrap: Option<String>,
    pub fit: String,
    pub combine: String,
    /// `--fit` or `--combine` was given (they apply to nets only).
    pub surface_options: bool,
    /// A cap on the refined points (none when `None`: the memory budget decides).
    pub max_points: Option<u64>,
    /// `--max-memory` as given (`None`: a share of the machine's memory).
    pub max_memory: Option<String>,
    pub scheme: SchemeArgs,
    pub flip_normals: bool,
    /// `--with curvature`: a curvature column (CSV) or array (JSON).
    pub curvature: bool,
}

#[derive(Clone, Copy, PartialEq)]
enum OutputFormat {
    Csv,
    Obj,
    Json,
}

/// Whether a path given for a file is `-`: standard input or output.
pub fn is_stdio(path: &Path) -> bool {
    path.as_os_str() == "-"
}

/// Whether `path` is a device, a named pipe or this process's standard output or error
/// (`/dev/null`, `/dev/stdout`, a FIFO): written to as it is, whatever its name says.
pub fn is_device_or_pipe(path: &Path) -> bool {
    wlsub_core::output::is_stream_target(path)
}

/// The output format: `--format` if given, else the output's extension; CSV on standard output.
fn output_format(path: &Path, format: Option<&str>) -> Result<OutputFormat> {
    if path.is_dir() {
        bail!(
            "cannot write {}: that is a folder; name a file to write (.csv, .obj or .json)",
            shown(path)
        );
    }
    let by_name = if is_stdio(path) {
        Some("csv".to_owned())
    } else {
        path.extension()
            .and_then(|e| e.to_str())
            .map(str::to_ascii_lowercase)
    };
    match format.map(str::to_owned).or(by_name).as_deref() {
        Some("csv") => Ok(OutputFormat::Csv),
        Some("obj") => Ok(OutputFormat::Obj),
        Some("json") => Ok(OutputFormat::Json),
        _ => {
            // `-o .csv`: a name of a dot and an extension is a hidden file without one.
            let dotted = path
                .file_name()
                .and_then(|n| n.to_str())
                .and_then(|n| n.strip_prefix('.'))
                .filter(|e| ["csv", "obj", "json"].contains(&e.to_ascii_lowercase().as_str()));
            if let Some(ext) = dotted {
                bail!(
                    "cannot tell the output format of {}: a name that starts with a dot has no \
                     extension; name the file, e.g. out.{ext}",
                    shown(path)
                );
            }
            bail!(
                "cannot tell the output format of {}: use a .csv, .obj or .json file name, or \
                 give --format csv, obj or json",
                shown(path)
            )
        }
    }
}

/// Fails if `output` names the file `input` (the same path, a link to it, or another name of
/// it): refining into it would replace the data the result is made from. `-` is a stream, not
/// the file of that name.
pub fn check_not_input(input: &Path, output: &Path) -> Result<()> {
    if is_stdio(input) || is_stdio(output) {
        return Ok(());
    }
    let (Ok(a), Ok(b)) = (std::fs::metadata(input), std::fs::metadata(output)) else {
        return Ok(());
    };
    #[cfg(unix)]
    let same = {
        use std::os::unix::fs::MetadataExt;
        (a.dev(), a.ino()) == (b.dev(), b.ino())
    };
    #[cfg(not(unix))]
    let same = {
        let _ = (a, b);
        std::fs::canonicalize(input).ok() == std::fs::canonicalize(output).ok()
    };
    if same {
        bail!(
            "the output {} is the input file: refining into it would replace the input; name another output",
            shown(output)
        );
    }
    Ok(())
}

/// A polygon too short for the window, said of the input file it came from, and with the
/// window that takes it: the even window of 2 points (`ν = 1`) for 2, a smaller `ν` for more.
fn too_few_points(e: anyhow::Error, input: &Path) -> anyhow::Error {
    match e.downcast_ref::<wlsub_core::SchemeError>() {
        Some(wlsub_core::SchemeError::TooFewPoints { have, .. }) => {
            let hint = match *have {
                2 => "; the even window of ν = 1 (--window even --nu 1) takes 2",
                3.. => "; a smaller --nu takes them",
                _ => "",
            };
            let from = if is_stdio(input) {
                "standard input".to_owned()
            } else {
                shown(input)
            };
            anyhow!("{from}: {e}{hint}")
        }
        _ => e,
    }
}

/// A path for a message: quoted, control characters escaped, long names cut.
fn shown(path: &Path) -> String {
    quote_limited(&path.display().to_string(), 200)
}

fn parse_grid(s: &str) -> Result<(usize, usize)> {
    let bad = || anyhow!("--grid takes ROWSxCOLS, e.g. 8x12, got {}", quote(s));
    let (r, c) = s.split_once(['x', 'X', '×']).ok_or_else(bad)?;
    let parse = |v: &str| v.trim().parse::<usize>().map_err(|_| bad());
    let (rows, cols) = (parse(r)?, parse(c)?);
    if rows == 0 || cols == 0 {
        bail!("--grid needs at least 1 row and 1 column, got {}", quote(s));
    }
    Ok((rows, cols))
}

/// Points read whatever the budget, so that a small input always gets the refusal that names
/// the bytes its refinement needs (`--max-memory 1` asks for it).
const ALWAYS_READ: u64 = 1 << 20;

/// The reader's limits for a refinement within `budget` and `max_points`: a point read costs
/// 24 bytes in the table, so past `budget / 24` points (and [`ALWAYS_READ`]) the table alone
/// is over the budget, and past a `max_points` of 1000 or more the refinement (which has at
/// least as many points but for a few at clamped ends) is over the cap; reading stops there
/// instead of after the table has grown past them.
fn input_limits(budget: &memory::Budget, max_points: Option<u64>) -> wio::CsvLimits {
    let cap = max_points.filter(|&m| m >= 1000).unwrap_or(u64::MAX);
    wio::CsvLimits {
        points: (budget.bytes / 24).max(ALWAYS_READ).min(cap),
        ..wio::CsvLimits::default()
    }
}

/// `wlsub refine`: reads the input, checks the memory the refinement will hold against the
/// budget before refining, refines, and streams the result from the refined buffer into the
/// output file (atomically; nothing is written on error). A net written as CSV is never held
/// whole: its last level is computed and written a block of rows at a time.
pub fn refine(args: &RefineArgs) -> Result<()> {
    if args.grid.is_some() && crate::mesh::is_obj(&args.input) {
        bail!("--grid is for control nets in CSV; an .obj file is refined as a mesh: drop --grid");
    }
    if args
        .input
        .extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("svg"))
    {
        bail!(
            "{}: refine reads control points from CSV and meshes from OBJ; an SVG path opens in \
             the editor (wlsub FILE.svg), whose File › Export writes the refined curve as CSV, \
             SVG or OBJ",
            shown(&args.input)
        );
    }
    let format = output_format(&args.output, args.format.as_deref())?;
    check_not_input(&args.input, &args.output)?;
    let budget = memory::budget(args.max_memory.as_deref())?;
    let limits = input_limits(&budget, args.max_points);
    let read = |e: wio::ReadError| -> anyhow::Error {
        match e {
            wio::ReadError::TooManyPoints { line, .. } => {
                if args.max_points == Some(limits.points) {
                    anyhow!(
                        "line {line}: the input has more than {} points, more than --max-points \
                         allows",
                        limits.points
                    )
                } else {
                    anyhow!(
                        "line {line}: the input has more than {} points, more than the memory \
                         budget of {} ({}) holds; refine fewer points or {}",
                        limits.points,
                        memory::describe_bytes(budget.bytes as u128),
                        budget.source,
                        budget.raise_advice()
                    )
                }
            }
            e => e.into(),
        }
    };
    let table = if is_stdio(&args.input) {
        wio::read_points_csv_with(std::io::stdin().lock(), &limits)
            .map_err(read)
            .context("standard input")?
    } else {
        let file = File::open(&args.input)
            .with_context(|| format!("cannot open {}", shown(&args.input)))?;
        // A file that says it is too large is refused before it is read.
        if file
            .metadata()
            .is_ok_and(|m| m.is_file() && m.len() > limits.file_bytes)
        {
            return Err(anyhow::Error::from(wio::ReadError::TooLarge {
                limit: limits.file_bytes,
            })
            .context(shown(&args.input)));
        }
        wio::read_points_csv_with(file, &limits)
            .map_err(read)
            .with_context(|| shown(&args.input))?
    };
    let opts = RefineOptions::default()
        .with_levels(args.levels)
        .with_start_level(args.start_level)
        .with_closed(args.closed)
        .with_max_points(args.max_points.unwrap_or(u64::MAX));
    if args.curvature && args.grid.is_some() {
        bail!("--with curvature is for curves; a net refines to a surface, which has normals");
    }
    if args.curvature && format == OutputFormat::Obj {
        bail!("--with curvature applies to curves written as .csv or .json, not .obj");
    }
    if args.grid.is_none() && args.wrap.as_deref().is_some_and(|w| w != "none") {
        bail!("--wrap is for control nets (--grid ROWSxCOLS); a curve closes with --closed");
    }
    if args.grid.is_none() && args.flip_normals {
        bail!(
            "--flip-normals turns surfaces over (--grid ROWSxCOLS or an OBJ mesh); a curve has no normals"
        );
    }
    if args.grid.is_none() && args.surface_options {
        bail!("--fit and --combine are for surfaces (--grid ROWSxCOLS or an OBJ mesh), not curves");
    }
    if args.grid.is_some() && args.flip_normals && format == OutputFormat::Csv {
        bail!(
            "--flip-normals turns a surface's normals and faces over; CSV holds neither (write .obj or .json)"
        );
    }
    if args.grid.is_some() && args.closed {
        bail!("--closed is for curves; a control net closes with --wrap u, v or uv");
    }
    if args.grid.is_some() && args.scheme.ends_other_than_extrapolate() {
        bail!("--ends applies to curves; a control net's open sides always extrapolate");
    }
    if args.closed && args.scheme.ends_other_than_extrapolate() {
        bail!("--ends shapes the ends of an open curve; a --closed curve has none");
    }
    if let Some(grid) = &args.grid {
        let (rows, cols) = parse_grid(grid)?;
        let wrap: Wrap = args.wrap.as_deref().unwrap_or("none").parse()?;
        let (wrap_u, wrap_v) = (wrap.u, wrap.v);
        let table_bytes = table.points.capacity() * size_of::<[f64; 3]>();
        let net = Net::new(rows, cols, table.points, wrap_u, wrap_v)?;
        let scheme = SurfaceScheme::new(surface_params(&args.scheme, &args.fit, &args.combine)?)?;
        let need = memory::net_need(
            scheme.window(),
            scheme.params().curve.arity,
            (rows, cols),
            (wrap_u, wrap_v),
            table_bytes,
            args.levels,
            format != OutputFormat::Csv,
        );
        need.check(&budget)?;
        if format == OutputFormat::Csv {
            // The last level is written a block of rows at a time, each block checked before it
            // is written; an overflow stops the write and leaves no file (nor the old one
            // replaced).
            let stream = refine_net_rows(&scheme, &net, &opts)?;
            let mut overflow = None;
            let written = write_output(&args.output, |w| {
                stream.for_each_block(|block| {
                    if let Some(i) = output::first_non_finite(block.points) {
                        overflow = Some(block.first_row * stream.cols() + i);
                        return Err(std::io::Error::other("a refined point is not finite"));
                    }
                    wio::write_points_csv(&mut *w, block.points, 3)
                })
            });
            if let Some(index) = overflow {
                return Err(wlsub_core::curve::overflow_error(index, &net.points).into());
            }
            written?;
        } else {
            let mut mesh = refine_surface(&scheme, &net, &opts)?;
            check_finite_refinement(&mesh.positions, &net.points)?;
            // Outward (closed), up (open sheets), or turned over with --flip-normals: OBJ and
            // JSON alike, both having normals and faces.
            wlsub_core::orient::orient(&mut mesh, args.flip_normals);
            write_output(&args.output, |w| match format {
                OutputFormat::Obj => {
                    writeln!(
                        w,
                        "# wlsub refined surface, {}x{} grid",
                        mesh.rows, mesh.cols
                    )?;
                    wio::write_surface_obj(w, "surface", &mesh, 1)
                }
                _ => output::write_surface_json(w, &mesh),
            })?;
        }
        let said = wlsub_core::surface::applied_surface_warnings(
            scheme.params(),
            opts.start_level,
            opts.levels,
        );
        for w in said {
            eprintln!("warning: {w}");
        }
    } else {
        let scheme = Scheme::new(args.scheme.params()?)?;
        let robust = scheme.params().robust != wlsub_core::Robust::None;
        let shape = memory::CurveShape {
            window: scheme.window(),
            arity: scheme.arity(),
            points: table.points.len(),
            table_bytes: table.points.capacity() * size_of::<[f64; 3]>(),
            dimension: table.dimension,
            closed: args.closed,
            levels: args.levels,
            robust_steps: if robust {
                scheme.params().robust_levels
            } else {
                0
            },
            curvature: args.curvature,
        };
        memory::curve_need(&shape).check(&budget)?;
        let written = if table.dimension == 2 {
            // The 2D points replace the table (which holds z = 0 for them).
            let points: Vec<[f64; 2]> = table.points.iter().map(|p| [p[0], p[1]]).collect();
            drop(table);
            refine_curve_output(args, &scheme, &points, &opts, format)
        } else {
            refine_curve_output(args, &scheme, &table.points, &opts, format)
        };
        written.map_err(|e| too_few_points(e, &args.input))?;
        print_rule_warnings(&scheme, opts.start_level, opts.levels, !args.closed);
        let (windows, fallbacks) = scheme.robust_stats().take();
        if let Some(w) = wlsub_core::robust::fallback_warning(windows, fallbacks) {
            eprintln!("warning: {w}");
        }
    }
    report_peak();
    Ok(())
}

/// What `mask` says about the rules of the levels `start…start + levels − 1` (a badly
/// conditioned fit, negative weights), on stderr, once each and at most eight.
pub fn print_rule_warnings(scheme: &Scheme, start: u32, levels: u32, open: bool) {
    for text in wlsub_core::ends::applied_warnings(scheme, start, levels, open) {
        eprintln!("warning: {text}");
    }
}

/// Prints the peak resident memory on stderr when [`REPORT_PEAK_VAR`] is set.
pub fn report_peak() {
    if std::env::var_os(REPORT_PEAK_VAR).is_some()
        && let Some(peak) = memory::peak_resident_bytes()
    {
        eprintln!("peak resident memory: {peak} bytes");
    }
}

/// Set in the environment, `wlsub refine` and `wlsub export` print their peak resident memory
/// (`VmHWM`) on stderr when they are done (for `wlsub bench` and the tests).
pub const REPORT_PEAK_VAR: &str = "WLSUB_REPORT_PEAK";

/// Refines a curve of `D`-dimensional points and streams it to the output file.
fn refine_curve_output<const D: usize>(
    args: &RefineArgs,
    scheme: &Scheme,
    points: &[[f64; D]],
    opts: &RefineOptions,
    format: OutputFormat,
) -> Result<()> {
    let refined = refine_curve(scheme, points, opts)?;
    check_finite_refinement(&refined, points)?;
    let description = scheme.params().describe();
    let curvature = args.curvature.then(|| curvature_of(&refined, args.closed));
    if let Some(i) = curvature
        .as_deref()
        .and_then(|k| k.iter().position(|x| !x.is_finite()))
    {
        bail!(
            "the curvature at refined point {} is past the range of f64 (one over a spacing \
             of its neighbours near 1e-308 or below); nothing is written",
            i + 1
        );
    }
    write_output(&args.output, |w| match (format, &curvature) {
        (OutputFormat::Csv, Some(k)) => output::write_csv_with_column(w, &refined, "curvature", k),
        (OutputFormat::Csv, None) => output::write_csv(w, &refined),
        (OutputFormat::Obj, _) => output::write_curve_obj_points(w, "curve", &refined, args.closed),
        (OutputFormat::Json, k) => output::write_curve_json_with(
            w,
            output::CurveJson {
                closed: args.closed,
                levels: args.levels,
                scheme: &description,
            },
            &refined,
            k.as_deref(),
        ),
    })
}

/// The discrete curvature of a refined curve ([`wlsub_core::curvature`]): signed in the
/// plane, unsigned in space.
fn curvature_of<const D: usize>(points: &[[f64; D]], closed: bool) -> Vec<f64> {
    wlsub_core::curvature::curvature(points, closed)
}

/// Writes the output file atomically with `write`.
/// Writes the output file atomically, or to standard output for `-` (where a reader that stops
/// early, as `| head` does, is no error: nothing more is wanted).
pub fn write_output(
    path: &Path,
    write: impl FnOnce(&mut dyn Write) -> std::io::Result<()>,
) -> Result<()> {
    if !is_stdio(path) {
        return wio::write_atomic(path, write)
            .with_context(|| format!("cannot write {}", shown(path)));
    }
    let mut out = std::io::BufWriter::with_capacity(1 << 16, std::io::stdout().lock());
    match write(&mut out).and_then(|()| out.flush()) {
        Err(e) if e.kind() == std::io::ErrorKind::BrokenPipe => Ok(()),
        r => r.context("cannot write to standard output"),
    }
}

/// Standard output, whose write errors say that it was standard output that failed (a full
/// disk, a closed terminal), keeping their kind (a broken pipe is still no failure).
pub struct Stdout(std::io::StdoutLock<'static>);

/// Standard output for a command's text ([`Stdout`]).
pub fn stdout() -> Stdout {
    Stdout(std::io::stdout().lock())
}

fn stdout_error(e: std::io::Error) -> std::io::Error {
    std::io::Error::new(e.kind(), format!("cannot write to standard output: {e}"))
}

impl Write for Stdout {
    fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
        self.0.write(buf).map_err(stdout_error)
    }

    fn flush(&mut self) -> std::io::Result<()> {
        self.0.flush().map_err(stdout_error)
    }
}

/// `wlsub analyze`.
pub fn analyze(
    scheme: &SchemeArgs,
    level: Option<u32>,
    limit_levels: u32,
    json_out: bool,
) -> Result<()> {
    use wlsub_core::analysis;
    use wlsub_core::scheme_analysis::{DISTANCE_LEVELS, analyze_scheme};
    let params = scheme.params()?;
    // The analysis is of the rules inside a curve; `--ends` shapes only the ends of open ones.
    let ends_note = (params.ends != wlsub_core::Ends::Extrapolate).then_some(
        "--ends shapes only the ends of open curves; these are the numbers of the rules \
         between them",
    );
    let note = match (linear_note(params.robust), ends_note) {
        (Some(a), Some(b)) => Some(format!("{a}; {b}")),
        (a, b) => a.or(b).map(str::to_owned),
    };
    let note = note.as_deref();
    let non_stationary = params.is_non_stationary();
    let result = analyze_scheme(&params, level)?;
    let analysed = result.level;
    let samples = if limit_levels > 0 {
        let rules = curve_rules(&params, analysed)?;
        Some(analysis::basic_limit_function(&rules.mask, limit_levels)?)
    } else {
        None
    };
    let (report, distances) = (&result.report, &result.distances);
    let mut out = stdout();
    if json_out {
        let mut v = result.to_json(&params);
        if let (Value::Object(map), Some(s)) = (&mut v, &samples) {
            map.insert("limit_function".into(), json!(s));
        }
        if let (Value::Object(map), Some(note)) = (&mut v, note) {
            map.insert("note".into(), json!(note));
        }
        writeln!(out, "{}", serde_json::to_string_pretty(&v)?)?;
        return Ok(());
    }
    writeln!(out, "scheme: {}", params.describe())?;
    if let Some(note) = note {
        writeln!(out, "note: {note}")?;
    }
    if non_stationary {
        writeln!(
            out,
            "analysed: {}",
            if level.is_none() {
                "the stationary limit (level → ∞)".to_owned()
            } else {
                format!("the rules of level {analysed}, as a stationary scheme")
            }
        )?;
    }
    writeln!(out, "symbol: a(z) = {}", report.symbol)?;
    writeln!(out, "sum rules: {}", report.sum_rules)?;
    let degree = |d: Option<usize>| d.map_or("none".to_owned(), |d| d.to_string());
    writeln!(
        out,
        "polynomial generation degree: {}, reproduction degree: {} (parameter shift {})",
        degree(report.generation_degree),
        degree(report.reproduction_degree),
        report.parameter_shift
    )?;
    for w in &report.warnings {
        writeln!(out, "warning: {w}")?;
    }
    writeln!(
        out,
        "Hölder regularity: [{:.6}, {:.6}]{}",
        report.holder[0],
        report.holder[1],
        if report.jsr_exact { " (exact)" } else { "" }
    )?;
    let continuity = match report.continuity {
        Some(k) => format!("C^{k}"),
        // Hölder exponents below 0 mean a joint spectral radius of the difference rules above 1.
        None if report.holder[1] < 0.0 => {
            "none: the Hölder exponent is below 0, so the scheme does not converge to a continuous limit"
                .to_owned()
        }
        None => "convergence not proven".to_owned(),
    };
    writeln!(out, "continuity: {continuity}")?;
    writeln!(
        out,
        "support of the basic limit function: [{}, {}]",
        report.support[0], report.support[1]
    )?;
    writeln!(
        out,
        "noise variance factors Σc² per rule: {}",
        report
            .variance_factors
            .iter()
            .map(|v| format!("{v:.6}"))
            .collect::<Vec<_>>()
            .join(", ")
    )?;
    if let Some(d) = &distances {
        writeln!(out, "‖a_k − a_∞‖∞ for k = 0…{}:", DISTANCE_LEVELS - 1)?;
        for (k, v) in d.level_distances.iter().enumerate() {
            writeln!(out, "  k = {k:>2}: {v:.3e}")?;
        }
        writeln!(
            out,
            "asymptotically similar to its stationary limit: {}{}",
            if d.asymptotically_similar {
                "yes"
            } else {
                "no"
            },
            d.decay_rate.map_or(String::new(), |r| format!(
                " (distances decay like {r:.4}^k)"
            ))
        )?;
    }
    Ok(())
}

/// `wlsub conics`.
pub fn conics(points: usize, levels: u32, json_out: bool) -> Result<()> {
    use wlsub_core::samples::TestCurve;
    use wlsub_core::{Basis, Weight};
    // Checked before the circle is sampled: the widest scheme compared needs 5 points, and the
    // refined circles must fit the default cap (conics has no option to raise it).
    if points < 5 {
        bail!(
            "--points {points} is too few: the widest scheme compared (trig:auto, inverse, ν = 2) \
             fits windows of 5 points; give at least 5"
        );
    }
    let cap = wlsub_core::DEFAULT_MAX_POINTS;
    let out = u128::try_from(points)
        .unwrap_or(u128::MAX)
        .saturating_mul(1u128 << levels.min(100));
    if out > u128::from(cap) {
        bail!(
            "{points} points refined {} make {out} points, more than the {cap} conics refines; \
             use fewer --points or --levels",
            wlsub_core::error::counted(levels, "level", "levels")
        );
    }
    let circle = TestCurve::Circle.sample(points);
    let cases: Vec<(&str, SchemeParams, u32)> = vec![
        ("LS (Dyn et al.)", SchemeParams::default(), 0),
        (
            "paper (2.10), cosine, k0 = 0",
            SchemeParams::default().with_weight(Weight::Cosine),
            0,
        ),
        (
            "paper (2.10), cosine, k0 = 2",
            SchemeParams::default().with_weight(Weight::Cosine),
            2,
        ),
        (
            "trig:auto, uniform, ν = 1",
            SchemeParams::default().with_basis(Basis::TrigAuto),
            0,
        ),
        (
            "trig:auto, inverse, ν = 2",
            SchemeParams::default()
                .with_basis(Basis::TrigAuto)
                .with_weight(Weight::Inverse { power: 1.0 })
                .with_nu(2),
            0,
        ),
    ];
    let mut rows = Vec::new();
    for (name, params, k0) in cases {
        let scheme = Scheme::new(params)?;
        let opts = RefineOptions::default()
            .with_levels(levels)
            .with_start_level(k0)
            .with_closed(true);
        let refined = refine_curve(&scheme, &circle, &opts)?;
        let radii = refined.iter().map(|p| p[0].hypot(p[1]));
        let (lo, hi) = radii.fold((f64::INFINITY, 0.0f64), |(lo, hi), r| {
            (lo.min(r), hi.max(r))
        });
        rows.push(json!({
            "scheme": name,
            "points_out": refined.len(),
            "min_radius": lo,
            "max_radius": hi,
            "max_radius_error": (lo - 1.0).abs().max((hi - 1.0).abs()),
        }));
    }
    let mut out = stdout();
    if json_out {
        writeln!(
            out,
            "{}",
            serde_json::to_string_pretty(
                &json!({ "points": points, "levels": levels, "rows": rows })
            )?
        )?;
        return Ok(());
    }
    writeln!(
        out,
        "{points} samples of the unit circle, {levels} levels (closed)"
    )?;
    writeln!(
        out,
        "{:<32} {:>12} {:>12} {:>10}",
        "scheme", "min radius", "max radius", "error"
    )?;
    for r in &rows {
        writeln!(
            out,
            "{:<32} {:>12.9} {:>12.9} {:>10.2e}",
            r["scheme"].as_str().unwrap_or(""),
            r["min_radius"].as_f64().unwrap_or(f64::NAN),
            r["max_radius"].as_f64().unwrap_or(f64::NAN),
            r["max_radius_error"].as_f64().unwrap_or(f64::NAN)
        )?;
    }
    Ok(())
}

/// `wlsub noise`.
pub fn noise(draws: u32, seed: u64, json_out: bool) -> Result<()> {
    use wlsub_core::noise_study::{self, NoiseStudy};
    if draws == 0 || draws > noise_study::MAX_DRAWS {
        bail!(
            "--draws must be from 1 to {} (each draw takes 0.3 to 0.5 s), got {draws}",
            noise_study::MAX_DRAWS
        );
    }
    let mut study = NoiseStudy {
        draws,
        ..NoiseStudy::default()
    };
    study.noise.seed = seed;
    let report = noise_study::run(&study)?;
    let mut out = stdout();
    if json_out {
        writeln!(out, "{}", serde_json::to_string_pretty(&report)?)?;
        return Ok(());
    }
    writeln!(
        out,
        "noise benchmark: {} samples of sin(2πx) + 0.5 cos(6πx), σ = {}, {}% outliers of ±{}, {} levels, RMSE over x ∈ [0.1, 0.9], mean of {} draws",
        study.samples,
        study.noise.sigma,
        study.noise.outlier_fraction * 100.0,
        study.noise.outlier_size,
        study.levels,
        study.draws
    )?;
    writeln!(out, "{:<8} {:>8} {:>8}  scheme", "family", "RMSE", "max")?;
    for row in &report.rows {
        writeln!(
            out,
            "{:<8} {:>8.4} {:>8.4}  {}",
            row.family, row.rmse, row.max_error, row.scheme
        )?;
    }
    writeln!(
        out,
        "{:<8} {:>8.4} {:>8}  tricube local linear, 3 robustness iterations, best span {:.2}",
        "LOWESS", report.lowess.rmse, "", report.lowess.span
    )?;
    for family in ["LS", "WLS", "robust"] {
        if let Some(best) = report.best(family) {
            writeln!(out, "best {family:<6}: {:.4}  {}", best.rmse, best.scheme)?;
        }
    }
    Ok(())
}

/// `wlsub presets`.
pub fn presets() -> Result<()> {
    #[cfg(feature = "studio")]
    {
        let mut out = stdout();
        for name in wlsub_studio::preset_names() {
            writeln!(out, "{name}")?;
        }
        Ok(())
    }
    #[cfg(not(feature = "studio"))]
    bail!("this wlsub was built without the editor (feature \"studio\"), so it has no presets")
}

/// No subcommand: the editor.
pub fn studio(
    project: Option<PathBuf>,
    preset: Option<String>,
    screenshot: Option<PathBuf>,
) -> Result<()> {
    // The image is a PNG whatever the name: a name of another format would mislabel it.
    if let Some(path) = &screenshot
        && let Some(ext) = path.extension()
        && !ext.eq_ignore_ascii_case("png")
    {
        bail!(
            "--screenshot writes a PNG image: name it .png, not {}",
            wlsub_core::error::quote_limited(&path.display().to_string(), 200)
        );
    }
    #[cfg(feature = "studio")]
    {
        wlsub_studio::run(wlsub_studio::StudioOptions {
            project,
            preset,
            screenshot: screenshot.map(|p| (p, 10)),
            startup_message: None,
        })
        .map_err(|e| anyhow!("{e}"))
    }
    #[cfg(not(feature = "studio"))]
    {
        let _ = (project, preset, screenshot);
        bail!("this wlsub was built without the editor (feature \"studio\"); see `wlsub --help`")
    }
}

#[cfg(test)]
mod tests {
    use super::{decimal, offset_text};

    /// Rule weights are written with 10 decimals; a residue that rounds to zero has no sign.
    #[test]
    fn decimals_of_zero_have_no_sign() {
        assert_eq!(decimal(-1e-17), "0.0000000000");
        assert_eq!(decimal(-0.0), "0.0000000000");
        assert_eq!(decimal(-0.25), "-0.2500000000");
        assert_eq!(decimal(-4e-11), "-0.0000000000".trim_start_matches('-'));
        assert_eq!(decimal(-6e-11), "-0.0000000001");
        assert_eq!(decimal(1.0), "1.0000000000");
    }

    proptest::proptest! {
        /// Every evaluation point `c + (2α − b + 1)/(2b)` is written as a number or fraction
        /// that reads back as it, and as a fraction only where no short decimal ends it.
        #[test]
        fn evaluation_points_read_back_as_they_are(arity in 2usize..=16, alpha in 0usize..16, even in proptest::bool::ANY) {
            let alpha = alpha % arity;
            let kind = if even { wlsub_core::WindowKind::Even } else { wlsub_core::WindowKind::Odd };
            let window = wlsub_core::Window::new(kind, 2).expect("window");
            let x = (if even { 0.5 } else { 0.0 })
                + (2.0 * alpha as f64 - arity as f64 + 1.0) / (2.0 * arity as f64);
            let text = offset_text(x, window.offset_fraction(arity, alpha));
            let back = match text.split_once('/') {
                Some((n, d)) => {
                    let (n, d): (f64, u64) = (n.parse().expect("n"), d.parse().expect("d"));
                    // A fraction only where the decimal would not end: a prime other than 2, 5.
                    let mut rest = d;
                    for p in [2, 5] {
                        while rest % p == 0 {
                            rest /= p;
                        }
                    }
                    proptest::prop_assert!(rest > 1, "{} for {}", text, x);
                    n / d as f64
                }
                None => text.parse::<f64>().expect("number"),
            };
            proptest::prop_assert!((back - x).abs() < 1e-15, "{} for {}", text, x);
        }
    }
}
