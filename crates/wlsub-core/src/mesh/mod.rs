//! Polygon meshes of any topology and their WLS subdivision (dual, Doo–Sabin split, `b = 2`).
//!
//! A [`PolyMesh`] is vertices in space and faces as lists of vertex indices, counter-clockwise
//! seen from the side the surface faces. [`PolyMesh::new`] validates it into a connected
//! oriented 2-manifold (with boundary) and builds its half-edge [`Connectivity`]: every index in
//! range, every face at least three distinct corners, every vertex used, every edge shared by at
//! most two faces, every vertex's faces one fan; a mesh whose faces disagree in winding is made
//! consistent (a non-orientable one is refused).
//!
//! One refinement step ([`topology`]) makes one new vertex per face corner `(f, v)`; its
//! position is a weighted least squares fit over a topological chart of the neighbourhood
//! ([`chart`]), evaluated halfway between `v` and the centre of `f`, the point `(±1/4, ±1/4)`
//! about a grid node at which the paper's `b = 2` rules evaluate (a point a quarter of the way
//! from `v` to the centre would be `(1/8, 1/8)`, which no grid rule uses). The fit is linear in the data, so each new vertex is a fixed stencil of old ones
//! ([`stencil`]), cached per neighbourhood shape; [`refine`] applies them level by level and
//! keeps the levels for local updates; [`analysis`] studies the local subdivision matrix around
//! an `N`-gon; [`obj`] reads and writes OBJ files.

pub mod analysis;
pub mod chart;
mod marks;
pub mod memory;
pub mod obj;
pub mod orient;
pub mod refine;
pub mod shapes;
pub mod stencil;
pub mod topology;

pub use marks::IndexMarks;
pub use refine::{MeshRefinement, MeshScheme, refine_mesh};

use std::sync::OnceLock;

use crate::error::SchemeError;

/// No half-edge (the twin of a boundary half-edge).
pub const NONE: u32 = u32::MAX;

/// The most corners (half-edges) a mesh may have: indices are `u32`.
pub const MAX_CORNERS: usize = (u32::MAX - 1) as usize;

/// A validated polygon mesh: vertices, faces as corner lists, and their connectivity.
///
/// The connectivity of a mesh made by a refinement step is built when first asked for: the
/// finest level of a refinement is usually only written out, and its half-edges would be
/// most of the memory the step writes.
#[derive(Clone, Debug)]
pub struct PolyMesh {
    vertices: Vec<[f64; 3]>,
    /// `face_start[f]..face_start[f + 1]` are the corners of face `f`.
    face_start: Vec<u32>,
    /// The vertex of each corner.
    corners: Vec<u32>,
    conn: OnceLock<Connectivity>,
    closed: bool,
}

impl PartialEq for PolyMesh {
    /// Equal vertices and faces (the connectivity follows from the faces).
    fn eq(&self, other: &Self) -> bool {
        self.vertices == other.vertices
            && self.face_start == other.face_start
            && self.corners == other.corners
    }
}

/// Half-edge connectivity: corner `c` of face `f` is the half-edge from its vertex to the next
/// corner's vertex (counter-clockwise about the face).
#[derive(Clone, Debug, PartialEq)]
pub struct Connectivity {
    /// The face of each corner.
    pub face_of: Vec<u32>,
    /// The opposite half-edge of each corner, or [`NONE`] on the boundary.
    pub twin: Vec<u32>,
    /// For each vertex, the first outgoing half-edge of its fan (counter-clockwise): on the
    /// boundary the one whose edge is a boundary edge.
    pub vertex_out: Vec<u32>,
}

/// The next corner of corner `c` in its face, `face_of[c]` (`face_start` as in
/// [`PolyMesh::face`]).
#[inline]
pub(crate) fn next_corner(face_start: &[u32], face_of: &[u32], c: u32) -> u32 {
    let f = face_of[c as usize] as usize;
    if c + 1 == face_start[f + 1] {
        face_start[f]
    } else {
        c + 1
    }
}

/// The previous corner of corner `c` in its face (as [`next_corner`]).
#[inline]
pub(crate) fn prev_corner(face_start: &[u32], face_of: &[u32], c: u32) -> u32 {
    let f = face_of[c as usize] as usize;
    if c == face_start[f] {
        face_start[f + 1] - 1
    } else {
        c - 1
    }
}

