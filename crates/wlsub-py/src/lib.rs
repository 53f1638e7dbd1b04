//! `import wlsub`: weighted least squares subdivision for numpy arrays, built on `wlsub-core`.
//!
//! Arrays come in without a copy when they are C-contiguous float64 (anything else that
//! converts to float64 is converted once) and go out as arrays that own the core's buffers.
//! Refinements and analyses run without the GIL.

mod convert;
mod mesh;
mod scheme;

use std::fs::File;
use std::path::PathBuf;

use numpy::{PyArrayDyn, PyArrayMethods, PyUntypedArrayMethods};
use pyo3::prelude::*;
use wlsub_core::curve::check_finite_refinement;
use wlsub_core::io::{self as wio, ReadError};
use wlsub_core::surface::{Net, SurfaceMesh, refine_net as core_refine_net};
use wlsub_core::{
    Combine, DEFAULT_MAX_POINTS, RefineOptions, SchemeError, SurfaceFit, SurfaceParams,
    SurfaceScheme, Wrap, option_text, refine_curve,
};

use crate::convert::{float_array, os_error, owned_array, shape_text, value_error, whole};
use crate::scheme::PyScheme;

/// The `(N, D)` points of a polygon (`D` = 2 or 3) as a flat row-major slice.
fn polygon<'a>(view: &'a numpy::PyReadonlyArrayDyn<'_, f64>) -> PyResult<(&'a [f64], usize)> {
    let dim = match view.shape() {
        [_, d @ (2 | 3)] => *d,
        _ => {
            return Err(value_error(format!(
                "points must be an (N, 2) or (N, 3) array, got shape {}",
                shape_text(view.shape())
            )));
        }
    };
    let flat = view.as_slice().map_err(value_error)?;
    Ok((flat, dim))
}

/// Refines a polygon ``levels`` times and returns the finest polygon.
///
/// ``points`` is an ``(N, 2)`` or ``(N, 3)`` array (any dtype that converts to float64; a
/// C-contiguous float64 array is read in place). The result is a new ``(M, D)`` float64 array.
/// Each step of an open polygon keeps the new points of parameter ``[-1/2, N-1/2]`` of the
/// polygon it refines (windows shifted inward at the ends): for even ``arity`` or an odd window
/// the curve stays within ``[-1/2, N-1/2]``; an odd ``arity`` with an even window keeps the
/// points at ``±1/2`` and reaches ``1/(2(b-1))`` further at each end in the limit (see
/// ``ends`` in the README). ``closed=True`` treats it as cyclic. ``start_level`` is the level ``k0`` of the
/// first step (non-stationary schemes). Raises ``ValueError`` for bad data (non-finite
/// values, too few points for the window, more than ``max_points`` output points, a scheme
/// with other ``ends`` than the default for a closed curve), ``TypeError`` for arrays that are
/// not numbers and ``OverflowError`` for integers past 64 bits. Warns (``RuntimeWarning``) where the command
/// line warns: rules with negative weights or badly conditioned fits, robust fits that fell
/// back. Runs without the GIL.
#[pyfunction]
#[pyo3(
    signature = (points, scheme, levels = 5, closed = false, start_level = 0, max_points = DEFAULT_MAX_POINTS as i64),
    text_signature = "(points, scheme, levels=5, closed=False, start_level=0, max_points=50000000)"
)]
fn refine<'py>(
    py: Python<'py>,
    points: &Bound<'py, PyAny>,
    scheme: &Bound<'py, PyScheme>,
    levels: i64,
    closed: bool,
    start_level: i64,
    max_points: i64,
) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
    let array = float_array(points, "points")?;
    let view = array.try_readonly()?;
    let (flat, dim) = polygon(&view)?;
    let scheme = scheme.get().scheme.clone();
    let ends = scheme.params().ends;
    if closed && ends != wlsub_core::Ends::Extrapolate {
        // As `wlsub refine --closed --ends …` refuses it: the setting would do nothing.
        return Err(value_error(format!(
            "ends shapes the ends of an open curve; a closed one (closed=True) has none (got \
             ends={:?}, leave it at the default)",
            ends.to_string()
        )));
    }
    let opts = RefineOptions::default()
        .with_levels(whole("levels", levels)?)
        .with_start_level(whole("start_level", start_level)?)
        .with_closed(closed)
        .with_max_points(whole("max_points", max_points)?);
    // The points go to the work's thread (which an interrupt leaves running).
    let flat = flat.to_vec();
    drop(view);
    // A scheme of the call's own (its rules are computed again, a few small fits a level), so
    // that an interrupt winds up this refinement and no other of the same `Scheme`.
    let scheme =
        std::sync::Arc::new(wlsub_core::Scheme::new(scheme.params().clone()).map_err(value_error)?);
    let work = scheme.clone();
    let stats = scheme.robust_stats();
    let refined = convert::interruptible(
        py,
        move || -> Result<Vec<f64>, SchemeError> {
            Ok(if dim == 2 {
                let input = flat.as_chunks::<2>().0;
                let refined = refine_curve(&work, input, &opts)?;
                check_finite_refinement(&refined, input)?;
                refined.into_flattened()
            } else {
                let input = flat.as_chunks::<3>().0;
                let refined = refine_curve(&work, input, &opts)?;
                check_finite_refinement(&refined, input)?;
                refined.into_flattened()
            })
        },
        || stats.cancel(),
    )?
    .map_err(value_error)?;
    let scheme = &*scheme;
    // What the command line prints as `warning: …`: the rules' own, and the robust fallbacks.
    for text in wlsub_core::ends::applied_warnings(scheme, opts.start_level, opts.levels, !closed) {
        mesh::warn(py, &text)?;
    }
    let (windows, fallbacks) = scheme.robust_stats().take();
    if let Some(text) = wlsub_core::robust::fallback_warning(windows, fallbacks) {
        mesh::warn(py, &text)?;
    }
    owned_array(py, &[refined.len() / dim, dim], refined)
}

