//! Polygon meshes of any topology: `refine_mesh`, `read_obj_mesh`, `write_obj_mesh`,
//! `analyze_mesh` and `mesh_mask`, the mesh commands of the command line.
//!
//! A mesh is an `(N, 3)` float array of vertices and its faces: a sequence of index sequences,
//! an `(F, K)` integer array, or a flat corner array with `face_starts`. Meshes come back flat:
//! `(vertices, corners, starts)`, face `f` being `corners[starts[f]:starts[f + 1]]` (the
//! core's lists, `uint32`).

use std::ffi::CString;
use std::fs::File;
use std::path::PathBuf;

use numpy::{
    IntoPyArray, PyArray1, PyArrayDescrMethods, PyArrayDyn, PyArrayMethods, PyUntypedArray,
    PyUntypedArrayMethods,
};
use pyo3::exceptions::{PyOverflowError, PyRuntimeWarning, PyTypeError};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyString};
use wlsub_core::io as wio;
use wlsub_core::mesh::analysis::{analyze_ngon, default_analysis_level, ngon_mask};
use wlsub_core::mesh::obj::{MeshReadError, orient_mesh, read_obj, write_mesh_obj};
use wlsub_core::mesh::refine::check_finite_refinement;
use wlsub_core::mesh::{MAX_CORNERS, MeshScheme, PolyMesh, refine_mesh as core_refine_mesh};
use wlsub_core::{DEFAULT_MAX_POINTS, RefineOptions, SchemeError};

use crate::convert::{
    float_array, json_to_py, os_error, owned_array, shape_text, value_error, whole,
};
use crate::scheme::PyScheme;
use crate::surface_params;

/// A mesh as the core's flat lists: vertices, face starts and corners.
type FlatMesh = (Vec<[f64; 3]>, Vec<u32>, Vec<u32>);

/// A refined mesh for Python: `(vertices, corners, starts)`.
type PyMesh<'py> = (
    Bound<'py, PyArrayDyn<f64>>,
    Bound<'py, PyArray1<u32>>,
    Bound<'py, PyArray1<u32>>,
);

/// The `(N, 3)` vertices of a mesh.
fn vertex_list(vertices: &Bound<'_, PyAny>) -> PyResult<Vec<[f64; 3]>> {
    let array = float_array(vertices, "vertices")?;
    let view = array.try_readonly()?;
    if !matches!(view.shape(), [_, 3]) {
        return Err(value_error(format!(
            "vertices must be an (N, 3) array, got shape {}",
            shape_text(array.shape())
        )));
    }
    Ok(view
        .as_slice()
        .map_err(value_error)?
        .as_chunks::<3>()
        .0
        .to_vec())
}

/// The entries of an integer numpy array (any integer dtype), row-major, as `i64` (`uint64`
/// entries beyond `i64::MAX` saturate: they are out of range either way).
fn int_entries(array: &Bound<'_, PyUntypedArray>, name: &str) -> PyResult<Vec<i64>> {
    let dtype = array.dtype();
    let np = array.py().import("numpy")?;
    match (dtype.kind(), dtype.itemsize()) {
        (b'u', 8) => {
            let a = np.call_method1("ascontiguousarray", (array,))?;
            let a = a.cast_into::<PyArrayDyn<u64>>()?;
            let view = a.try_readonly()?;
            Ok(view
                .as_slice()
                .map_err(value_error)?
                .iter()
                .map(|&v| i64::try_from(v).unwrap_or(i64::MAX))
                .collect())
        }
        (b'i' | b'u', _) => {
            let a = np.call_method1("ascontiguousarray", (array, np.getattr("int64")?))?;
            let a = a.cast_into::<PyArrayDyn<i64>>()?;
            let view = a.try_readonly()?;
            Ok(view.as_slice().map_err(value_error)?.to_vec())
        }
        _ => Err(PyTypeError::new_err(format!(
            "{name} must hold integer {}, got dtype {}",
            if name == "face_starts" {
                "corner offsets"
            } else {
                "vertex indices"
            },
            dtype.str()?
        ))),
    }
}