/// The face of each of the `corners` corners (`face_start` as in [`PolyMesh::face`]).
pub(crate) fn faces_of_corners(
    face_start: &[u32],
    corners: usize,
) -> Result<Vec<u32>, SchemeError> {
    let mut face_of = crate::curve::buffer(corners)?;
    for (f, w) in face_start.windows(2).enumerate() {
        face_of.extend(std::iter::repeat_n(f as u32, (w[1] - w[0]) as usize));
    }
    Ok(face_of)
}

fn invalid(message: String) -> SchemeError {
    SchemeError::InvalidInput(message)
}

/// How the messages of an invalid mesh name its vertices and faces (0-based in, a name out):
/// [`Names::NUMBERS`] counts from 1; a file reader can add where each one is written.
#[derive(Clone, Copy)]
pub struct Names<'a> {
    /// The name of vertex `v`, such as `12` or `12 (line 14)`.
    pub vertex: &'a dyn Fn(u32) -> String,
    /// The name of face `f`.
    pub face: &'a dyn Fn(u32) -> String,
}

fn one_based(i: u32) -> String {
    (u64::from(i) + 1).to_string()
}

impl Names<'static> {
    /// Vertices and faces numbered from 1 in the order given.
    pub const NUMBERS: Names<'static> = Names {
        vertex: &one_based,
        face: &one_based,
    };
}

impl std::fmt::Debug for Names<'_> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str("Names")
    }
}

impl PolyMesh {
    /// Validates `vertices` and `faces` (0-based indices) into a mesh (module docs).
    pub fn new(vertices: Vec<[f64; 3]>, faces: &[Vec<u32>]) -> Result<Self, SchemeError> {
        Self::new_named(vertices, faces, Names::NUMBERS)
    }

    /// [`PolyMesh::new`], its messages naming vertices and faces by `names`.
    pub fn new_named(
        vertices: Vec<[f64; 3]>,
        faces: &[Vec<u32>],
        names: Names<'_>,
    ) -> Result<Self, SchemeError> {
        let mut face_start = Vec::with_capacity(faces.len() + 1);
        let total: usize = faces.iter().map(Vec::len).sum();
        if total > MAX_CORNERS {
            return Err(invalid(format!(
                "the mesh has {total} face corners, more than the {MAX_CORNERS} supported"
            )));
        }
        let mut corners = Vec::with_capacity(total);
        face_start.push(0);
        for f in faces {
            corners.extend_from_slice(f);
            face_start.push(corners.len() as u32);
        }
        Self::from_flat_named(vertices, face_start, corners, names)
    }

    /// Validates a mesh given as flat corner lists (`face_start` as in [`PolyMesh::face`]).
    pub fn from_flat(
        vertices: Vec<[f64; 3]>,
        face_start: Vec<u32>,
        corners: Vec<u32>,
    ) -> Result<Self, SchemeError> {
        Self::from_flat_named(vertices, face_start, corners, Names::NUMBERS)
    }

    fn from_flat_named(
        vertices: Vec<[f64; 3]>,
        face_start: Vec<u32>,
        mut corners: Vec<u32>,
        names: Names<'_>,
    ) -> Result<Self, SchemeError> {
        validate_faces(&vertices, &face_start, &corners, names)?;
        orient_faces(vertices.len(), &face_start, &mut corners, names)?;
        let conn = Connectivity::build(vertices.len(), &face_start, &corners, names)?;
        check_two_face_vertices(&face_start, &corners, &conn, names)?;
        let closed = conn.twin.iter().all(|&t| t != NONE);
        Ok(PolyMesh {
            vertices,
            face_start,
            corners,
            conn: OnceLock::from(conn),
            closed,
        })
    }

    /// A mesh made by a refinement step, whose faces are valid by construction; without
    /// `conn`, its connectivity is built when first needed.
    pub(crate) fn from_parts(
        vertices: Vec<[f64; 3]>,
        face_start: Vec<u32>,
        corners: Vec<u32>,
        conn: Option<Connectivity>,
        closed: bool,
    ) -> Self {
        PolyMesh {
            vertices,
            face_start,
            corners,
            conn: conn.map_or_else(OnceLock::new, OnceLock::from),
            closed,
        }
    }

