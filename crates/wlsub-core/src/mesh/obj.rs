//! OBJ polygon meshes: read with `tobj` (faces of any size, every object of the file in one
//! mesh), written with unit vertex normals and faces wound counter-clockwise seen from outside.
//!
//! Coordinates are read in `f64` (`tobj` with `use_f64`), so a file's numbers keep their digits.

use std::io::{self, Read, Write};

use thiserror::Error;

use super::{Names, PolyMesh};
use crate::error::SchemeError;
use crate::output::{write_lines, write_vectors};
use crate::vec3::{cross, dot, sub};

/// The largest OBJ file read, in bytes.
pub const MAX_OBJ_BYTES: u64 = 1 << 30;

/// Why an OBJ mesh could not be read.
#[derive(Debug, Error)]
pub enum MeshReadError {
    /// The underlying reader failed.
    #[error("cannot read: {0}")]
    Io(io::Error),
    /// The file is not an OBJ polygon mesh.
    #[error("{0}")]
    Obj(String),
    /// The polygons do not make a mesh wlsub can refine.
    #[error("{0}")]
    Mesh(SchemeError),
}

/// The number of `v` (vertex position) lines of an OBJ text.
fn vertex_lines(text: &[u8]) -> usize {
    text.split(|&b| b == b'\n')
        .filter(|line| {
            let line = line.trim_ascii_start();
            line.first() == Some(&b'v') && line.get(1).is_some_and(u8::is_ascii_whitespace)
        })
        .count()
}

/// Whether some line has a `#` after a statement.
fn has_trailing_comment(text: &[u8]) -> bool {
    text.split(|&b| b == b'\n').any(|line| {
        let line = line.trim_ascii_start();
        !line.starts_with(b"#") && line.contains(&b'#')
    })
}

/// `text` with every carriage return that no line feed follows turned into a line feed (the
/// line ends of CR-only files; `\r\n` stays as it is).
fn lone_carriage_returns_as_newlines(text: &[u8]) -> Vec<u8> {
    text.iter()
        .enumerate()
        .map(|(i, &b)| {
            if b == b'\r' && text.get(i + 1) != Some(&b'\n') {
                b'\n'
            } else {
                b
            }
        })
        .collect()
}

/// `text` with each statement continued over several lines by a `\` at their ends (as the
/// OBJ format allows for long faces) on its first line, and the lines it took after it left
/// empty, so that every line keeps its number; `None` if no line is continued.
fn joined_continuations(text: &[u8]) -> Option<Vec<u8>> {
    let continued = |line: &[u8]| line.trim_ascii_end().ends_with(b"\\");
    if !text.split(|&b| b == b'\n').any(continued) {
        return None;
    }
    let mut out = Vec::with_capacity(text.len());
    let mut owed = 0;
    let lines: Vec<&[u8]> = text.split(|&b| b == b'\n').collect();
    for (i, line) in lines.iter().enumerate() {
        if continued(line) {
            let body = line.trim_ascii_end();
            out.extend_from_slice(&body[..body.len() - 1]);
            out.push(b' ');
            owed += 1;
            continue;
        }
        out.extend_from_slice(line);
        out.extend(std::iter::repeat_n(b'\n', owed));
        owed = 0;
        if i + 1 < lines.len() {
            out.push(b'\n');
        }
    }
    Some(out)
}

/// `text` with each `fo` statement (the OBJ format's old name of `f`) written as `f`, line for
/// line, or `None` if it has none.
fn old_face_keywords(text: &[u8]) -> Option<Vec<u8>> {
    rewrite_lines(text, |line| {
        let lead = line.len() - line.trim_ascii_start().len();
        line[lead..].starts_with(b"fo ").then(|| {
            let mut out = line[..lead].to_vec();
            out.extend_from_slice(b"f ");
            out.extend_from_slice(&line[lead + 3..]);
            out
        })
    })
}

/// `text` with every line cut at its first `#` (whole comment lines become empty).
fn without_trailing_comments(text: &[u8]) -> Vec<u8> {
    let mut out = Vec::with_capacity(text.len());
    for (i, line) in text.split(|&b| b == b'\n').enumerate() {
        if i > 0 {
            out.push(b'\n');
        }
        let end = line.iter().position(|&b| b == b'#').unwrap_or(line.len());
        out.extend_from_slice(&line[..end]);
    }
    out
}

/// `text` with each vertex's position alone, line for line (the lines keep their numbers), or
/// `None` if every vertex is a position alone: a vertex's fourth number (`w`, the weight of
/// rational curves and surfaces, which `tobj` would divide the position by) and its colour
/// (three more numbers, which `tobj` refuses unless every vertex has one) are dropped, as mesh
/// tools read polygon vertices.
fn positions_only(text: &[u8]) -> Option<Vec<u8>> {
    let plain = |line: &[u8]| -> Option<Vec<u8>> {
        let line = std::str::from_utf8(line).ok()?;
        let mut words = line.split_whitespace();
        match words.next()? {
            "v" => {
                let numbers: Vec<&str> = words.collect();
                let extra = numbers.get(3..)?;
                let all_numbers = extra.iter().all(|w| w.parse::<f64>().is_ok());
                (all_numbers && (extra.len() == 1 || extra.len() == 3))
                    .then(|| format!("v {}", numbers[..3].join(" ")).into_bytes())
            }
            _ => None,
        }
    };
    rewrite_lines(text, plain)
}

/// `text` with each line that `new` gives a replacement for replaced by it, line for line (the
/// lines keep their numbers), or `None` if `new` replaces none.
fn rewrite_lines(text: &[u8], new: impl Fn(&[u8]) -> Option<Vec<u8>>) -> Option<Vec<u8>> {
    if !text.split(|&b| b == b'\n').any(|line| new(line).is_some()) {
        return None;
    }
    let mut out = Vec::with_capacity(text.len());
    for (i, line) in text.split(|&b| b == b'\n').enumerate() {
        if i > 0 {
            out.push(b'\n');
        }
        match new(line) {
            Some(replaced) => out.extend_from_slice(&replaced),
            None => out.extend_from_slice(line),
        }
    }
    Some(out)
}