/// Vertex index `v` of face `f` (0-based) of a mesh of `n` vertices; messages count from 1,
/// as the core's do, and give the index as passed too.
fn vertex_index(v: i64, f: usize, n: usize) -> PyResult<u32> {
    if v < 0 {
        return Err(value_error(format!(
            "face {} (index {f}) uses the negative vertex index {v}",
            f + 1
        )));
    }
    match u32::try_from(v) {
        Ok(i) if (i as usize) < n => Ok(i),
        _ => Err(value_error(format!(
            "face {} (index {f}) uses vertex {} (index {v}), but the mesh has {n} vertices \
             (indices 0 to {})",
            f + 1,
            v as u64 + 1,
            n.saturating_sub(1)
        ))),
    }
}

/// Appends one face's indices to `corners` and its end to `starts`.
fn push_face(
    corners: &mut Vec<u32>,
    starts: &mut Vec<u32>,
    face: &[i64],
    f: usize,
    n: usize,
) -> PyResult<()> {
    if corners.len() + face.len() > MAX_CORNERS {
        return Err(value_error(format!(
            "the mesh has more than {MAX_CORNERS} face corners, the most supported"
        )));
    }
    for &v in face {
        corners.push(vertex_index(v, f, n)?);
    }
    starts.push(corners.len() as u32);
    Ok(())
}

/// The faces of a mesh of `n` vertices as the core's `(starts, corners)` (module docs).
fn face_lists(
    faces: &Bound<'_, PyAny>,
    face_starts: Option<&Bound<'_, PyAny>>,
    n: usize,
) -> PyResult<(Vec<u32>, Vec<u32>)> {
    const WHAT: &str = "faces must be a sequence of faces (each a sequence of vertex indices), \
                        an (F, K) integer array, or a flat corner array with face_starts";
    if let Some(starts) = face_starts {
        return flat_faces(faces, starts, n);
    }
    let mut corners = Vec::new();
    let mut starts = vec![0u32];
    if let Ok(array) = faces.cast::<PyUntypedArray>() {
        let [count, k] = array.shape() else {
            return Err(value_error(format!(
                "faces as an array must be (F, K), F faces of K corners (a flat corner array \
                 needs face_starts), got shape {}",
                shape_text(array.shape())
            )));
        };
        let (count, k) = (*count, *k);
        let values = int_entries(array, "faces")?;
        corners.reserve(values.len());
        starts.reserve(count);
        for f in 0..count {
            push_face(&mut corners, &mut starts, &values[f * k..(f + 1) * k], f, n)?;
        }
        return Ok((starts, corners));
    }
    if faces.is_instance_of::<PyString>() {
        return Err(PyTypeError::new_err(format!("{WHAT}, got str")));
    }
    let items = faces
        .try_iter()
        .map_err(|_| PyTypeError::new_err(format!("{WHAT}, got {}", type_name(faces))))?;
    for (f, item) in items.enumerate() {
        let item = item?;
        let face: Vec<i64> = match item.cast::<PyUntypedArray>() {
            Ok(array) if array.ndim() == 1 => int_entries(array, "faces")?,
            _ if item.is_instance_of::<PyString>() => {
                return Err(face_type_error(f, &item));
            }
            _ => item.extract::<Vec<i64>>().map_err(|e| {
                if e.is_instance_of::<PyOverflowError>(item.py()) {
                    value_error(format!(
                        "face {} uses a vertex index too large for the mesh",
                        f + 1
                    ))
                } else {
                    face_type_error(f, &item)
                }
            })?,
        };
        push_face(&mut corners, &mut starts, &face, f, n)?;
    }
    Ok((starts, corners))
}