    /// The vertices, the face starts and the corners, given up without a copy (the three
    /// arrays of [`PolyMesh::from_flat`]).
    pub fn into_parts(self) -> (Vec<[f64; 3]>, Vec<u32>, Vec<u32>) {
        (self.vertices, self.face_start, self.corners)
    }

    /// The vertices.
    pub fn vertices(&self) -> &[[f64; 3]] {
        &self.vertices
    }

    /// Replaces the vertex positions (same count; not checked for finiteness here).
    /// Moves vertex `i` to `p` (the faces and their connectivity stay); fails, changing
    /// nothing, if `i` is out of range or `p` is not finite.
    pub fn set_vertex(&mut self, i: usize, p: [f64; 3]) -> Result<(), SchemeError> {
        if p.iter().any(|x| !x.is_finite()) {
            return Err(SchemeError::InvalidInput(format!(
                "the new position of vertex {} is not finite",
                i + 1
            )));
        }
        let n = self.vertices.len();
        let v = self.vertices.get_mut(i).ok_or_else(|| {
            SchemeError::InvalidInput(format!(
                "vertex {} is outside the mesh of {n} vertices",
                i + 1
            ))
        })?;
        *v = p;
        Ok(())
    }

    pub(crate) fn vertices_mut(&mut self) -> &mut Vec<[f64; 3]> {
        &mut self.vertices
    }

    /// The number of faces.
    pub fn face_count(&self) -> usize {
        self.face_start.len() - 1
    }

    /// The number of face corners (the vertex count after one refinement step).
    pub fn corner_count(&self) -> usize {
        self.corners.len()
    }

    /// The corner range of face `f`.
    pub fn face_range(&self, f: usize) -> std::ops::Range<usize> {
        self.face_start[f] as usize..self.face_start[f + 1] as usize
    }

    /// The vertex indices of face `f`, counter-clockwise.
    pub fn face(&self, f: usize) -> &[u32] {
        &self.corners[self.face_range(f)]
    }