/// Whether a line is a polyline (`l`) or points (`p`), which `tobj` would read as a face when
/// it lists three vertices or more.
fn is_polyline(line: &[u8]) -> bool {
    let line = line.trim_ascii_start();
    matches!(line.first(), Some(b'l' | b'p')) && line.get(1).is_none_or(|b| b.is_ascii_whitespace())
}

/// `text` with its polylines and points blanked (the lines keep their numbers), or `None` if
/// it has none: a mesh is its faces, and a polyline is no face.
fn without_polylines(text: &[u8]) -> Option<Vec<u8>> {
    rewrite_lines(text, |line| is_polyline(line).then(Vec::new))
}

/// The file vertices (from 0) that the polylines and points of `text` name: vertices the mesh
/// leaves out (an exported control net's), which are not isolated though no face uses them.
fn polyline_vertices(text: &[u8]) -> Vec<i64> {
    let mut count = 0i64;
    let mut named = Vec::new();
    for line in text.split(|&b| b == b'\n') {
        let Ok(line) = std::str::from_utf8(line) else {
            continue;
        };
        let mut words = line.split_whitespace();
        match words.next() {
            Some("v") => count += 1,
            Some("l" | "p") => {
                named.extend(
                    words
                        .filter_map(|w| corner_number(w, count))
                        .map(|(k, _)| k),
                );
            }
            _ => {}
        }
    }
    named
}

/// The first fault that `tobj` passes over or reports without its line, with its line (from
/// 1): a face of fewer than three vertices, a
/// texture coordinate or normal number with no `vt` or `vn` line before it. One pass over the
/// bytes, holding nothing.
fn unread_fault(text: &[u8]) -> Option<(usize, String)> {
    let (mut texture_coordinates, mut normals) = (0u64, 0u64);
    for (i, line) in text.split(|&b| b == b'\n').enumerate() {
        let Ok(line) = std::str::from_utf8(line) else {
            continue;
        };
        let mut words = line.split_whitespace();
        match words.next() {
            Some("vt") => texture_coordinates += 1,
            Some("vn") => normals += 1,
            Some("v") => {
                let numbers: Vec<&str> = words.collect();
                if numbers.len() == 3
                    && numbers.iter().any(|w| w.contains(','))
                    && numbers
                        .iter()
                        .all(|w| w.replace(',', ".").parse::<f64>().is_ok())
                {
                    return Some((
                        i + 1,
                        "the vertex is written with decimal commas; OBJ numbers use a point \
                         (1.5, not 1,5)"
                            .to_owned(),
                    ));
                }
                if !matches!(numbers.len(), 3 | 4 | 6) && numbers.len() >= 3 {
                    return Some((
                        i + 1,
                        format!(
                            "a vertex has {} numbers; OBJ takes x y z, x y z w or x y z r g b",
                            numbers.len()
                        ),
                    ));
                }
            }
            Some("f") => {
                let mut corners = 0;
                for w in words {
                    if w.contains(',') {
                        return Some((
                            i + 1,
                            format!(
                                "'{w}' is not a vertex number: the vertices of a face are \
                                 separated by spaces (f 1 2 3), not commas"
                            ),
                        ));
                    }
                    corners += 1;
                    let texture = w.split('/').nth(1).filter(|t| !t.is_empty());
                    if let Some(Ok(t)) = texture.map(str::parse::<i64>)
                        && (t == 0 || t.unsigned_abs() > texture_coordinates)
                    {
                        return Some((
                            i + 1,
                            format!(
                                "the face names texture coordinate {t}, but {}",
                                come_before(texture_coordinates)
                            ),
                        ));
                    }
                    let normal = w.split('/').nth(2).filter(|n| !n.is_empty());
                    if let Some(Ok(n)) = normal.map(str::parse::<i64>)
                        && (n == 0 || n.unsigned_abs() > normals)
                    {
                        return Some((
                            i + 1,
                            format!("the face names normal {n}, but {}", come_before(normals)),
                        ));
                    }
                }
                if corners < 3 {
                    return Some((
                        i + 1,
                        format!("a face needs at least three vertices, this one has {corners}"),
                    ));
                }
            }
            _ => {}
        }
    }
    None
}

/// "none come before it", "only 1 comes before it", "only 3 come before it".
fn come_before(count: u64) -> String {
    match count {
        0 => "none come before it".to_owned(),
        1 => "only 1 comes before it".to_owned(),
        n => format!("only {n} come before it"),
    }
}