/// Faces given flat: corner indices and the start of each face (and the total at the end).
fn flat_faces(
    faces: &Bound<'_, PyAny>,
    starts: &Bound<'_, PyAny>,
    n: usize,
) -> PyResult<(Vec<u32>, Vec<u32>)> {
    let corners = one_dimensional(faces, "faces (with face_starts)")?;
    let starts = one_dimensional(starts, "face_starts")?;
    let corners = corners
        .iter()
        .enumerate()
        .map(|(k, &v)| {
            if v < 0 {
                return Err(value_error(format!(
                    "corner {} of faces has the negative vertex index {v}",
                    k + 1
                )));
            }
            u32::try_from(v)
                .ok()
                .filter(|&i| (i as usize) < n)
                .ok_or_else(|| {
                    value_error(format!(
                        "corner {} of faces uses vertex {}, but the mesh has {n} vertices",
                        k + 1,
                        v as u64 + 1
                    ))
                })
        })
        .collect::<PyResult<Vec<u32>>>()?;
    let last = corners.len();
    let starts = starts
        .iter()
        .map(|&s| {
            u32::try_from(s)
                .ok()
                .filter(|&s| s as usize <= last)
                .ok_or_else(|| {
                    value_error(format!(
                        "face_starts holds {s}, outside the {last} corners of faces"
                    ))
                })
        })
        .collect::<PyResult<Vec<u32>>>()?;
    Ok((starts, corners))
}

/// A 1-D integer array (or anything numpy makes one of).
fn one_dimensional(obj: &Bound<'_, PyAny>, name: &str) -> PyResult<Vec<i64>> {
    let np = obj.py().import("numpy")?;
    let array = np.call_method1("asarray", (obj,)).map_err(|e| {
        PyTypeError::new_err(format!(
            "{name} must be an array of integers ({})",
            e.value(obj.py())
        ))
    })?;
    let array = array.cast_into::<PyUntypedArray>()?;
    if array.ndim() != 1 {
        return Err(value_error(format!(
            "{name} must be a 1-D array, got shape {}",
            shape_text(array.shape())
        )));
    }
    int_entries(&array, name)
}

fn type_name(obj: &Bound<'_, PyAny>) -> String {
    obj.get_type()
        .name()
        .map(|n| n.to_string())
        .unwrap_or_else(|_| "an unknown type".to_owned())
}

fn face_type_error(f: usize, item: &Bound<'_, PyAny>) -> PyErr {
    // A sequence whose entries are not integers is named by the first such entry's type.
    let entry = item
        .try_iter()
        .ok()
        .and_then(|mut it| it.find_map(|e| e.ok().filter(|e| e.extract::<i64>().is_err())));
    let got = match entry {
        Some(e) if !item.is_instance_of::<PyString>() => {
            format!("a {} holding {}", type_name(item), type_name(&e))
        }
        _ => type_name(item),
    };
    PyTypeError::new_err(format!(
        "face {} must be a sequence of integer vertex indices, got {got}",
        f + 1
    ))
}

/// The vertices and faces of a mesh from Python, unvalidated (the core validates them).
fn flat_mesh(
    vertices: &Bound<'_, PyAny>,
    faces: &Bound<'_, PyAny>,
    face_starts: Option<&Bound<'_, PyAny>>,
) -> PyResult<FlatMesh> {
    let vertices = vertex_list(vertices)?;
    let (starts, corners) = face_lists(faces, face_starts, vertices.len())?;
    Ok((vertices, starts, corners))
}