    /// Every face's vertex indices.
    pub fn faces(&self) -> impl ExactSizeIterator<Item = &[u32]> + '_ {
        (0..self.face_count()).map(|f| self.face(f))
    }

    /// The flat corner list (vertex of each corner).
    pub fn corners(&self) -> &[u32] {
        &self.corners
    }

    /// The start of each face in [`PolyMesh::corners`], and the total at the end.
    pub fn face_starts(&self) -> &[u32] {
        &self.face_start
    }

    /// The connectivity.
    pub fn connectivity(&self) -> &Connectivity {
        self.conn.get_or_init(|| {
            // The faces of a refinement step make a valid manifold by construction (tested
            // against this search); unglued faces would only make charts smaller.
            let built = Connectivity::build(
                self.vertices.len(),
                &self.face_start,
                &self.corners,
                Names::NUMBERS,
            );
            debug_assert!(built.is_ok(), "the faces of a step are a manifold");
            built.unwrap_or_else(|_| Connectivity::unglued(&self.face_start, self.vertices.len()))
        })
    }

    /// The next corner of corner `c` in its face.
    #[inline]
    pub fn next(&self, c: u32) -> u32 {
        next_corner(&self.face_start, &self.connectivity().face_of, c)
    }

    /// The previous corner of corner `c` in its face.
    #[inline]
    pub fn prev(&self, c: u32) -> u32 {
        prev_corner(&self.face_start, &self.connectivity().face_of, c)
    }

    /// The vertex of corner `c`.
    #[inline]
    pub fn vertex_of(&self, c: u32) -> u32 {
        self.corners[c as usize]
    }

    /// Whether vertex `v` is on the boundary.
    pub fn is_boundary_vertex(&self, v: u32) -> bool {
        let conn = self.connectivity();
        conn.twin[conn.vertex_out[v as usize] as usize] == NONE
    }

    /// Whether the mesh has no boundary edge.
    pub fn is_closed(&self) -> bool {
        self.closed
    }

    /// The outgoing half-edges (corners) of vertex `v`, counter-clockwise, one per face of its
    /// fan; `boundary` says the fan is open (it starts and ends at a boundary edge).
    pub fn fan(&self, v: u32, out: &mut Vec<u32>) -> bool {
        out.clear();
        let conn = self.connectivity();
        let start = conn.vertex_out[v as usize];
        let mut h = start;
        loop {
            out.push(h);
            let t = conn.twin[self.prev(h) as usize];
            if t == NONE {
                return true;
            }
            if t == start || out.len() > self.corners.len() {
                return false;
            }
            h = t;
        }
    }

    /// The number of edges (boundary edges once, interior edges once).
    pub fn edge_count(&self) -> usize {
        let boundary = self
            .connectivity()
            .twin
            .iter()
            .filter(|&&t| t == NONE)
            .count();
        (self.corners.len() - boundary) / 2 + boundary
    }

    /// Every edge once, as its two vertices in the winding of the face it is read from: the
    /// edges of face 0 in corner order, then those of face 1 not met before, and so on (an
    /// interior edge from the first of its two faces, read off the half-edges).
    pub fn edges(&self) -> Vec<[u32; 2]> {
        let conn = self.connectivity();
        let mut out = Vec::with_capacity(self.edge_count());
        // Corners are numbered face by face, so the lower of two twins is in the first face.
        for (c, &t) in conn.twin.iter().enumerate() {
            let c = c as u32;
            if t == NONE || c < t {
                let next = next_corner(&self.face_start, &conn.face_of, c);
                out.push([self.corners[c as usize], self.corners[next as usize]]);
            }
        }
        out
    }

    /// The Euler characteristic `V − E + F`.
    pub fn euler_characteristic(&self) -> i64 {
        self.vertices.len() as i64 - self.edge_count() as i64 + self.face_count() as i64
    }

    /// The centroid of face `f`'s corners.
    pub fn face_centroid(&self, f: usize) -> [f64; 3] {
        let face = self.face(f);
        let mut c = [0.0; 3];
        for &v in face {
            let p = self.vertices[v as usize];
            for d in 0..3 {
                c[d] += p[d];
            }
        }
        c.map(|x| x / face.len() as f64)
    }

    /// Fan triangulation of every face, counter-clockwise like the faces.
    pub fn triangles(&self) -> Vec<[u32; 3]> {
        let mut out = Vec::with_capacity(self.corners.len().saturating_sub(2 * self.face_count()));
        for face in self.faces() {
            for k in 1..face.len() - 1 {
                out.push([face[0], face[k], face[k + 1]]);
            }
        }
        out
    }

    /// Quads and triangles as they are; larger faces split into a fan of triangles about their
    /// first corner (buffers for renderers).
    pub fn quads_and_triangles(&self) -> (Vec<[u32; 4]>, Vec<[u32; 3]>) {
        let (mut quads, mut tris) = (Vec::new(), Vec::new());
        for face in self.faces() {
            match face.len() {
                4 => quads.push([face[0], face[1], face[2], face[3]]),
                _ => {
                    for k in 1..face.len() - 1 {
                        tris.push([face[0], face[k], face[k + 1]]);
                    }
                }
            }
        }
        (quads, tris)
    }

    /// Reverses every face's winding (the surface faces the other way).
    pub fn reverse_winding(&mut self) {
        self.reverse_faces(|_| true);
    }

    /// Reverses the corner order of the faces `which` picks (whole connected pieces, or the
    /// windings stop agreeing).
    pub(crate) fn reverse_faces(&mut self, which: impl Fn(&[u32]) -> bool) {
        for f in 0..self.face_count() {
            let r = self.face_range(f);
            let face = &mut self.corners[r];
            if which(face) {
                // The first corner stays first: the fan from it, which the orientation was
                // decided on and which most readers triangulate by, is turned over as it is.
                face[1..].reverse();
            }
        }
        // Built again when next asked for.
        self.conn = OnceLock::new();
    }
}