/// Where an OBJ text writes its vertices and faces, read off its lines for messages (the mesh
/// itself is what `tobj` reads): `tobj` numbers vertices in the order the faces first use
/// them, so a message in its numbers would send the user to the wrong vertex.
#[derive(Debug, Default)]
struct FileLines {
    /// The line (from 1) of each `v` line.
    vertex_lines: Vec<usize>,
    /// The line of each face the reader keeps (an `f` line of three or more vertices).
    face_lines: Vec<usize>,
    /// Where each face's vertices start in `face_vertices`, and the end.
    face_starts: Vec<usize>,
    /// The file vertices the faces name (from 0; negative numbers resolved, out of range kept).
    face_vertices: Vec<i64>,
    /// The first line that does not parse as a vertex or a face, and why.
    bad_line: Option<(usize, &'static str)>,
    /// The first face that counts back (a negative number) past the first vertex: its line,
    /// the number as written and the vertices before the line.
    before_first: Option<(usize, i64, i64)>,
}

impl FileLines {
    fn scan(text: &[u8]) -> Self {
        let mut lines = FileLines {
            face_starts: vec![0],
            ..FileLines::default()
        };
        for (i, line) in text.split(|&b| b == b'\n').enumerate() {
            let Ok(line) = std::str::from_utf8(line) else {
                continue;
            };
            let mut words = line.split_whitespace();
            match words.next() {
                Some("v") => {
                    if words.take(3).filter(|w| w.parse::<f64>().is_ok()).count() != 3 {
                        lines
                            .bad_line
                            .get_or_insert((i + 1, "a vertex needs three numbers"));
                    }
                    lines.vertex_lines.push(i + 1);
                }
                Some("f") => {
                    let count = lines.vertex_lines.len() as i64;
                    let start = lines.face_vertices.len();
                    for w in words {
                        match corner_number(w, count) {
                            Some((k, written)) => {
                                if k < 0 {
                                    lines.before_first.get_or_insert((i + 1, written, count));
                                }
                                lines.face_vertices.push(k);
                            }
                            None => {
                                let first = w.split('/').next().unwrap_or("");
                                let digits = first.strip_prefix('-').unwrap_or(first);
                                // Digits alone that are no corner: past what any file holds.
                                let huge = digits.len() >= 19
                                    && digits.bytes().all(|b| b.is_ascii_digit());
                                lines.bad_line.get_or_insert((
                                    i + 1,
                                    if first == "0" {
                                        "the face names vertex 0, but vertex numbers start at 1 \
                                         (or count back from -1, the last)"
                                    } else if huge {
                                        "the face names a vertex number larger than any file \
                                         holds"
                                    } else {
                                        "a face lists vertex numbers (from 1, or negative from the last)"
                                    },
                                ));
                                lines.face_vertices.truncate(start);
                                break;
                            }
                        }
                    }
                    if lines.face_vertices.len() - start >= 3 {
                        lines.face_lines.push(i + 1);
                        lines.face_starts.push(lines.face_vertices.len());
                    } else {
                        lines.face_vertices.truncate(start);
                    }
                }
                _ => {}
            }
        }
        lines
    }

    /// For each vertex of the mesh read, the file vertex it is (from 0): the one its first use
    /// names; `None` unless the text's faces are the read ones, corner for corner. One pass
    /// over the text that keeps only the answer (a file of millions of faces is not held
    /// twice).
    fn first_uses(text: &[u8], faces: &[Vec<u32>], vertex_count: usize) -> Option<Vec<usize>> {
        let mut file = vec![usize::MAX; vertex_count];
        let (mut count, mut f) = (0i64, 0usize);
        let mut corners: Vec<i64> = Vec::new();
        for line in text.split(|&b| b == b'\n') {
            let Ok(line) = std::str::from_utf8(line) else {
                continue;
            };
            let mut words = line.split_whitespace();
            match words.next() {
                Some("v") => count += 1,
                Some("f") => {
                    corners.clear();
                    for w in words {
                        match corner_number(w, count) {
                            Some((k, _)) => corners.push(k),
                            None => return None,
                        }
                    }
                    if corners.len() < 3 {
                        continue;
                    }
                    let read = faces.get(f)?;
                    if read.len() != corners.len() {
                        return None;
                    }
                    for (&k, &v) in corners.iter().zip(read) {
                        let slot = file.get_mut(v as usize)?;
                        if *slot == usize::MAX {
                            *slot = usize::try_from(k).ok()?;
                        }
                    }
                    f += 1;
                }
                _ => {}
            }
        }
        (f == faces.len() && file.iter().all(|&k| k < count as usize)).then_some(file)
    }

    /// The file vertices face `f` names.
    fn face(&self, f: usize) -> &[i64] {
        &self.face_vertices[self.face_starts[f]..self.face_starts[f + 1]]
    }

    /// The first line whose face names a vertex the file does not have, and why.
    fn face_out_of_range(&self) -> Option<(usize, String)> {
        let n = self.vertex_lines.len();
        let past_last = (0..self.face_lines.len()).find_map(|f| {
            let v = *self.face(f).iter().find(|&&v| v >= n as i64)?;
            let why = format!("the face names vertex {}, but the file has {n}", v + 1);
            Some((self.face_lines[f], why))
        });
        let before_first = self.before_first.map(|(line, k, count)| {
            let why = format!("the face names vertex {k}, but only {count} come before it");
            (line, why)
        });
        match (past_last, before_first) {
            (Some(a), Some(b)) => Some(if a.0 <= b.0 { a } else { b }),
            (a, b) => a.or(b),
        }
    }

