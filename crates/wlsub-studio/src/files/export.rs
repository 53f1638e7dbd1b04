//! Exports: refined curves (OBJ, CSV, SVG), refined surfaces (OBJ with normals and the control
//! net) and PNG pictures of the views, each written atomically.
//!
//! [`export_document`] refines and writes what the studio's Export writes; the studio and
//! `wlsub export` both call it (the surface workspace passes its cached refinement to
//! [`write_surface_export`], which is the same refinement bit for bit).

use std::fmt;
use std::io::{self, Write};
use std::path::{Path, PathBuf};

use wlsub_core::io::{self as core_io, write_atomic};
use wlsub_core::local::{CurveRefinement, SurfaceRefinement};
use wlsub_core::surface::SurfaceMesh;
use wlsub_core::{RefineOptions, Scheme, SurfaceScheme};

use wlsub_core::mesh::obj::{orient_mesh, orient_refined, refined_mesh_header, write_mesh_obj};
use wlsub_core::mesh::{MeshRefinement, MeshScheme, PolyMesh};

use crate::document::{ComparedSurfaceScheme, ControlNet, Document, MeshCage, Rgba};
use crate::files::project::{FileError, io_err};

/// The most points a curve export refines (as the curve workspace: more would stall the UI).
pub const MAX_EXPORT_CURVE_POINTS: u64 = 4_000_000;

/// The most points a surface refinement makes, in the editor and in exports.
pub const MAX_SURFACE_POINTS: u64 = 2_000_000;

/// What to export from a document.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ExportTarget {
    /// Curve `curve` refined by scheme `scheme`, in `format`.
    Curve {
        /// The curve's index.
        curve: usize,
        /// The curve scheme's index.
        scheme: usize,
        /// The file format.
        format: CurveFormat,
    },
    /// The control net refined by surface scheme `scheme`, as OBJ with normals and the net.
    Surface {
        /// The surface scheme's index.
        scheme: usize,
        /// Turn the surface over after orienting it (see [`wlsub_core::orient`]).
        flip_normals: bool,
    },
}

/// What an export wrote.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct ExportSummary {
    /// Refined points (curves) or vertices (surfaces) written.
    pub count: usize,
    /// "points" or "vertices".
    pub unit: &'static str,
    /// The scheme's name.
    pub scheme: String,
    /// The file.
    pub path: PathBuf,
    /// What `wlsub refine` would warn of the refinement written (robust fits that fell
    /// back), one sentence each.
    pub warnings: Vec<String>,
}

impl fmt::Display for ExportSummary {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "Exported {} {} of {} to {}",
            self.count,
            self.unit,
            self.scheme,
            crate::files::shown_path(&self.path)
        )
    }
}

/// Refines and writes what `target` names: the studio's Export and `wlsub export`.
pub fn export_document(
    document: &Document,
    target: &ExportTarget,
    path: &Path,
) -> Result<ExportSummary, FileError> {
    match *target {
        ExportTarget::Curve {
            curve,
            scheme,
            format,
        } => export_document_curve(document, curve, scheme, format, path),
        ExportTarget::Surface {
            scheme,
            flip_normals,
        } => {
            if let Some((mesh, warnings)) = refine_document_mesh(document, scheme)? {
                let summary = write_mesh_export(document, scheme, mesh, flip_normals, path)?;
                return Ok(ExportSummary {
                    warnings,
                    ..summary
                });
            }
            let mesh = refine_document_surface(document, scheme)?;
            write_surface_export(document, scheme, mesh, flip_normals, path)
        }
    }
}

/// How many `what`s there are and their numbers: "none", "1 curve, curve 0",
/// "3 curves, 0 to 2".
fn numbered(count: usize, what: &str) -> String {
    match count {
        0 => "none".to_owned(),
        1 => format!("1 {what}, {what} 0"),
        n => format!("{n} {what}s, 0 to {}", n - 1),
    }
}