/// Index ranges, face sizes, repeated corners, finite coordinates, unused vertices.
fn validate_faces(
    vertices: &[[f64; 3]],
    face_start: &[u32],
    corners: &[u32],
    names: Names<'_>,
) -> Result<(), SchemeError> {
    if vertices.len() >= NONE as usize {
        return Err(invalid(format!(
            "the mesh has {} vertices, more than the {} supported",
            vertices.len(),
            NONE - 1
        )));
    }
    if let Some(i) = vertices
        .iter()
        .position(|p| p.iter().any(|c| !c.is_finite()))
    {
        return Err(invalid(format!(
            "vertex {} of the mesh is not finite",
            (names.vertex)(i as u32)
        )));
    }
    if face_start.len() < 2 {
        return Err(invalid("the mesh has no faces".to_owned()));
    }
    if face_start.first() != Some(&0)
        || face_start.last().map(|&l| l as usize) != Some(corners.len())
    {
        return Err(invalid(format!(
            "the face starts must run from 0 to the number of corners ({}), one more than there \
             are faces: got {} starts from {} to {}",
            corners.len(),
            face_start.len(),
            face_start.first().copied().unwrap_or(0),
            face_start.last().copied().unwrap_or(0)
        )));
    }
    // The last face that used each vertex (NONE: none yet), which finds a vertex used twice by
    // one face in one pass, however many corners the face has.
    let mut last_face = vec![NONE; vertices.len()];
    for (f, w) in face_start.windows(2).enumerate() {
        if w[1] < w[0] {
            return Err(invalid(format!(
                "the face starts must not decrease: face {} starts at {} after {}",
                f + 2,
                w[1],
                w[0]
            )));
        }
        let face = &corners[w[0] as usize..w[1] as usize];
        if face.len() < 3 {
            return Err(invalid(format!(
                "face {} has {} corners; a face needs at least 3",
                (names.face)(f as u32),
                face.len()
            )));
        }
        for &v in face {
            if v as usize >= vertices.len() {
                return Err(invalid(format!(
                    "face {} uses vertex {}, but the mesh has {} vertices",
                    (names.face)(f as u32),
                    v as u64 + 1,
                    vertices.len()
                )));
            }
            if last_face[v as usize] == f as u32 {
                return Err(invalid(format!(
                    "face {} is degenerate: it uses vertex {} twice",
                    (names.face)(f as u32),
                    (names.vertex)(v)
                )));
            }
            last_face[v as usize] = f as u32;
        }
    }
    if let Some(v) = last_face.iter().position(|&u| u == NONE) {
        let count = last_face.iter().filter(|&&u| u == NONE).count();
        return Err(invalid(format!(
            "vertex {} is isolated: no face uses it{}",
            (names.vertex)(v as u32),
            isolated_count(count)
        )));
    }
    Ok(())
}

/// Refuses an interior vertex of only two faces: the split would make its vertex face a face of
/// two sides (a polygon mesh has none). Two faces that repeat each other (a "pillow") have only
/// such vertices, and are named as that.
fn check_two_face_vertices(
    face_start: &[u32],
    corners: &[u32],
    conn: &Connectivity,
    names: Names<'_>,
) -> Result<(), SchemeError> {
    for (v, &start) in conn.vertex_out.iter().enumerate() {
        let t = conn.twin[prev_corner(face_start, &conn.face_of, start) as usize];
        if t == NONE || t == start {
            continue;
        }
        // Closed after two faces: the second face's half-edge leads back to the first.
        if conn.twin[prev_corner(face_start, &conn.face_of, t) as usize] != start {
            continue;
        }
        let (f, g) = (conn.face_of[start as usize], conn.face_of[t as usize]);
        let (f, g) = (f.min(g), f.max(g));
        let sorted = |f: u32| {
            let mut c = corners
                [face_start[f as usize] as usize..face_start[f as usize + 1] as usize]
                .to_vec();
            c.sort_unstable();
            c
        };
        let (a, b) = ((names.face)(f), (names.face)(g));
        return Err(invalid(if sorted(f) == sorted(g) {
            format!("faces {a} and {b} have the same corners: a mesh has each face once")
        } else {
            format!(
                "vertex {} is inside the mesh with only two faces about it (faces {a} and {b}): the \
                 split would make a face of two sides there; remove the vertex (join its two edges) \
                 first",
                (names.vertex)(v as u32)
            )
        }));
    }
    Ok(())
}