    /// File vertex `k` (from 0) as a message names it.
    fn vertex_name(&self, k: usize) -> String {
        format!("{} (line {})", k + 1, self.vertex_lines[k])
    }
}

/// The file vertex (from 0) a face's word names, resolving a negative number against the
/// `count` vertices before its line, and the number as written; `None` for a word that is not
/// a vertex number. The vertex is negative where a number counts back past the first.
fn corner_number(word: &str, count: i64) -> Option<(i64, i64)> {
    match word.split('/').next().map(str::parse::<i64>) {
        Some(Ok(k)) if k > 0 => Some((k - 1, k)),
        Some(Ok(k)) if k < 0 => Some((count + k, k)),
        _ => None,
    }
}

/// Reads an OBJ polygon mesh (module docs); points, polylines, materials and texture
/// coordinates are ignored, and so are the vertices only points and polylines use (the control
/// net of an exported surface). Vertices that coincide are joined, within an object and
/// across the file's objects.
/// The mesh's vertices are the file's `v` lines that faces use, in file order (of vertices
/// joined, the first a face uses).
pub fn read_obj<R: Read>(reader: R) -> Result<PolyMesh, MeshReadError> {
    read_obj_within(reader, f64::MAX)
}

/// Refuses a file opened as an OBJ mesh that is a device (`/dev/zero` would be read to the
/// reader's limit of [`MAX_OBJ_BYTES`] before anything is said): a mesh is a regular file, or
/// a pipe.
pub fn check_readable_file(file: &std::fs::File) -> Result<(), MeshReadError> {
    #[cfg(unix)]
    {
        use std::os::unix::fs::FileTypeExt;
        if let Ok(meta) = file.metadata() {
            let t = meta.file_type();
            if t.is_char_device() || t.is_block_device() || t.is_dir() {
                return Err(MeshReadError::Obj(
                    "a device or folder, not an OBJ file (a mesh is read from a file or a pipe)"
                        .to_owned(),
                ));
            }
        }
    }
    #[cfg(not(unix))]
    let _ = file;
    Ok(())
}

/// [`read_obj`] for a caller whose coordinates must be at most `max_abs` in magnitude (the
/// editor's): a vertex past it is refused, named by the file's numbers.
pub fn read_obj_within<R: Read>(reader: R, max_abs: f64) -> Result<PolyMesh, MeshReadError> {
    let mut bytes = Vec::new();
    reader
        .take(MAX_OBJ_BYTES + 1)
        .read_to_end(&mut bytes)
        .map_err(MeshReadError::Io)?;
    if bytes.len() as u64 > MAX_OBJ_BYTES {
        return Err(MeshReadError::Obj(format!(
            "the file is larger than {MAX_OBJ_BYTES} bytes, the limit of the OBJ reader"
        )));
    }
    if bytes.iter().all(u8::is_ascii_whitespace) {
        return Err(MeshReadError::Obj(
            "the file is empty (an OBJ mesh has v and f lines)".to_owned(),
        ));
    }
    // A byte-order mark would make the first line unknown to `tobj` (and its vertex lost).
    if bytes.starts_with(b"\xEF\xBB\xBF") {
        bytes.drain(..3);
    }
    // OBJ is text: NUL bytes are UTF-16 (as some Windows tools save) or a binary file.
    if bytes.contains(&0) {
        let utf16 = bytes.starts_with(b"\xFF\xFE") || bytes.starts_with(b"\xFE\xFF");
        return Err(MeshReadError::Obj(if utf16 {
            "the file is UTF-16 text; an OBJ file is ASCII (or UTF-8): save it as UTF-8".to_owned()
        } else {
            "the file holds NUL bytes: it is not a text OBJ file".to_owned()
        }));
    }
    // Lines ended by a carriage return alone (classic Mac OS, some exporters) are lines.
    if bytes
        .iter()
        .enumerate()
        .any(|(i, &b)| b == b'\r' && bytes.get(i + 1) != Some(&b'\n'))
    {
        bytes = lone_carriage_returns_as_newlines(&bytes);
    }
    // `fo` is the format's old name of `f`.
    if let Some(renamed) = old_face_keywords(&bytes) {
        bytes = renamed;
    }
    // Bytes that are not UTF-8 (a comment in Latin-1) stop `tobj` with "read error"; as
    // replacement characters they are harmless in a comment and a fault with its line in a
    // vertex or face.
    if let std::borrow::Cow::Owned(text) = String::from_utf8_lossy(&bytes) {
        bytes = text.into_bytes();
    }
    // A comment after a statement (`f 1 2 3 # top`) would make tobj and the scanners read
    // `#` as a number; cut it off, keeping the lines (and so their numbers).
    if has_trailing_comment(&bytes) {
        bytes = without_trailing_comments(&bytes);
    }
    if let Some(joined) = joined_continuations(&bytes) {
        bytes = joined;
    }
    if let Some(plain) = positions_only(&bytes) {
        bytes = plain;
    }
    // The polylines' vertices are read before the lines go (they are not isolated).
    let mut line_vertices = Vec::new();
    if let Some(faces_only) = without_polylines(&bytes) {
        line_vertices = polyline_vertices(&bytes);
        bytes = faces_only;
    }
    if let Some((line, why)) = unread_fault(&bytes) {
        return Err(MeshReadError::Obj(format!(
            "not a valid OBJ polygon mesh: line {line}: {why}"
        )));
    }
    let options = tobj::LoadOptions {
        single_index: false,
        triangulate: false,
        ignore_points: true,
        ignore_lines: true,
    };
    let (models, _) = tobj::load_obj_buf(&mut io::Cursor::new(&bytes), &options, |_| {
        Err(tobj::LoadError::OpenFileFailed)
    })
    .map_err(|e| {
        let lines = FileLines::scan(&bytes);
        let why = match (lines.bad_line, lines.face_out_of_range()) {
            (Some((line, why)), _) => format!("line {line}: {why}"),
            (None, Some((line, why))) => format!("line {line}: {why}"),
            (None, None) => e.to_string(),
        };
        MeshReadError::Obj(format!("not a valid OBJ polygon mesh: {why}"))
    })?;
    let mut vertices: Vec<[f64; 3]> = Vec::new();
    let mut faces: Vec<Vec<u32>> = Vec::new();
    let mut seen: std::collections::HashMap<[u64; 3], u32> = Default::default();
    // Vertices where an earlier one is (see the message below): a file of faces with vertices
    // of their own (flat-shaded or UV-split exports, converted STL) is one surface, as its
    // objects are.
    let mut joined = 0usize;
    for model in &models {
        let mesh = &model.mesh;
        let mut local = Vec::with_capacity(mesh.positions.len() / 3);
        for p in mesh.positions.chunks_exact(3) {
            // `+0.0` and `-0.0` are one place.
            let key = [p[0] + 0.0, p[1] + 0.0, p[2] + 0.0].map(f64::to_bits);
            let index = match seen.get(&key) {
                Some(&i) => {
                    joined += 1;
                    i
                }
                _ => {
                    vertices.push([p[0], p[1], p[2]]);
                    (vertices.len() - 1) as u32
                }
            };
            seen.entry(key).or_insert(index);
            local.push(index);
        }
        let map = |i: &u32| local.get(*i as usize).copied().unwrap_or(u32::MAX);
        if mesh.face_arities.is_empty() {
            for t in mesh.indices.chunks(3) {
                faces.push(t.iter().map(map).collect());
            }
        } else {
            let mut at = 0usize;
            for &n in &mesh.face_arities {
                let end = at.saturating_add(n as usize).min(mesh.indices.len());
                faces.push(mesh.indices[at..end].iter().map(map).collect());
                at = end;
            }
        }
    }
    if faces.is_empty() {
        // What the CSV reader takes as points is CSV under an OBJ name.
        let csv = crate::io::read_points_csv(&bytes[..]).is_ok();
        if csv {
            return Err(MeshReadError::Obj(
                "the file holds CSV points (numbers separated by commas), not an OBJ mesh: name \
                 it .csv to read it as a polygon"
                    .to_owned(),
            ));
        }
        return Err(MeshReadError::Obj(
            "the OBJ file has no faces (f lines; polylines and points are left out of a mesh)"
                .to_owned(),
        ));
    }
    // The file vertex each read vertex is, for the vertex order and the messages.
    let vertex_count = vertices.len();
    let file = FileLines::first_uses(&bytes, &faces, vertex_count);
    // `tobj` numbers vertices in the order the faces first use them; the mesh numbers them as
    // the file does (vertex i is the i-th `v` line; of vertices joined across objects, the
    // first a face uses).
    let (vertices, file) = match file {
        Some(file) => {
            let mut order: Vec<u32> = (0..vertex_count as u32).collect();
            order.sort_by_key(|&v| file[v as usize]);
            let mut renumbered = vec![u32::MAX; vertex_count];
            for (k, &v) in order.iter().enumerate() {
                renumbered[v as usize] = k as u32;
            }
            for v in faces.iter_mut().flatten() {
                *v = renumbered.get(*v as usize).copied().unwrap_or(u32::MAX);
            }
            let read = vertices;
            let vertices = order.iter().map(|&v| read[v as usize]).collect();
            let by_file: Vec<usize> = order.iter().map(|&v| file[v as usize]).collect();
            (vertices, Some(by_file))
        }
        None => (vertices, None),
    };
    // The rest of the file's lines are read for names only when a message needs them.
    let scanned = std::cell::OnceCell::new();
    let lines = || scanned.get_or_init(|| FileLines::scan(&bytes));
    let face_name = |f: u32| match (lines().face_lines.get(f as usize), &file) {
        (Some(line), Some(_)) => format!("{} (line {line})", f + 1),
        _ => (u64::from(f) + 1).to_string(),
    };
    let vertex_name = |v: u32| match &file {
        Some(file) => lines().vertex_name(file[v as usize]),
        None => format!("{} (numbered in the order the faces first use them)", v + 1),
    };
    let names = Names {
        vertex: &vertex_name,
        face: &face_name,
    };
    // The faces' own faults first: a degenerate face may be what leaves a vertex unused.
    let mesh = PolyMesh::new_named(vertices, &faces, names).map_err(|e| match e {
        // Objects that only touch (two cubes at a corner) are joined there too, and may not
        // be a surface where they meet.
        SchemeError::InvalidInput(text) if joined > 0 && text.contains("non-manifold") => {
            MeshReadError::Mesh(SchemeError::InvalidInput(format!(
                "{text}; vertices that coincide are joined ({} here), so surfaces that \
                 only touch belong in files of their own",
                crate::error::counted(joined as u64, "vertex", "vertices")
            )))
        }
        // Faces whose corners differ in the file can be one face once they are joined.
        SchemeError::InvalidInput(text) if joined > 0 && text.contains("the same corners") => {
            MeshReadError::Mesh(SchemeError::InvalidInput(format!(
                "{text}; vertices that coincide are joined ({} here), which can make two faces \
                 of the file one",
                crate::error::counted(joined as u64, "vertex", "vertices")
            )))
        }
        e => MeshReadError::Mesh(e),
    })?;
    if let Some(v) = mesh
        .vertices()
        .iter()
        .position(|p| p.iter().any(|c| c.abs() > max_abs))
    {
        return Err(MeshReadError::Mesh(SchemeError::InvalidInput(format!(
            "vertex {} of the mesh: coordinates must be finite numbers within ±{max_abs:e}",
            vertex_name(v as u32)
        ))));
    }
    // What no refinement takes is refused here, where the file's numbers name it.
    super::refine::check_neighbourhoods(&mesh, names).map_err(MeshReadError::Mesh)?;
    // Fewer vertices read than written: some no face uses, or vertices of several objects
    // joined where they coincide (which is no fault).
    if vertex_lines(&bytes) > mesh.vertices().len() {
        let lines = lines();
        let mut used = vec![false; lines.vertex_lines.len()];
        for &k in lines.face_vertices.iter().chain(&line_vertices) {
            if let Some(u) = usize::try_from(k).ok().and_then(|k| used.get_mut(k)) {
                *u = true;
            }
        }
        if let Some(k) = used.iter().position(|&u| !u) {
            let isolated = used.iter().filter(|&&u| !u).count();
            return Err(MeshReadError::Mesh(SchemeError::InvalidInput(format!(
                "vertex {} is isolated: no face uses it{}",
                lines.vertex_name(k),
                super::isolated_count(isolated)
            ))));
        }
    }
    Ok(mesh)
}

/// Unit vertex normals: the sum of the area vectors (Newell) of the faces around each vertex,
/// normalised; `+z` where that sum vanishes.
pub fn vertex_normals(mesh: &PolyMesh) -> Vec<[f64; 3]> {
    vertex_normals_counted(mesh).0
}

/// [`vertex_normals`] and how many vertices have none (every face about them has no area, so
/// the `+z` they get is no direction of the surface's).
pub fn vertex_normals_counted(mesh: &PolyMesh) -> (Vec<[f64; 3]>, usize) {
    let p = mesh.vertices();
    let mut normals = vec![[0.0; 3]; p.len()];
    for face in mesh.faces() {
        let n = face_area_vector(p, face);
        for &v in face {
            for d in 0..3 {
                normals[v as usize][d] += n[d];
            }
        }
    }
    // The faces about each vertex, read only if some sum has no direction.
    let mut about: Option<LocalNormals> = None;
    let mut undefined = 0;
    for (v, n) in normals.iter_mut().enumerate() {
        *n = match crate::sweep::normalized(*n) {
            Some(u) => u,
            None => {
                let about = about.get_or_insert_with(|| LocalNormals::new(mesh));
                rescaled_normal(mesh, about.about(v as u32)).unwrap_or_else(|| {
                    undefined += 1;
                    [0.0, 0.0, 1.0]
                })
            }
        };
    }
    (normals, undefined)
}

/// What to tell the user when `undefined` of the refined `mesh`'s vertices have no normal
/// ([`vertex_normals_counted`]).
pub fn undefined_normals_warning(mesh: &PolyMesh, undefined: usize) -> Option<String> {
    (undefined > 0).then(|| {
        format!(
            "{undefined} of the {} vertices have no normal (every face about them has no \
             area: the cage or its refinement is degenerate there); they are written as +z",
            mesh.vertices().len()
        )
    })
}

/// The faces of `mesh` that are folded over: a corner's vertex normal (`normals`, its
/// [`vertex_normals`]) points against the face's area vector. A refined surface that crosses
/// itself has them (the first levels of coarse cages can); a smooth one has none. Each face is
/// taken at the scale of its coordinates (divided by a power of two), so that the count is the
/// same for a cage of any size: the area vector of a face far past 10^154 overflows, one
/// below 10^-154 underflows.
pub fn folded_faces(mesh: &PolyMesh, normals: &[[f64; 3]]) -> usize {
    let p = mesh.vertices();
    mesh.faces()
        .filter(|face| {
            let scale = face
                .iter()
                .flat_map(|&v| p[v as usize])
                .fold(0.0f64, |m, x| m.max(x.abs()));
            let unit = crate::fit::power_of_two_floor(scale);
            let a = fan_area(face.len(), |k| p[face[k] as usize].map(|c| c / unit));
            face.iter().any(|&v| dot(a, normals[v as usize]) < 0.0)
        })
        .count()
}

/// What to tell the user when the refined `mesh` (with its `normals`) has [`folded_faces`].
pub fn folded_warning(mesh: &PolyMesh, normals: &[[f64; 3]]) -> Option<String> {
    let folded = folded_faces(mesh, normals);
    (folded > 0).then(|| {
        format!(
            "{folded} of the {} faces are folded over (their corners' normals point against \
             them): the refined surface crosses itself there; on a coarse cage more levels, \
             a smaller ν or the other window (odd or even) unfold it",
            mesh.face_count()
        )
    })
}

/// Past this ratio of the diagonals of their bounding boxes a refined surface has grown away
/// from its cage (a smooth one stays inside it, or near it).
const GROWN: f64 = 2.0;
/// Below this ratio the refined surface has shrunk to a small part of its cage.
const SHRUNK: f64 = 0.5;
/// Below this share of its shrinking as a whole, the refined surface's shrinking along one of
/// the cage's main directions (one the cage spans a tenth of its diagonal along,
/// [`FLAT_SPAN`]) presses it flat there.
const FLAT: f64 = 0.2;
/// What a cage spans at least along a direction it can be pressed flat along, over its
/// diagonal.
const FLAT_SPAN: f64 = 0.1;

/// What to tell the user when the refined surface `fine` of `cage` (by a scheme of `params`)
/// is far from the cage's size, which a user sees as a small ball inside the cage, a spike
/// far outside it, or a closed cage pressed flat, and which nothing else says in numbers: its
/// bounding box's diagonal is more than [`GROWN`] or less than [`SHRUNK`] times the cage's,
/// or it is flat along an axis the cage spans. `None` for a surface of the cage's size (and
/// for an empty or non-finite one).
pub fn size_warning(
    cage: &PolyMesh,
    fine: &PolyMesh,
    params: &crate::SurfaceParams,
) -> Option<String> {
    let (cage_extent, fine_extent) = (extent(cage.vertices())?, extent(fine.vertices())?);
    // Scaled by the largest side, so that a cage past 1e154 has a diagonal.
    let diagonal = |e: [f64; 3]| {
        let m = e.iter().fold(0.0f64, |m, x| m.max(x.abs()));
        if m > 0.0 {
            m * e.iter().map(|x| (x / m) * (x / m)).sum::<f64>().sqrt()
        } else {
            0.0
        }
    };
    let (cage_diagonal, fine_diagonal) = (diagonal(cage_extent), diagonal(fine_extent));
    if !(cage_diagonal > 0.0 && cage_diagonal.is_finite() && fine_diagonal.is_finite()) {
        return None;
    }
    let ratio = fine_diagonal / cage_diagonal;
    let curve = &params.curve;
    let box_ratio = "(the diagonals of their bounding boxes)";
    let nu = params.curve.nu;
    if ratio > GROWN {
        let hint = match curve.basis.degree() {
            Some(p) if p >= 2 => format!(
                ": its degree-{p} fits extrapolate about faces of many sides; degree 1, or \
                 such faces split, keep it near the cage"
            ),
            _ if nu > 1 => ": its fits extrapolate; a smaller ν keeps it near the cage".to_owned(),
            _ => ": its fits extrapolate".to_owned(),
        };
        return Some(format!(
            "the refined surface is {} times the size of its cage {box_ratio}{hint}",
            crate::error::number((ratio * 10.0).round() / 10.0)
        ));
    }
    // Along the cage's own main directions, which need not be the coordinate axes (a cone
    // turned 45° is pressed flat along its axis all the same).
    for (axis, was, is) in principal_extents(cage.vertices(), fine.vertices()) {
        if was >= FLAT_SPAN * cage_diagonal && is < FLAT * ratio * was {
            let hint = if curve.robust == crate::Robust::None {
                ""
            } else {
                ": the robust fit took the only points of a feature there for outliers; the \
                 plain fit keeps it"
            };
            return Some(format!(
                "the refined surface is flat along {}: it spans {} there, its cage {}{hint}",
                direction_name(axis),
                crate::error::number(round_to_digits(is, 3)),
                crate::error::number(round_to_digits(was, 3))
            ));
        }
    }
    if ratio < SHRUNK {
        let hint = if nu > 1 {
            "; a smaller ν follows the cage more closely"
        } else if curve.window == crate::WindowKind::Odd {
            "; an even window follows a cage more closely"
        } else {
            ""
        };
        return Some(format!(
            "the refined surface is {}% of the size of its cage {box_ratio}: this scheme \
             shrinks it{hint}",
            (ratio * 100.0).round()
        ));
    }
    None
}

/// `x` to `digits` significant digits (0 stays 0), for a message.
fn round_to_digits(x: f64, digits: i32) -> f64 {
    if x == 0.0 || !x.is_finite() {
        return x;
    }
    let scale = 10f64.powi(digits - 1 - x.abs().log10().floor() as i32);
    if scale.is_finite() && scale > 0.0 {
        (x * scale).round() / scale
    } else {
        x
    }
}

/// The main directions of `cage` (the eigenvectors of its vertices' covariance), each with the
/// extent of `cage` and of `fine` along it.
fn principal_extents(cage: &[[f64; 3]], fine: &[[f64; 3]]) -> Vec<([f64; 3], f64, f64)> {
    let n = cage.len() as f64;
    let mean = cage.iter().fold([0.0; 3], |m, p| {
        [m[0] + p[0] / n, m[1] + p[1] / n, m[2] + p[2] / n]
    });
    let mut cov = nalgebra::Matrix3::<f64>::zeros();
    for p in cage {
        let d = nalgebra::Vector3::new(p[0] - mean[0], p[1] - mean[1], p[2] - mean[2]);
        cov += d * d.transpose();
    }
    if !cov.iter().all(|x| x.is_finite()) {
        return Vec::new();
    }
    let eigen = nalgebra::SymmetricEigen::new(cov);
    let span = |points: &[[f64; 3]], axis: [f64; 3]| {
        let (lo, hi) = points
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), p| {
                let t = dot(*p, axis);
                (lo.min(t), hi.max(t))
            });
        hi - lo
    };
    eigen
        .eigenvectors
        .column_iter()
        .map(|c| {
            let axis = [c[0], c[1], c[2]];
            (axis, span(cage, axis), span(fine, axis))
        })
        .filter(|(_, was, is)| was.is_finite() && is.is_finite())
        .collect()
}