fn export_document_curve(
    document: &Document,
    curve: usize,
    scheme: usize,
    format: CurveFormat,
    path: &Path,
) -> Result<ExportSummary, FileError> {
    let c = document.curves.get(curve).ok_or_else(|| {
        FileError::Other(format!(
            "there is no curve {curve}: curves are numbered from 0, and the project has {}",
            numbered(document.curves.len(), "curve")
        ))
    })?;
    let s = document.schemes.get(scheme).ok_or_else(|| {
        FileError::Other(format!(
            "there is no curve scheme {scheme}: schemes are numbered from 0, and the project has {}",
            numbered(document.schemes.len(), "scheme")
        ))
    })?;
    let cannot = |e: String| FileError::Other(format!("{} cannot refine {}: {e}", s.name, c.name));
    let (refined, (windows, fallbacks)) = Scheme::new(s.params.clone())
        .map_err(|e| e.to_string())
        .and_then(|scheme| {
            let opts = RefineOptions::default()
                .with_levels(s.levels)
                .with_start_level(s.start_level)
                .with_closed(c.closed)
                .with_max_points(MAX_EXPORT_CURVE_POINTS);
            let r = CurveRefinement::new(&scheme, &c.points, &opts).map_err(refine_error)?;
            Ok((r, scheme.robust_stats().take()))
        })
        .map_err(cannot)?;
    let points = refined.finest();
    let name = format!("{} {}", c.name, s.name);
    export_curve(
        path,
        format,
        &CurveExport {
            name: &name,
            points,
            closed: c.closed,
            color: s.color,
            control: &c.points,
        },
    )?;
    Ok(ExportSummary {
        count: points.len(),
        unit: "points",
        scheme: s.name.clone(),
        path: path.to_path_buf(),
        warnings: wlsub_core::robust::fallback_warning(windows, fallbacks)
            .into_iter()
            .collect(),
    })
}

/// The refinement of `net` by surface scheme `s` as the surface workspace makes it.
pub fn refine_net(
    scheme: &SurfaceScheme,
    net: &ControlNet,
    s: &ComparedSurfaceScheme,
) -> Result<SurfaceRefinement, String> {
    let core = net.to_core()?;
    SurfaceRefinement::new(scheme, &core, &workspace_options(s)).map_err(refine_error)
}

/// The words of [`refine_error`] that say a refinement is past the editor's size limit.
pub(crate) const EDITOR_LIMIT: &str = "the editor refines";

/// A refinement's error as the editor and `wlsub export` say it: their size limits are fixed
/// (a larger curve or surface would stall the editor), so the way out is fewer levels or the
/// command line's `wlsub refine`, which has none.
pub(crate) fn refine_error(e: wlsub_core::SchemeError) -> String {
    match e {
        wlsub_core::SchemeError::OutputTooLarge {
            levels,
            points,
            limit,
        } => format!(
            "{levels} levels would make {points} points, more than the {limit} {EDITOR_LIMIT}; use fewer levels, or `wlsub refine` for more"
        ),
        e => e.to_string(),
    }
}

/// The levels of `s` within the surface workspace's size limit.
fn workspace_options(s: &ComparedSurfaceScheme) -> RefineOptions {
    RefineOptions::default()
        .with_levels(s.levels)
        .with_start_level(s.start_level)
        .with_max_points(MAX_SURFACE_POINTS)
}

/// The refinement of control mesh `cage` by surface scheme `s` as the surface workspace
/// makes it.
pub fn refine_cage(
    scheme: &MeshScheme,
    cage: &MeshCage,
    s: &ComparedSurfaceScheme,
) -> Result<MeshRefinement, String> {
    let mesh = cage.to_core()?;
    MeshRefinement::new(scheme, &mesh, &workspace_options(s)).map_err(refine_error)
}