/// The `(R, C, 3)` grid of a control net as its rows, columns and row-major points.
fn grid(array: &Bound<'_, PyArrayDyn<f64>>, name: &str) -> PyResult<(usize, usize, Vec<[f64; 3]>)> {
    let view = array.try_readonly()?;
    let (rows, cols) = match view.shape() {
        [r, c, 3] => (*r, *c),
        _ => {
            return Err(value_error(format!(
                "{name} must be an (R, C, 3) array, got shape {}",
                shape_text(array.shape())
            )));
        }
    };
    let flat = view.as_slice().map_err(value_error)?;
    Ok((rows, cols, flat.as_chunks::<3>().0.to_vec()))
}

/// The surface parameters of `scheme` with the fit and weight combination named as on the
/// command line (`--fit`, `--combine`).
///
/// A scheme with other `ends` than the default is refused: ends are a curve's, and `sides`
/// says what the surface's open sides do instead.
fn surface_params(
    scheme: &Bound<'_, PyScheme>,
    fit: &str,
    combine: &str,
    sides: &str,
) -> PyResult<SurfaceParams> {
    let ends = scheme.get().scheme.params().ends;
    if ends != wlsub_core::Ends::Extrapolate {
        return Err(value_error(format!(
            "ends applies to curves; {sides} (got ends={:?}, leave it at the default)",
            ends.to_string()
        )));
    }
    Ok(SurfaceParams {
        curve: scheme.get().scheme.params().clone(),
        fit: option_text("fit", fit)
            .and_then(str::parse::<SurfaceFit>)
            .map_err(value_error)?,
        combine: option_text("combine", combine)
            .and_then(str::parse::<Combine>)
            .map_err(value_error)?,
    })
}

/// Refines a control net ``levels`` times and returns the finest net, an ``(R', C', 3)`` array.
///
/// ``net`` is an ``(R, C, 3)`` array: ``net[r, c]`` is the point in row ``r``, column ``c``.
/// ``wrap`` closes directions: ``"none"``, ``"u"`` (the rows direction), ``"v"`` or ``"uv"``.
/// ``fit`` is ``"total"`` (the bivariate fit of total degree ``scheme.degree``) or
/// ``"tensor"`` (the tensor product of the curve scheme); ``combine`` is ``"product"``
/// (``w(dx) w(dy)``) or ``"radial"`` (``w(√(dx² + dy²))``) for total-degree fits. Errors as
/// for ``refine``; warns (``RuntimeWarning``) of what the rules warn of (negative weights, a
/// badly conditioned fit), as ``wlsub refine --grid`` does. Runs without the GIL.
#[pyfunction]
#[pyo3(
    signature = (net, scheme, levels = 3, wrap = "none", fit = "total", combine = "product", start_level = 0, max_points = DEFAULT_MAX_POINTS as i64),
    text_signature = "(net, scheme, levels=3, wrap='none', fit='total', combine='product', start_level=0, max_points=50000000)"
)]
#[allow(clippy::too_many_arguments)]
fn refine_net<'py>(
    py: Python<'py>,
    net: &Bound<'py, PyAny>,
    scheme: &Bound<'py, PyScheme>,
    levels: i64,
    wrap: &str,
    fit: &str,
    combine: &str,
    start_level: i64,
    max_points: i64,
) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
    let wrap: Wrap = wrap.parse().map_err(value_error)?;
    let params = surface_params(
        scheme,
        fit,
        combine,
        "a control net's open sides always extrapolate",
    )?;
    let array = float_array(net, "net")?;
    let (rows, cols, points) = grid(&array, "net")?;
    let opts = RefineOptions::default()
        .with_levels(whole("levels", levels)?)
        .with_start_level(whole("start_level", start_level)?)
        .with_max_points(whole("max_points", max_points)?);
    // Ctrl-C ends the call at once; the sweep ends on its own thread.
    let (refined, warnings) = convert::interruptible(
        py,
        move || -> Result<(Net, Vec<String>), SchemeError> {
            params.validate()?;
            let surface = SurfaceScheme::new(params)?;
            let net = Net::new(rows, cols, points, wrap.u, wrap.v)?;
            let refined = core_refine_net(&surface, &net, &opts)?;
            check_finite_refinement(&refined.points, &net.points)?;
            let warnings = wlsub_core::surface::applied_surface_warnings(
                surface.params(),
                opts.start_level,
                opts.levels,
            );
            Ok((refined, warnings))
        },
        || {},
    )?
    .map_err(value_error)?;
    for w in &warnings {
        crate::mesh::warn(py, w)?;
    }
    owned_array(
        py,
        &[refined.rows, refined.cols, 3],
        refined.points.into_flattened(),
    )
}