/// A mesh as `(vertices, corners, starts)` arrays, which take over its buffers.
fn mesh_out(py: Python<'_>, mesh: PolyMesh) -> PyResult<PyMesh<'_>> {
    let (vertices, starts, corners) = mesh.into_parts();
    let count = vertices.len();
    let vertices = owned_array(py, &[count, 3], vertices.into_flattened())?;
    Ok((vertices, corners.into_pyarray(py), starts.into_pyarray(py)))
}

/// Issues `message` as a `RuntimeWarning` (what the command line prints as `warning: …`).
pub(crate) fn warn(py: Python<'_>, message: &str) -> PyResult<()> {
    let text = CString::new(message.replace('\0', " ")).map_err(value_error)?;
    PyErr::warn(py, &py.get_type::<PyRuntimeWarning>(), &text, 1)
}

/// The mesh scheme of `scheme` with a surface fit (`b = 2`; robust modes allowed).
fn mesh_scheme(scheme: &Bound<'_, PyScheme>, fit: &str, combine: &str) -> PyResult<MeshScheme> {
    let sides = "a mesh's boundaries fit the points there are";
    MeshScheme::new(surface_params(scheme, fit, combine, sides)?).map_err(value_error)
}

/// Refines a polygon mesh ``levels`` times; returns ``(vertices, corners, starts)``.
///
/// ``vertices`` is an ``(N, 3)`` array; ``faces`` a sequence of faces, each a sequence of
/// vertex indices from 0 (any sizes from 3, counter-clockwise seen from the side the surface
/// faces), or an ``(F, K)`` integer array of equal faces, or, with ``face_starts``, the flat
/// corner array as returned. The result is flat: ``vertices`` ``(M, 3)`` float64, ``corners``
/// and ``starts`` uint32, face ``f`` being ``corners[starts[f]:starts[f + 1]]``
/// (``np.split(corners, starts[1:-1])`` lists them). Each step is the dual split with
/// ``b = 2`` (``scheme.arity`` must be 2), as ``wlsub refine cage.obj``: one new vertex per
/// face corner (vertex ``c`` of a step's mesh is corner ``c`` of the mesh before), placed by
/// the scheme's fit over a chart of its neighbourhood (``fit`` and ``combine`` as for
/// ``refine_net``; ``scheme.robust`` refits the first ``robust_levels`` steps). The faces keep
/// the input's winding, made consistent (``write_obj_mesh`` turns the mesh outward). Raises ``ValueError`` for meshes that are not oriented
/// 2-manifolds (edges of more than two faces, vertices of two fans, repeated or missing
/// vertices, isolated vertices, indices out of range), non-finite data and more than
/// ``max_points`` output vertices; messages count faces and vertices from 1. Warns
/// (``RuntimeWarning``) where the command line warns. Runs without the GIL.
#[pyfunction]
#[pyo3(
    signature = (vertices, faces, scheme, levels = 3, fit = "total", combine = "product", start_level = 0, max_points = DEFAULT_MAX_POINTS as i64, face_starts = None),
    text_signature = "(vertices, faces, scheme, levels=3, fit='total', combine='product', start_level=0, max_points=50000000, face_starts=None)"
)]
#[allow(clippy::too_many_arguments)]
pub fn refine_mesh<'py>(
    py: Python<'py>,
    vertices: &Bound<'py, PyAny>,
    faces: &Bound<'py, PyAny>,
    scheme: &Bound<'py, PyScheme>,
    levels: i64,
    fit: &str,
    combine: &str,
    start_level: i64,
    max_points: i64,
    face_starts: Option<&Bound<'py, PyAny>>,
) -> PyResult<PyMesh<'py>> {
    // Shared with the work's thread, so that an interrupt winds up this refinement.
    let scheme = std::sync::Arc::new(mesh_scheme(scheme, fit, combine)?);
    let work = scheme.clone();
    let (vertices, starts, corners) = flat_mesh(vertices, faces, face_starts)?;
    let opts = RefineOptions::default()
        .with_levels(whole("levels", levels)?)
        .with_start_level(whole("start_level", start_level)?)
        .with_max_points(whole("max_points", max_points)?);
    let (fine, reduced, robust) = crate::convert::interruptible(
        py,
        move || -> Result<_, SchemeError> {
            let mesh = PolyMesh::from_flat(vertices, starts, corners)?;
            let fine = core_refine_mesh(&work, &mesh, &opts)?;
            check_finite_refinement(&fine)?;
            let (windows, fallbacks) = work.robust_stats().take();
            let (normals, undefined) = wlsub_core::mesh::obj::vertex_normals_counted(&fine);
            let warnings: Vec<String> = [
                work.reduced_warning(),
                work.whole_cage_warning(&mesh),
                wlsub_core::mesh::obj::folded_warning(&fine, &normals),
                wlsub_core::mesh::obj::size_warning(&mesh, &fine, work.params()),
                wlsub_core::mesh::obj::undefined_normals_warning(&fine, undefined),
            ]
            .into_iter()
            .flatten()
            .chain(work.rule_warnings(opts.start_level, opts.levels))
            .collect();
            Ok((
                fine,
                warnings,
                wlsub_core::robust::fallback_warning(windows, fallbacks),
            ))
        },
        || scheme.robust_stats().cancel(),
    )?
    .map_err(value_error)?;
    for w in &reduced {
        warn(py, w)?;
    }
    if let Some(w) = robust {
        warn(py, &w)?;
    }
    mesh_out(py, fine)
}