/// A direction for a message: "z" for one along an axis, else its unit vector.
fn direction_name(axis: [f64; 3]) -> String {
    for (k, name) in ["x", "y", "z"].into_iter().enumerate() {
        if axis[k].abs() > 0.999 {
            return name.to_owned();
        }
    }
    format!("({:.2}, {:.2}, {:.2})", axis[0], axis[1], axis[2])
}

/// The sides of the bounding box of `points` (`None` for no point or a coordinate that is not
/// finite).
fn extent(points: &[[f64; 3]]) -> Option<[f64; 3]> {
    let mut lo = [f64::INFINITY; 3];
    let mut hi = [f64::NEG_INFINITY; 3];
    for p in points {
        for k in 0..3 {
            lo[k] = lo[k].min(p[k]);
            hi[k] = hi[k].max(p[k]);
        }
    }
    let e = sub(hi, lo);
    e.iter().all(|x| x.is_finite()).then_some(e)
}

/// The unit normal of the area vectors of `faces` when their plain sum has no direction: the
/// faces' points over their largest coordinate, whose products stay in the range of `f64`
/// where those of the points themselves overflow or fall below it (a mesh beyond 1e±150),
/// have the same normal; `None` where that sum vanishes too (a degenerate fan).
fn rescaled_normal(mesh: &PolyMesh, faces: &[u32]) -> Option<[f64; 3]> {
    let p = mesh.vertices();
    let scale = faces
        .iter()
        .flat_map(|&f| mesh.face(f as usize))
        .flat_map(|&v| p[v as usize])
        .fold(0.0f64, |m, x| m.max(x.abs()));
    if !(scale > 0.0 && scale.is_finite()) {
        return None;
    }
    let at = |v: u32| p[v as usize].map(|c| c / scale);
    let mut n = [0.0; 3];
    for &f in faces {
        let face = mesh.face(f as usize);
        let o = at(face[0]);
        for k in 1..face.len() - 1 {
            let t = cross(sub(at(face[k]), o), sub(at(face[k + 1]), o));
            for d in 0..3 {
                n[d] += 0.5 * t[d];
            }
        }
    }
    crate::sweep::normalized(n)
}