/// The document's control mesh refined by surface scheme `scheme` (its finest level) with what
/// `wlsub refine` warns of it, or None when the document's control is a net.
pub fn refine_document_mesh(
    document: &Document,
    scheme: usize,
) -> Result<Option<(PolyMesh, Vec<String>)>, FileError> {
    let Some(cage) = &document.surfaces.mesh else {
        return Ok(None);
    };
    let schemes = &document.surfaces.schemes;
    let s = schemes.get(scheme).ok_or_else(|| {
        FileError::Other(format!(
            "there is no surface scheme {scheme} (the project has {})",
            schemes.len()
        ))
    })?;
    MeshScheme::new(s.params.clone())
        .map_err(|e| e.to_string())
        .and_then(|x| {
            // The finest level alone, as `wlsub refine` makes it (the workspace's refinement,
            // bit for bit the same, also keeps every level and its stencils for local updates).
            let mesh = cage.to_core()?;
            let finest = wlsub_core::mesh::refine_mesh(&x, &mesh, &workspace_options(s))
                .map_err(refine_error)?;
            let (windows, fallbacks) = x.robust_stats().take();
            let warnings = [
                x.reduced_warning(),
                wlsub_core::robust::fallback_warning(windows, fallbacks),
            ];
            Ok(Some((finest, warnings.into_iter().flatten().collect())))
        })
        .map_err(|e| FileError::Other(format!("{} cannot refine the mesh: {e}", s.name)))
}

/// The name of surface scheme `scheme` ("surface" when there is no such scheme) and its OBJ
/// OBJ object name ([`obj_name`]).
fn scheme_names(document: &Document, scheme: usize) -> (String, String) {
    let scheme_name = document
        .surfaces
        .schemes
        .get(scheme)
        .map_or_else(|| "surface".to_owned(), |s| s.name.clone());
    let name = obj_name(&scheme_name, "surface");
    (scheme_name, name)
}

/// Orients a refined mesh (closed meshes outward, open ones up; turned over once more with
/// `flip_normals`) and writes it as OBJ with unit vertex normals: what a mesh export writes.
pub fn write_mesh_export(
    document: &Document,
    scheme: usize,
    mut mesh: PolyMesh,
    flip_normals: bool,
    path: &Path,
) -> Result<ExportSummary, FileError> {
    let (scheme_name, name) = scheme_names(document, scheme);
    // Decided on the cage, so that every level of it faces the same way.
    match document.surfaces.mesh.as_ref().map(|c| c.to_core()) {
        Some(Ok(cage)) => {
            orient_refined(&mut mesh, &cage, flip_normals);
        }
        _ => {
            orient_mesh(&mut mesh, flip_normals);
        }
    }
    write_atomic(path, |w| {
        let settings = document
            .surfaces
            .schemes
            .get(scheme)
            .map(|s| s.params.describe())
            .unwrap_or_default();
        writeln!(w, "{}", refined_mesh_header(&mesh, &settings))?;
        write_mesh_obj(&mut *w, &name, &mesh)
    })
    .map_err(io_err(path))?;
    Ok(ExportSummary {
        count: mesh.vertices().len(),
        unit: "vertices",
        scheme: scheme_name,
        path: path.to_path_buf(),
        warnings: Vec::new(),
    })
}

/// The document's control net refined by surface scheme `scheme`, as the workspace shows it.
pub fn refine_document_surface(
    document: &Document,
    scheme: usize,
) -> Result<SurfaceMesh, FileError> {
    let schemes = &document.surfaces.schemes;
    let s = schemes.get(scheme).ok_or_else(|| {
        FileError::Other(format!(
            "there is no surface scheme {scheme} (the project has {})",
            schemes.len()
        ))
    })?;
    SurfaceScheme::new(s.params.clone())
        .map_err(|e| e.to_string())
        .and_then(|x| refine_net(&x, &document.surfaces.net, s))
        .map(|r| r.mesh())
        .map_err(|e| FileError::Other(format!("{} cannot refine the net: {e}", s.name)))
}