/// Reads an OBJ polygon mesh; returns ``(vertices, corners, starts)`` as ``refine_mesh``.
///
/// Faces of any size; points, polylines, materials and texture coordinates are ignored, and so
/// are the vertices only points and polylines use (an exported surface's control net); the
/// objects of one file are joined where their vertices coincide; the vertices are the file's
/// ``v`` lines in order (of vertices joined across objects, the first a face uses), so
/// per-vertex data kept beside a file of faces alone stays matched. Devices (``/dev/zero``) are
/// refused before anything is read. The mesh is checked as
/// ``refine_mesh`` checks it. Raises ``OSError`` if the file cannot be read and ``ValueError``
/// if it is not a mesh wlsub can refine. Runs without the GIL.
#[pyfunction]
pub fn read_obj_mesh(py: Python<'_>, path: PathBuf) -> PyResult<PyMesh<'_>> {
    if path.is_dir() {
        return Err(pyo3::exceptions::PyIsADirectoryError::new_err(format!(
            "cannot read {}: it is a folder, not an OBJ file",
            path.display()
        )));
    }
    let mesh = py
        .detach(|| {
            let file = File::open(&path).map_err(|e| (true, MeshReadError::Io(e)))?;
            wlsub_core::mesh::obj::check_readable_file(&file).map_err(|e| (false, e))?;
            read_obj(std::io::BufReader::new(file)).map_err(|e| (false, e))
        })
        .map_err(|(open, e)| match e {
            MeshReadError::Io(io) => os_error(if open { "open" } else { "read" }, &path, &io),
            other => value_error(format!("{}: {other}", path.display())),
        })?;
    mesh_out(py, mesh)
}

/// Writes a polygon mesh as OBJ, atomically, facing out (as ``wlsub refine cage.obj``).
///
/// ``vertices`` and ``faces`` (and ``face_starts``) as for ``refine_mesh``. The faces are
/// turned where the mesh faces inward (closed meshes, open boxes and bowls: outward; flat
/// sheets: up), then once more if ``flip_normals``; the file holds ``v`` lines, unit vertex
/// normals ``vn`` and faces ``f v//vn``. Raises ``ValueError`` for meshes ``refine_mesh``
/// refuses and ``OSError`` if the file cannot be written.
#[pyfunction]
#[pyo3(signature = (path, vertices, faces, face_starts = None, flip_normals = false))]
pub fn write_obj_mesh(
    py: Python<'_>,
    path: PathBuf,
    vertices: &Bound<'_, PyAny>,
    faces: &Bound<'_, PyAny>,
    face_starts: Option<&Bound<'_, PyAny>>,
    flip_normals: bool,
) -> PyResult<()> {
    let (vertices, starts, corners) = flat_mesh(vertices, faces, face_starts)?;
    let mut mesh = py
        .detach(|| PolyMesh::from_flat(vertices, starts, corners))
        .map_err(value_error)?;
    py.detach(|| {
        orient_mesh(&mut mesh, flip_normals);
        wio::write_atomic(&path, |w| {
            writeln!(
                w,
                "# wlsub mesh, {} vertices, {} faces",
                mesh.vertices().len(),
                mesh.face_count()
            )?;
            write_mesh_obj(w, "mesh", &mesh)
        })
    })
    .map_err(|e| os_error("write", &path, &e))
}

/// The level an analysis is made at: the given one, else the stationary limit of a
/// non-stationary scheme (a level where `cos(d/2^k)` is 1), else 0 (as the command line).
fn analysis_level(scheme: &MeshScheme, level: Option<i64>) -> PyResult<u32> {
    Ok(match level {
        Some(k) => whole("level", k)?,
        None => default_analysis_level(scheme),
    })
}

/// ``analyze_mesh(face_sides, scheme, ...)`` -> dict with the keys of
/// ``wlsub analyze --mesh --face-sides N --json``.
///
/// The local subdivision matrix around an ``N``-gon (``face_sides``, 3 to 64) whose vertices
/// have valence 4 (as after one step): ``matrix_size``, its leading 12 eigenvalues by
/// descending modulus (``eigenvalues`` real parts, ``eigenvalues_imag``, ``moduli``),
/// ``c1_candidate`` (Reif's necessary conditions for C¹: ``λ₀ = 1`` simple, ``λ₁ = λ₂`` real,
/// ``|λ₃| < λ₁``), ``scheme``, ``face_sides``, ``level``; and ``matrix``, the matrix itself.
/// Non-stationary schemes are analysed at their stationary limit unless ``level`` is given.
/// Runs without the GIL.
#[pyfunction]
#[pyo3(signature = (face_sides, scheme, fit = "total", combine = "product", level = None))]
pub fn analyze_mesh<'py>(
    py: Python<'py>,
    face_sides: i64,
    scheme: &Bound<'py, PyScheme>,
    fit: &str,
    combine: &str,
    level: Option<i64>,
) -> PyResult<Bound<'py, PyDict>> {
    let scheme = std::sync::Arc::new(mesh_scheme(scheme, fit, combine)?);
    let n: usize = whole("face_sides", face_sides)?;
    let level = analysis_level(&scheme, level)?;
    // Ctrl-C ends the call at once (an analysis takes up to tens of seconds).
    let work = scheme.clone();
    let a = crate::convert::interruptible(py, move || analyze_ngon(&work, n, level), || {})?
        .map_err(value_error)?;
    let dict = json_to_py(py, &a.to_json(&scheme, level))?.cast_into::<PyDict>()?;
    if let Some(note) = wlsub_core::robust::linear_note(scheme.params().curve.robust) {
        dict.set_item("note", note)?;
    }
    // nalgebra stores columns first: the transpose of the row-major buffer.
    let size = a.matrix.nrows();
    let rows = a.matrix.transpose().as_slice().to_vec();
    dict.set_item("matrix", owned_array(py, &[size, size], rows)?)?;
    Ok(dict)
}