/// After "no face uses it": how many vertices are isolated, if more than the one named.
fn isolated_count(count: usize) -> String {
    if count > 1 {
        format!(" ({count} such vertices in all)")
    } else {
        String::new()
    }
}

/// Makes the winding of adjacent faces agree (flipping whole components of faces as needed);
/// fails on edges of more than two faces and on non-orientable meshes.
///
/// The corners are bucketed by the lower vertex of their edge (a counting sort), so that the
/// uses of one edge meet in one small bucket; the first bad edge in the order of its vertices
/// is the one reported.
fn orient_faces(
    vertex_count: usize,
    face_start: &[u32],
    corners: &mut [u32],
    names: Names<'_>,
) -> Result<(), SchemeError> {
    let n = corners.len();
    let faces = face_start.len() - 1;
    let face_of = faces_of_corners(face_start, n)?;
    // The edge of corner `c`, from its vertex to the next corner's.
    let edge = |c: usize| {
        let after = next_corner(face_start, &face_of, c as u32);
        (corners[c], corners[after as usize])
    };
    let mut start = vec![0u32; vertex_count + 1];
    for c in 0..n {
        let (a, b) = edge(c);
        start[a.min(b) as usize + 1] += 1;
    }
    for v in 0..vertex_count {
        start[v + 1] += start[v];
    }
    let mut fill = start.clone();
    let mut bucket = vec![0u32; n];
    for c in 0..n {
        let (a, b) = edge(c);
        let low = a.min(b) as usize;
        bucket[fill[low] as usize] = c as u32;
        fill[low] += 1;
    }
    // The other corner on each corner's edge (NONE on the boundary).
    let mut partner = vec![NONE; n];
    for v in 0..vertex_count {
        let uses = &mut bucket[start[v] as usize..start[v + 1] as usize];
        let high = |c: u32| {
            let (a, b) = edge(c as usize);
            a.max(b)
        };
        uses.sort_unstable_by_key(|&c| (high(c), face_of[c as usize]));
        for group in uses.chunk_by(|&c, &d| high(c) == high(d)) {
            let edge = || {
                let (a, b) = ((names.vertex)(v as u32), (names.vertex)(high(group[0])));
                format!("the edge between vertices {a} and {b}")
            };
            if group.len() > 2 {
                // A face given twice (a duplicate left in place) is named as that: on a closed
                // mesh its edges are the ones shared three times.
                let sorted = |f: u32| {
                    let mut c = corners
                        [face_start[f as usize] as usize..face_start[f as usize + 1] as usize]
                        .to_vec();
                    c.sort_unstable();
                    c
                };
                let faces: Vec<u32> = group.iter().map(|&c| face_of[c as usize]).collect();
                for (i, &f) in faces.iter().enumerate() {
                    if let Some(&g) = faces[i + 1..].iter().find(|&&g| sorted(g) == sorted(f)) {
                        let (f, g) = (f.min(g), f.max(g));
                        return Err(invalid(format!(
                            "faces {} and {} have the same corners: a mesh has each face once",
                            (names.face)(f),
                            (names.face)(g)
                        )));
                    }
                }
                return Err(invalid(format!(
                    "the mesh is non-manifold: {} is shared by {} faces (at most 2)",
                    edge(),
                    group.len()
                )));
            }
            if let [c, d] = *group {
                if face_of[c as usize] == face_of[d as usize] {
                    return Err(invalid(format!(
                        "the mesh is non-manifold: face {} uses {} twice",
                        (names.face)(face_of[c as usize]),
                        edge()
                    )));
                }
                partner[c as usize] = d;
                partner[d as usize] = c;
            }
        }
    }
    let mut flip: Vec<Option<bool>> = vec![None; faces];
    let mut stack = Vec::new();
    for seed in 0..faces {
        if flip[seed].is_some() {
            continue;
        }
        flip[seed] = Some(false);
        stack.push(seed);
        while let Some(f) = stack.pop() {
            let ff = flip[f].unwrap_or(false);
            let range = face_start[f] as usize..face_start[f + 1] as usize;
            for (c, &d) in range.clone().zip(&partner[range]) {
                if d == NONE {
                    continue;
                }
                let g = face_of[d as usize] as usize;
                // Same direction on a shared edge: one of the two must turn over.
                let same = edge(c) == edge(d as usize);
                let want = ff ^ same;
                match flip[g] {
                    None => {
                        flip[g] = Some(want);
                        stack.push(g);
                    }
                    Some(have) if have != want => {
                        return Err(invalid(format!(
                            "the mesh is not orientable: faces {} and {} cannot wind the same way",
                            (names.face)(f as u32),
                            (names.face)(g as u32)
                        )));
                    }
                    Some(_) => {}
                }
            }
        }
    }
    for (f, w) in face_start.windows(2).enumerate() {
        if flip[f] == Some(true) {
            corners[w[0] as usize..w[1] as usize].reverse();
        }
    }
    Ok(())
}