/// Orients `mesh` (closed surfaces outward, open sheets up; turned over once more with
/// `flip_normals`) and writes it with the control net: what a surface export writes.
pub fn write_surface_export(
    document: &Document,
    scheme: usize,
    mut mesh: SurfaceMesh,
    flip_normals: bool,
    path: &Path,
) -> Result<ExportSummary, FileError> {
    let (scheme_name, name) = scheme_names(document, scheme);
    wlsub_core::orient::orient(&mut mesh, flip_normals);
    export_surface_obj(path, &name, &mesh, &document.surfaces.net).map_err(io_err(path))?;
    Ok(ExportSummary {
        count: mesh.positions.len(),
        unit: "vertices",
        scheme: scheme_name,
        path: path.to_path_buf(),
        warnings: Vec::new(),
    })
}

/// Writes the refined surface of `mesh` with normals and the control net as a second object,
/// as given (see [`write_surface_export`] for the oriented export).
pub fn export_surface_obj(
    path: &Path,
    name: &str,
    mesh: &SurfaceMesh,
    net: &ControlNet,
) -> io::Result<()> {
    write_atomic(path, |w| {
        writeln!(
            w,
            "# wlsub refined surface {}×{} and its {}×{} control net",
            mesh.rows, mesh.cols, net.rows, net.cols
        )?;
        core_io::write_surface_obj(&mut *w, name, mesh, 1)?;
        let core_net = net.to_core().map_err(io::Error::other)?;
        core_io::write_net_obj(&mut *w, "control_net", &core_net, mesh.positions.len() + 1)
    })
}

/// The formats a refined curve can be exported to.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum CurveFormat {
    /// Wavefront OBJ: vertices and one polyline.
    Obj,
    /// One `x,y` line per point.
    Csv,
    /// An SVG drawing of the curve (and its control polygon).
    Svg,
}

impl CurveFormat {
    /// The file extension.
    pub fn extension(self) -> &'static str {
        match self {
            CurveFormat::Obj => "obj",
            CurveFormat::Csv => "csv",
            CurveFormat::Svg => "svg",
        }
    }

    /// The format of a path's extension.
    pub fn from_path(path: &Path) -> Option<Self> {
        match path
            .extension()?
            .to_string_lossy()
            .to_ascii_lowercase()
            .as_str()
        {
            "obj" => Some(CurveFormat::Obj),
            "csv" => Some(CurveFormat::Csv),
            "svg" => Some(CurveFormat::Svg),
            _ => None,
        }
    }
}

/// A refined curve to export.
pub struct CurveExport<'a> {
    /// The object name (scheme and curve).
    pub name: &'a str,
    /// The refined points.
    pub points: &'a [[f64; 2]],
    /// Closed or open.
    pub closed: bool,
    /// Its colour (SVG).
    pub color: Rgba,
    /// The control polygon, drawn under the curve in SVG.
    pub control: &'a [[f64; 2]],
}

/// Exports a refined curve.
pub fn export_curve(
    path: &Path,
    format: CurveFormat,
    c: &CurveExport<'_>,
) -> Result<(), FileError> {
    if c.points.is_empty() {
        return Err(FileError::Other(
            "there is no refined curve to export".to_owned(),
        ));
    }
    let points3: Vec<[f64; 3]> = c.points.iter().map(|p| [p[0], p[1], 0.0]).collect();
    write_atomic(path, |w| match format {
        CurveFormat::Obj => {
            core_io::write_curve_obj(w, &obj_name(c.name, "curve"), &points3, c.closed)
        }
        CurveFormat::Csv => core_io::write_points_csv(w, &points3, 2),
        CurveFormat::Svg => write_svg(w, c),
    })
    .map_err(io_err(path))
}