/// The area vector of a face, from the fan of triangles about its first corner.
fn face_area_vector(p: &[[f64; 3]], face: &[u32]) -> [f64; 3] {
    fan_area(face.len(), |k| p[face[k] as usize])
}

/// The area vector of the polygon of `corners` points `at(0)`, `at(1)`, …: the sum of the fan
/// of triangles about its first.
fn fan_area(corners: usize, at: impl Fn(usize) -> [f64; 3]) -> [f64; 3] {
    let mut n = [0.0; 3];
    let o = at(0);
    for k in 1..corners - 1 {
        let t = cross(sub(at(k), o), sub(at(k + 1), o));
        for d in 0..3 {
            n[d] += 0.5 * t[d];
        }
    }
    n
}

/// The local update of a mesh's [`vertex_normals`]: the faces about every vertex, ascending
/// (the order [`vertex_normals`] adds them in), read once as one list with its starts, so that
/// an update looks them up instead of walking each vertex's fan.
///
/// Made for one mesh's faces: its positions may change, its faces not.
#[derive(Clone, Debug, Default)]
pub struct LocalNormals {
    start: Vec<u32>,
    faces: Vec<u32>,
    vertex_marks: super::IndexMarks,
    face_marks: super::IndexMarks,
}

impl LocalNormals {
    /// The faces about every vertex of `mesh`.
    pub fn new(mesh: &PolyMesh) -> Self {
        let n = mesh.vertices().len();
        let mut start = vec![0u32; n + 1];
        for &v in mesh.corners() {
            if let Some(s) = start.get_mut(v as usize + 1) {
                *s += 1;
            }
        }
        for v in 0..n {
            start[v + 1] += start[v];
        }
        let mut fill = start.clone();
        let mut faces = vec![0u32; start[n] as usize];
        for (f, face) in mesh.faces().enumerate() {
            for &v in face {
                if let Some(k) = fill.get_mut(v as usize) {
                    faces[*k as usize] = f as u32;
                    *k += 1;
                }
            }
        }
        LocalNormals {
            start,
            faces,
            ..LocalNormals::default()
        }
    }