/// The ``(N, 2)`` or ``(N, 3)`` points of a CSV file.
///
/// One point per line, 2 or 3 numbers separated by commas (fields may be quoted), semicolons or
/// tabs (where ``1,5`` is 1.5) or spaces, ``#`` comments and one optional header line (the
/// format ``wlsub refine`` reads). Raises ``OSError`` if the file cannot be read and
/// ``ValueError`` (with the line number) if it is malformed.
#[pyfunction]
fn read_points<'py>(py: Python<'py>, path: PathBuf) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
    // Read and parsed without the GIL (2M points take a second).
    let (count, dim, values) = py.detach(|| {
        let file = File::open(&path).map_err(|e| os_error("open", &path, &e))?;
        let table = wio::read_points_csv(file).map_err(|e| match e {
            ReadError::Io(io) => os_error("read", &path, &io),
            other => value_error(format!("{}: {other}", path.display())),
        })?;
        let dim = table.dimension;
        let values: Vec<f64> = table
            .points
            .iter()
            .flat_map(|p| p[..dim].iter().copied())
            .collect();
        PyResult::Ok((table.points.len(), dim, values))
    })?;
    owned_array(py, &[count, dim], values)
}

/// The points of a curve or the grid of a surface, padded to 3D.
enum Shape {
    Curve(Vec<[f64; 3]>),
    Surface(SurfaceMesh),
}

fn shape_to_write(array: &Bound<'_, PyArrayDyn<f64>>, wrap: Wrap) -> PyResult<Shape> {
    if array.ndim() == 3 {
        let (rows, cols, points) = grid(array, "points")?;
        if let Some(i) = points.iter().position(|p| p.iter().any(|c| !c.is_finite())) {
            return Err(value_error(format!(
                "point {} of the net is not finite",
                i + 1
            )));
        }
        // Fewer rows or columns make faces that repeat their corners or each other.
        for (n, wrapped, what) in [(rows, wrap.u, "rows"), (cols, wrap.v, "columns")] {
            let least = if wrapped { 3 } else { 2 };
            if n < least {
                let how = if wrapped { "closed" } else { "open" };
                return Err(value_error(format!(
                    "a surface {how} along its {what} needs {least} {what} at least, got {n}"
                )));
            }
        }
        return Ok(Shape::Surface(SurfaceMesh::from_grid(
            rows, cols, points, wrap.u, wrap.v,
        )));
    }
    let view = array.try_readonly()?;
    let (flat, dim) = polygon(&view)?;
    let points: Vec<[f64; 3]> = flat
        .chunks_exact(dim)
        .map(|p| [p[0], p[1], p.get(2).copied().unwrap_or(0.0)])
        .collect();
    if let Some(i) = points.iter().position(|p| p.iter().any(|c| !c.is_finite())) {
        return Err(value_error(format!("point {} is not finite", i + 1)));
    }
    if points.is_empty() {
        return Err(value_error("there are no points to write".to_owned()));
    }
    if wrap != Wrap::default() {
        return Err(value_error(
            "wrap is for surfaces ((R, C, 3) arrays); a curve closes with closed=True".to_owned(),
        ));
    }
    Ok(Shape::Curve(points))
}