/// An OBJ object name: no spaces (`×` as `x`, what is not a letter, digit, `-` or `.` as `_`),
/// `fallback` for an empty name.
fn obj_name(name: &str, fallback: &str) -> String {
    let cleaned: String = name
        .chars()
        .map(|c| match c {
            '×' => 'x',
            c if c.is_alphanumeric() || c == '-' || c == '.' => c,
            _ => '_',
        })
        .collect();
    if cleaned.is_empty() {
        fallback.to_owned()
    } else {
        cleaned
    }
}

/// `s` as XML character data: markup escaped, and the characters XML 1.0 does not allow (the
/// control characters but tab, line feed and carriage return, and U+FFFE, U+FFFF) as spaces,
/// so that a name with any of them still makes a file every XML reader takes.
fn xml_escape(s: &str) -> String {
    let allowed = |c: char| {
        (!c.is_control() || matches!(c, '\t' | '\n' | '\r'))
            && !matches!(c, '\u{fffe}' | '\u{ffff}')
    };
    s.chars()
        .map(|c| if allowed(c) { c } else { ' ' })
        .collect::<String>()
        .replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}

/// The SVG of a curve export: its paths in the curve's own coordinates at full precision (`y`
/// negated, as SVG's y points down), framed by the `viewBox` and drawn 800 pixels across, so
/// that Import SVG path gives the control polygon back exactly (the first path), and other
/// tools read the curve's numbers.
fn write_svg(w: &mut dyn Write, c: &CurveExport<'_>) -> io::Result<()> {
    let mut min = [f64::INFINITY; 2];
    let mut max = [f64::NEG_INFINITY; 2];
    for p in c.points.iter().chain(c.control) {
        for d in 0..2 {
            min[d] = min[d].min(p[d]);
            max[d] = max[d].max(p[d]);
        }
    }
    let span = (max[0] - min[0]).max(max[1] - min[1]);
    // A curve of one point (or none of extent) is framed as a unit square about it.
    let span = if span > 0.0 && span.is_finite() {
        span
    } else {
        1.0
    };
    let margin = 0.05 * span;
    let (view_w, view_h) = (
        max[0] - min[0] + 2.0 * margin,
        max[1] - min[1] + 2.0 * margin,
    );
    // Pixels from ratios of the view's sides (≤ 1), and the dots' radius from the view's
    // size: 800 / span overflowed for a curve 1e-308 across (`width="inf"`, dots of radius 0).
    let across = span + 2.0 * margin;
    let (width, height) = (
        (800.0 * (view_w / across)).max(1.0),
        (800.0 * (view_h / across)).max(1.0),
    );
    // SVG's y points down: the curve's y is negated, which Import SVG path turns back.
    let (x0, y0) = (min[0] - margin, -max[1] - margin);
    let path = |pts: &[[f64; 2]], closed: bool| {
        let mut d = String::new();
        for (i, p) in pts.iter().enumerate() {
            let y = -p[1] + 0.0;
            d.push_str(&format!(
                "{}{},{} ",
                if i == 0 { "M" } else { "L" },
                svg_number(p[0]),
                svg_number(y)
            ));
        }
        if closed {
            d.push('Z');
        }
        d
    };
    writeln!(
        w,
        r#"<svg xmlns="http://www.w3.org/2000/svg" width="{width:.0}" height="{height:.0}" viewBox="{} {} {} {}">"#,
        svg_number(x0),
        svg_number(y0),
        svg_number(view_w),
        svg_number(view_h)
    )?;
    writeln!(w, "  <title>{}</title>", xml_escape(c.name))?;
    // Strokes and dots in pixels whatever the curve's units.
    let radius = svg_number(3.0 * (across / 800.0));
    if !c.control.is_empty() {
        writeln!(
            w,
            r##"  <path id="control-polygon" d="{}" fill="none" stroke="#888888" stroke-width="1" vector-effect="non-scaling-stroke"/>"##,
            path(c.control, c.closed)
        )?;
        for p in c.control {
            writeln!(
                w,
                r##"  <circle cx="{}" cy="{}" r="{radius}" fill="#ffffff" stroke="#333333" stroke-width="1" vector-effect="non-scaling-stroke"/>"##,
                svg_number(p[0]),
                svg_number(-p[1] + 0.0)
            )?;
        }
    }
    writeln!(
        w,
        r##"  <path id="refined-curve" d="{}" fill="none" stroke="#{:02x}{:02x}{:02x}" stroke-width="2" stroke-linejoin="round" vector-effect="non-scaling-stroke"/>"##,
        path(c.points, c.closed),
        c.color[0],
        c.color[1],
        c.color[2]
    )?;
    writeln!(w, "</svg>")
}