    /// The faces about vertex `v`, ascending.
    fn about(&self, v: u32) -> &[u32] {
        let v = v as usize;
        &self.faces[self.start[v] as usize..self.start[v + 1] as usize]
    }

    /// Recomputes in `normals` (the [`vertex_normals`] of `mesh` before the vertices `moved`
    /// moved) the normals they reach, those of the vertices of their faces, with the same sums
    /// in the same order, so the result is the same bits as [`vertex_normals`] of the moved
    /// mesh. Returns the vertices recomputed, ascending.
    ///
    /// Normals of another length, or a mesh of another size than the one these faces were read
    /// from, are all recomputed (and the faces read again).
    pub fn update(
        &mut self,
        mesh: &PolyMesh,
        normals: &mut Vec<[f64; 3]>,
        moved: &[u32],
    ) -> Vec<u32> {
        let p = mesh.vertices();
        if self.start.len() != p.len() + 1 || self.faces.len() != mesh.corner_count() {
            *self = LocalNormals::new(mesh);
        }
        if normals.len() != p.len() {
            *normals = vertex_normals(mesh);
            return (0..p.len() as u32).collect();
        }
        let mut face_marks = std::mem::take(&mut self.face_marks);
        let changed = face_marks.distinct_ascending(
            mesh.face_count(),
            moved
                .iter()
                .filter(|&&v| (v as usize) < p.len())
                .flat_map(|&v| self.about(v).iter().copied()),
        );
        self.face_marks = face_marks;
        let reached = self.vertex_marks.distinct_ascending(
            p.len(),
            changed
                .iter()
                .flat_map(|&f| mesh.face(f as usize).iter().copied()),
        );
        for &v in &reached {
            let faces = self.about(v);
            let mut n = [0.0; 3];
            for &f in faces {
                let a = face_area_vector(p, mesh.face(f as usize));
                for d in 0..3 {
                    n[d] += a[d];
                }
            }
            normals[v as usize] = crate::sweep::normalized(n)
                .or_else(|| rescaled_normal(mesh, faces))
                .unwrap_or([0.0, 0.0, 1.0]);
        }
        reached
    }
}