/// ``mesh_mask(face_sides, scheme, ...)`` -> dict with the keys of
/// ``wlsub mask --mesh --face-sides N --json``.
///
/// The stencils of the new vertices of an ``N``-gon whose vertices have valence 4:
/// ``vertices`` lists the old vertices read, as ``[s, a, b]`` (the vertex at
/// ``(a + 1/2, b + 1/2)`` of quarter plane ``s``; the ``N``-gon's corners are ``[s, 0, 0]``),
/// and ``stencils`` one ``{"corner": s, "weights": [...]}`` per corner, ``weights[l]``
/// multiplying ``vertices[l]``; also ``scheme``, ``face_sides``, ``level``, ``vertex_order``.
#[pyfunction]
#[pyo3(signature = (face_sides, scheme, fit = "total", combine = "product", level = 0))]
pub fn mesh_mask<'py>(
    py: Python<'py>,
    face_sides: i64,
    scheme: &Bound<'py, PyScheme>,
    fit: &str,
    combine: &str,
    level: i64,
) -> PyResult<Bound<'py, PyDict>> {
    let scheme = std::sync::Arc::new(mesh_scheme(scheme, fit, combine)?);
    let n: usize = whole("face_sides", face_sides)?;
    let level: u32 = whole("level", level)?;
    let work = scheme.clone();
    let json = crate::convert::interruptible(
        py,
        move || -> Result<_, SchemeError> { Ok(ngon_mask(&work, n, level)?.to_json(&work, level)) },
        || {},
    )?
    .map_err(value_error)?;
    let dict = json_to_py(py, &json)?.cast_into::<PyDict>()?;
    if let Some(note) = wlsub_core::robust::linear_note(scheme.params().curve.robust) {
        dict.set_item("note", note)?;
    }
    Ok(dict)
}