/// Writes a curve or a surface as OBJ, atomically (the file appears only when complete).
///
/// An ``(N, 2)`` or ``(N, 3)`` array is a curve: its vertices (``z = 0`` for 2D) and one
/// polyline ``l``, back to the first vertex if ``closed``. An ``(R, C, 3)`` array (as
/// ``refine_net`` returns) is a surface: vertices, unit normals and quads ``f v//vn``, closed
/// along ``wrap`` (``"none"``, ``"u"``, ``"v"``, ``"uv"``), oriented as ``wlsub refine`` writes
/// it (closed surfaces and tubes outward, open sheets up; the vertices stay in grid order,
/// ``points[r, c]`` the ``r·C + c + 1``-th, and the faces wind the other way where that turns
/// it), then turned over once more if ``flip_normals``.
#[pyfunction]
#[pyo3(signature = (path, points, closed = false, wrap = "none", flip_normals = false))]
fn write_obj(
    py: Python<'_>,
    path: PathBuf,
    points: &Bound<'_, PyAny>,
    closed: bool,
    wrap: &str,
    flip_normals: bool,
) -> PyResult<()> {
    let wrap: Wrap = wrap.parse().map_err(value_error)?;
    let array = float_array(points, "points")?;
    let mut shape = shape_to_write(&array, wrap)?;
    if closed && matches!(shape, Shape::Surface(_)) {
        return Err(value_error(
            "closed is for curves; a surface closes with wrap=\"u\", \"v\" or \"uv\"".to_owned(),
        ));
    }
    match &mut shape {
        Shape::Surface(mesh) => {
            wlsub_core::orient::orient(mesh, flip_normals);
        }
        Shape::Curve(_) if flip_normals => {
            return Err(value_error(
                "flip_normals turns surfaces over ((R, C, 3) arrays); a curve has no normals"
                    .to_owned(),
            ));
        }
        Shape::Curve(_) => {}
    }
    py.detach(|| {
        wio::write_atomic(&path, |w| match &shape {
            Shape::Curve(points) => wio::write_curve_obj(w, "curve", points, closed),
            Shape::Surface(mesh) => {
                writeln!(
                    w,
                    "# wlsub refined surface, {}x{} grid",
                    mesh.rows, mesh.cols
                )?;
                wio::write_surface_obj(w, "surface", mesh, 1)
            }
        })
    })
    .map_err(|e| os_error("write", &path, &e))
}

/// Writes ``(N, 2)`` or ``(N, 3)`` points as CSV with full precision (the format
/// ``read_points`` and ``wlsub refine`` read), atomically.
#[pyfunction]
fn write_csv(py: Python<'_>, path: PathBuf, points: &Bound<'_, PyAny>) -> PyResult<()> {
    let array = float_array(points, "points")?;
    let Shape::Curve(points) = shape_to_write(&array, Wrap::default())? else {
        return Err(value_error(format!(
            "points must be an (N, 2) or (N, 3) array, got shape {}",
            shape_text(array.shape())
        )));
    };
    let dim = array.shape()[1];
    py.detach(|| wio::write_atomic(&path, |w| wio::write_points_csv(w, &points, dim)))
        .map_err(|e| os_error("write", &path, &e))
}

/// Weighted least squares (WLS) subdivision of curves and surfaces.
///
/// ``Scheme`` makes a scheme from the command line's options; ``refine`` and ``refine_net``
/// refine numpy arrays, ``refine_mesh`` polygon meshes of any topology; ``analyze_mesh`` and
/// ``mesh_mask`` study a mesh scheme around an ``N``-gon; ``read_points``, ``read_obj_mesh``,
/// ``write_csv``, ``write_obj`` and ``write_obj_mesh`` read and write the command line's files.
#[pymodule]
fn wlsub(m: &Bound<'_, PyModule>) -> PyResult<()> {
    // numpy's C API is loaded now, at import: loaded by the first array a call returns, it
    // failed (and the numpy crate panicked) when a Ctrl-C was pending then.
    numpy::PyArray1::<f64>::zeros(m.py(), 0, false);
    m.add_class::<PyScheme>()?;
    m.add_function(wrap_pyfunction!(refine, m)?)?;
    m.add_function(wrap_pyfunction!(refine_net, m)?)?;
    m.add_function(wrap_pyfunction!(read_points, m)?)?;
    m.add_function(wrap_pyfunction!(write_obj, m)?)?;
    m.add_function(wrap_pyfunction!(write_csv, m)?)?;
    m.add_function(wrap_pyfunction!(mesh::refine_mesh, m)?)?;
    m.add_function(wrap_pyfunction!(mesh::read_obj_mesh, m)?)?;
    m.add_function(wrap_pyfunction!(mesh::write_obj_mesh, m)?)?;
    m.add_function(wrap_pyfunction!(mesh::analyze_mesh, m)?)?;
    m.add_function(wrap_pyfunction!(mesh::mesh_mask, m)?)?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    m.add("DEFAULT_MAX_POINTS", DEFAULT_MAX_POINTS)?;
    Ok(())
}