pub use super::orient::{orient_mesh, orient_refined};

/// The first line of a refined mesh's OBJ (`scheme` its settings, as
/// [`crate::SurfaceParams::describe`] writes them), as `wlsub refine` and the editor's export
/// write it.
pub fn refined_mesh_header(mesh: &PolyMesh, scheme: &str) -> String {
    format!(
        "# wlsub refined mesh, {}, {}, {scheme}",
        crate::error::counted(mesh.vertices().len() as u64, "vertex", "vertices"),
        crate::error::counted(mesh.face_count() as u64, "face", "faces"),
    )
}

/// Writes `mesh` as OBJ: `v` lines, one unit `vn` per vertex (from [`vertex_normals`]) and
/// `f v//vn` faces as wound (orient first with [`orient_mesh`]).
pub fn write_mesh_obj<W: Write>(w: W, name: &str, mesh: &PolyMesh) -> io::Result<()> {
    write_mesh_obj_with_normals(w, name, mesh, &vertex_normals(mesh))
}

/// [`write_mesh_obj`] with the mesh's [`vertex_normals`] computed before (for a caller that
/// also reads them).
pub fn write_mesh_obj_with_normals<W: Write>(
    mut w: W,
    name: &str,
    mesh: &PolyMesh,
    normals: &[[f64; 3]],
) -> io::Result<()> {
    if normals.len() != mesh.vertices().len() {
        return Err(io::Error::new(
            io::ErrorKind::InvalidInput,
            format!(
                "{} normals for a mesh of {} vertices",
                normals.len(),
                mesh.vertices().len()
            ),
        ));
    }
    writeln!(w, "o {name}")?;
    // The lines are formatted on the pool, in order (`write_lines`).
    let vertices = mesh.vertices();
    write_lines(&mut w, vertices.len(), |i, buf| {
        let p = vertices[i];
        if p.iter().any(|c| !c.is_finite()) {
            return Err(io::Error::new(
                io::ErrorKind::InvalidData,
                format!("vertex {} is not finite", i + 1),
            ));
        }
        writeln!(
            buf,
            "v {} {} {}",
            crate::output::Num(p[0]),
            crate::output::Num(p[1]),
            crate::output::Num(p[2])
        )
    })?;
    write_vectors(&mut w, "vn", normals)?;
    write_lines(&mut w, mesh.face_count(), |f, buf| {
        buf.push(b'f');
        for &v in mesh.face(f) {
            write!(buf, " {0}//{0}", v as u64 + 1)?;
        }
        buf.push(b'\n');
        Ok(())
    })
}
