//! The mesh subcommands: `refine` of an OBJ cage, `analyze --mesh`, `mask --mesh`.

use std::fs::File;
use std::io::Write;
use std::path::Path;

use anyhow::{Context, Result, bail};
use wlsub_core::error::quote_limited;
use wlsub_core::mesh::analysis::{analyze_ngon, default_analysis_level, ngon_mask};
use wlsub_core::mesh::obj::{
    folded_warning, orient_refined, read_obj, refined_mesh_header, undefined_normals_warning,
    vertex_normals_counted, write_mesh_obj_with_normals,
};
use wlsub_core::mesh::refine::check_finite_refinement;
use wlsub_core::mesh::{MeshScheme, PolyMesh, refine_mesh};
use wlsub_core::{Combine, RefineOptions, SurfaceFit, SurfaceParams, option_text};

use crate::memory::{self, Need};
use crate::options::SchemeArgs;

/// Whether `path` names an OBJ file (by its extension).
pub fn is_obj(path: &Path) -> bool {
    path.extension()
        .and_then(|e| e.to_str())
        .is_some_and(|e| e.eq_ignore_ascii_case("obj"))
}

/// The scheme of a mesh command (any robust mode; `b = 2`).
pub fn mesh_scheme(scheme: &SchemeArgs, fit: &str, combine: &str) -> Result<MeshScheme> {
    let params = SurfaceParams {
        curve: scheme.params()?,
        fit: option_text("fit", fit)?.parse::<SurfaceFit>()?,
        combine: option_text("combine", combine)?.parse::<Combine>()?,
    };
    Ok(MeshScheme::new(params)?)
}

/// What refining `mesh` `levels` times by `scheme` holds at its peak
/// ([`wlsub_core::mesh::memory::mesh_need`]).
pub fn mesh_need(mesh: &PolyMesh, levels: u32, scheme: &MeshScheme) -> Need {
    let need = wlsub_core::mesh::memory::mesh_need(mesh, levels, scheme);
    Need {
        input: need.input,
        output: need.output,
        working: need.working,
    }
}

/// `wlsub refine cage.obj -o out.obj`: reads, checks the memory budget, refines, orients
/// (outward; `--flip-normals` turns it over) and writes atomically. The output is named `.obj`,
/// or `format_obj` (`--format obj`) says OBJ whatever its name.
pub fn refine_obj(
    input: &Path,
    output: &Path,
    opts: &RefineOptions,
    scheme: &MeshScheme,
    max_memory: Option<&str>,
    (flip, format_obj): (bool, bool),
) -> Result<()> {
    if output.is_dir() {
        bail!(
            "{} is a folder: name the output .obj file",
            quote_limited(&output.display().to_string(), 200)
        );
    }
    if !format_obj
        && !is_obj(output)
        && !crate::commands::is_stdio(output)
        && !crate::commands::is_device_or_pipe(output)
    {
        bail!(
            "a mesh refines to an OBJ file: name the output .obj (or give --format obj), not {}",
            quote_limited(&output.display().to_string(), 200)
        );
    }
    crate::commands::check_not_input(input, output)?;
    let budget = memory::budget(max_memory)?;
    let shown = quote_limited(&input.display().to_string(), 200);
    let file = File::open(input).with_context(|| format!("cannot open {shown}"))?;
    wlsub_core::mesh::obj::check_readable_file(&file).with_context(|| shown.clone())?;
    if let Ok(meta) = file.metadata()
        && meta.len() > memory::ALWAYS_READ_OBJ
    {
        memory::obj_read_need(meta.len())
            .check(&budget)
            .with_context(|| format!("cannot read {shown}"))?;
    }
    let mesh = read_obj(std::io::BufReader::new(file)).with_context(|| shown.clone())?;
    mesh_need(&mesh, opts.levels, scheme).check(&budget)?;
    let mut fine = refine_mesh(scheme, &mesh, opts)?;
    check_finite_refinement(&fine)?;
    orient_refined(&mut fine, &mesh, flip);
    // The normals are written with the mesh, and read for the folded faces first.
    let (normals, undefined) = vertex_normals_counted(&fine);
    let folded = folded_warning(&fine, &normals);
    for w in [
        scheme.reduced_warning(),
        scheme.whole_cage_warning(&mesh),
        folded,
        wlsub_core::mesh::obj::size_warning(&mesh, &fine, scheme.params()),
        undefined_normals_warning(&fine, undefined),
    ]
    .into_iter()
    .flatten()
    .chain(scheme.rule_warnings(opts.start_level, opts.levels))
    {
        eprintln!("warning: {w}");
    }
    let (windows, fallbacks) = scheme.robust_stats().take();
    if let Some(w) = wlsub_core::robust::fallback_warning(windows, fallbacks) {
        eprintln!("warning: {w}");
    }
    crate::commands::write_output(output, |w| {
        writeln!(
            w,
            "{}",
            refined_mesh_header(&fine, &scheme.params().describe())
        )?;
        write_mesh_obj_with_normals(w, "mesh", &fine, &normals)
    })
}

/// Refuses what a mesh's mask or analysis has no use for: curve ends.
pub fn check_mesh_study(scheme: &SchemeArgs) -> Result<()> {
    if scheme.ends_other_than_extrapolate() {
        bail!("--ends applies to curves; a mesh's boundaries fit the points there are");
    }
    Ok(())
}

/// What a robust scheme's mask or analysis is of (its fits are not linear), if it is one.
fn linear_note(scheme: &MeshScheme) -> Option<&'static str> {
    crate::commands::linear_note(scheme.params().curve.robust)
}