/// A coordinate as an SVG export writes it: the shortest decimal that reads back as the same
/// f64, in exponent form outside `1e-5 ≤ |x| < 1e16` (a curve 1e-300 across was written with
/// some 300 zeros a number, and SVG readers take `1e-300`).
fn svg_number(x: f64) -> String {
    if x == 0.0 || (1e-5..1e16).contains(&x.abs()) {
        format!("{x}")
    } else {
        format!("{x:e}")
    }
}

/// Writes an RGBA image as PNG.
pub fn save_png(path: &Path, image: &egui::ColorImage) -> Result<(), FileError> {
    let [w, h] = image.size;
    let (Ok(w32), Ok(h32)) = (u32::try_from(w), u32::try_from(h)) else {
        return Err(FileError::Other("the image is too large".to_owned()));
    };
    let bytes: Vec<u8> = image.pixels.iter().flat_map(|c| c.to_array()).collect();
    let Some(buffer) = image::RgbaImage::from_raw(w32, h32, bytes) else {
        return Err(FileError::Other(
            "the screenshot has the wrong size".to_owned(),
        ));
    };
    let mut encoded = Vec::new();
    buffer
        .write_to(&mut io::Cursor::new(&mut encoded), image::ImageFormat::Png)
        .map_err(|e| {
            FileError::Other(format!(
                "{}: cannot encode PNG: {e}",
                crate::files::shown_path(path)
            ))
        })?;
    write_atomic(path, |w| w.write_all(&encoded)).map_err(io_err(path))
}

/// The most characters of an export name's words; a longer name is cut and told apart by a
/// hash of all its words.
const EXPORT_STEM_CHARS: usize = 80;

/// A file name for an export: the project's name, the scheme's and the extension, with
/// anything that is not a letter or a digit made a dash (`torus-WLS-inverse-distance.obj`).
/// Names past [`EXPORT_STEM_CHARS`] keep their first words and end in eight hex digits of a
/// hash of the whole name, so that two schemes whose names differ only at the end do not get
/// the same file.
pub fn default_export_name(project: &str, scheme: Option<&str>, extension: &str) -> String {
    let mut words = Vec::new();
    for part in std::iter::once(project).chain(scheme) {
        words.extend(
            // "3×3" is "3x3" in a file name, "ν = 2" "nu-2".
            part.replace('×', "x")
                .replace('ν', "nu")
                .split(|c: char| !c.is_alphanumeric())
                .filter(|w| !w.is_empty())
                .map(str::to_owned),
        );
    }
    let whole = words.join("-");
    let mut stem = String::new();
    for w in &words {
        if stem.chars().count() + w.chars().count() > EXPORT_STEM_CHARS {
            // FNV-1a: the same digits on every machine and release.
            let hash = whole.bytes().fold(0x811c_9dc5u32, |h, b| {
                (h ^ u32::from(b)).wrapping_mul(0x0100_0193)
            });
            stem.push_str(&format!("-{hash:08x}"));
            break;
        }
        if !stem.is_empty() {
            stem.push('-');
        }
        stem.push_str(w);
    }
    if stem.is_empty() || stem.starts_with('-') {
        stem.insert_str(0, "export");
    }
    format!("{stem}.{extension}")
}