impl Connectivity {
    /// Every face on its own (every edge a boundary edge): what is left of a connectivity that
    /// could not be built.
    fn unglued(face_start: &[u32], vertex_count: usize) -> Self {
        let n = face_start.last().map_or(0, |&l| l as usize);
        let mut face_of = vec![0u32; n];
        for (f, w) in face_start.windows(2).enumerate() {
            face_of[w[0] as usize..w[1] as usize].fill(f as u32);
        }
        Connectivity {
            face_of,
            twin: vec![NONE; n],
            vertex_out: vec![0; vertex_count],
        }
    }

    /// Builds the half-edges of consistently wound faces; fails on non-manifold vertices.
    pub(crate) fn build(
        vertex_count: usize,
        face_start: &[u32],
        corners: &[u32],
        names: Names<'_>,
    ) -> Result<Self, SchemeError> {
        let n = corners.len();
        let face_of = faces_of_corners(face_start, n)?;
        let next = |c: usize| next_corner(face_start, &face_of, c as u32) as usize;
        // Outgoing half-edges of each vertex (CSR), to find twins by their reverse.
        let mut start = vec![0u32; vertex_count + 1];
        for &v in corners {
            start[v as usize + 1] += 1;
        }
        for v in 0..vertex_count {
            start[v + 1] += start[v];
        }
        let mut fill = start.clone();
        let mut outgoing = vec![0u32; n];
        for (c, &v) in corners.iter().enumerate() {
            outgoing[fill[v as usize] as usize] = c as u32;
            fill[v as usize] += 1;
        }
        let mut twin = vec![NONE; n];
        for c in 0..n {
            let (a, b) = (corners[c], corners[next(c)]);
            for &h in &outgoing[start[b as usize] as usize..start[b as usize + 1] as usize] {
                if corners[next(h as usize)] == a {
                    if twin[c] != NONE {
                        return Err(invalid(format!(
                            "the mesh is non-manifold at the edge between vertices {} and {}",
                            (names.vertex)(a),
                            (names.vertex)(b)
                        )));
                    }
                    twin[c] = h;
                }
            }
        }
        let prev = |c: usize| prev_corner(face_start, &face_of, c as u32) as usize;
        let mut vertex_out = vec![NONE; vertex_count];
        for v in 0..vertex_count {
            let out = &outgoing[start[v] as usize..start[v + 1] as usize];
            // The fan starts at the outgoing half-edge that nothing precedes clockwise.
            let first = out
                .iter()
                .copied()
                .find(|&h| twin[h as usize] == NONE)
                .unwrap_or(out[0]);
            let mut count = 0;
            let mut h = first;
            loop {
                count += 1;
                let t = twin[prev(h as usize)];
                if t == NONE || t == first || count > out.len() {
                    break;
                }
                h = t;
            }
            let boundary_edges = out.iter().filter(|&&h| twin[h as usize] == NONE).count();
            if count != out.len() || boundary_edges > 1 {
                return Err(invalid(format!(
                    "the mesh is non-manifold at vertex {}: its faces form more than one fan",
                    (names.vertex)(v as u32)
                )));
            }
            vertex_out[v] = first;
        }
        Ok(Connectivity {
            face_of,
            twin,
            vertex_out,
        })
    }
}

#[cfg(test)]
mod tests;