/// `value` with a `note` key where `note` is given.
fn with_note(mut value: serde_json::Value, note: Option<&str>) -> serde_json::Value {
    if let (serde_json::Value::Object(map), Some(note)) = (&mut value, note) {
        map.insert("note".into(), note.into());
    }
    value
}

fn check_sides(n: Option<usize>) -> Result<usize> {
    match n {
        None => bail!("--mesh needs --face-sides N (the face the analysis is about, 3 to 64)"),
        Some(n) => Ok(n),
    }
}

/// `wlsub analyze --mesh --face-sides N`.
pub fn analyze(
    scheme: &MeshScheme,
    n: Option<usize>,
    level: Option<u32>,
    json_out: bool,
) -> Result<()> {
    let n = check_sides(n)?;
    let level = level.unwrap_or_else(|| default_analysis_level(scheme));
    let a = analyze_ngon(scheme, n, level)?;
    let leading = a.leading();
    let mut out = crate::commands::stdout();
    if json_out {
        let mut v = with_note(a.to_json(scheme, level), linear_note(scheme));
        if let serde_json::Value::Object(map) = &mut v {
            map.insert("matrix".into(), serde_json::json!(a.matrix_rows()));
        }
        writeln!(out, "{}", serde_json::to_string_pretty(&v)?)?;
        return Ok(());
    }
    writeln!(out, "scheme: {}", scheme.params().describe())?;
    if let Some(note) = linear_note(scheme) {
        writeln!(out, "note: {note}")?;
    }
    for w in a.warnings(scheme, level) {
        writeln!(out, "warning: {w}")?;
    }
    if scheme.params().curve.is_non_stationary() {
        if level == default_analysis_level(scheme) {
            writeln!(
                out,
                "level: {level} (the stationary limit: cos(d/2^k) = 1 there; --level K for level K's rules)"
            )?;
        } else {
            writeln!(out, "level: {level} (the rules of level {level})")?;
        }
    }
    writeln!(
        out,
        "local subdivision matrix around a {n}-gon: {0}×{0}",
        a.matrix.nrows()
    )?;
    writeln!(out, "leading eigenvalues (descending modulus):")?;
    for (k, (re, im)) in leading.iter().enumerate() {
        if im.abs() > 1e-12 {
            writeln!(
                out,
                "  λ{k} = {re:.12} {} {:.12}i",
                if *im < 0.0 { '-' } else { '+' },
                im.abs()
            )?;
        } else {
            writeln!(out, "  λ{k} = {re:.12}")?;
        }
    }
    writeln!(
        out,
        "Reif's necessary conditions for C¹ (λ₀ = 1 simple, λ₁ = λ₂ real, |λ₃| < λ₁): {}",
        if a.c1_candidate() { "hold" } else { "fail" }
    )?;
    // Above 1, the face grows at every level: that, not the winding of the eigenvalue 1 of
    // the constants, is what fails.
    let lead = a.eigenvalues.first().map_or(0.0, |&(re, im)| re.hypot(im));
    if lead > 1.0 + 1e-9 {
        writeln!(
            out,
            "the leading eigenvalue {lead:.6} is above 1: the refinement grows about a {n}-gon \
             at every level, so it diverges there"
        )?;
        return Ok(());
    }
    match a.subdominant_frequency() {
        Some(1) => writeln!(
            out,
            "λ₁'s eigenvectors turn once about the face (rotational frequency 1): the \
             characteristic map can be regular"
        )?,
        Some(k) => writeln!(
            out,
            "λ₁'s eigenvectors have rotational frequency {k}: the characteristic map winds {k} \
             times about the face's centre, so the limit is not C¹ there{}",
            if a.c1_candidate() {
                ", though Reif's conditions hold"
            } else {
                ""
            }
        )?,
        None => {}
    }
    Ok(())
}

/// `wlsub mask --mesh --face-sides N`: the stencils of the new vertices of an `N`-gon whose
/// vertices all have valence 4 (as after one step).
pub fn mask(scheme: &MeshScheme, n: Option<usize>, level: u32, json_out: bool) -> Result<()> {
    let n = check_sides(n)?;
    let mask = ngon_mask(scheme, n, level)?;
    let (labels, rows) = (&mask.vertices, &mask.stencils);
    let mut out = crate::commands::stdout();
    if json_out {
        let v = with_note(mask.to_json(scheme, level), linear_note(scheme));
        writeln!(out, "{}", serde_json::to_string_pretty(&v)?)?;
        return Ok(());
    }
    writeln!(out, "scheme: {}", scheme.params().describe())?;
    if let Some(note) = linear_note(scheme) {
        writeln!(out, "note: {note}")?;
    }
    for w in mask.warnings(scheme, level) {
        writeln!(out, "warning: {w}")?;
    }
    if scheme.params().curve.is_non_stationary() {
        writeln!(out, "level: {level} (the rules of level {level})")?;
    }
    writeln!(
        out,
        "new vertices of a {n}-gon (vertices [s, a, b]: quarter plane s, at (a+½, b+½)):"
    )?;
    for (s, w) in rows.iter().enumerate() {
        writeln!(out, "corner {s}:")?;
        for (l, x) in labels.iter().zip(w) {
            if x.abs() > 0.0 {
                // Rounding noise about an exact zero prints as 0, not -0.
                let x = if x.abs() < 5e-13 { 0.0 } else { *x };
                writeln!(out, "  [{}, {}, {}] {x:.12}", l[0], l[1], l[2])?;
            }
        }
    }
    Ok(())
}
