//! Writers of refined points: CSV, OBJ and JSON, streamed straight from the refined buffers
//! (nothing is collected or copied on the way), and [`write_atomic`], which puts a file in place
//! only when it is complete.
//!
//! Every writer refuses a non-finite number ([`io::ErrorKind::InvalidData`]) rather than write
//! `NaN`, `inf` or `null`; under [`write_atomic`] that leaves the old file untouched.

use std::fs::{self, File};
use std::io::{self, BufWriter, Write};
use std::path::{Path, PathBuf};
use std::sync::{Mutex, MutexGuard, PoisonError};
use std::time::Duration;

use rayon::prelude::*;
use serde::Serialize;
use serde::ser::{SerializeStruct, Serializer};

use crate::surface::{Net, SurfaceMesh};

/// The start of the name of every temporary file [`write_atomic`] makes.
pub const TEMP_PREFIX: &str = ".wlsub-tmp-";
/// The end of the name of every temporary file [`write_atomic`] makes.
pub const TEMP_SUFFIX: &str = ".tmp";
/// A temporary file of ours not written to for this long is left over from a killed run, and
/// the next [`write_atomic`] into its directory removes it.
pub const STALE_AFTER: Duration = Duration::from_secs(10 * 60);
/// At most this many bytes of the target's name go into the temporary name (for recognition;
/// the name stays far below `NAME_MAX` = 255 whatever the target's length).
const NAME_HINT_BYTES: usize = 32;
/// Random characters in the temporary name.
const RANDOM_CHARS: usize = 12;
/// The write buffer of [`write_atomic`].
const BUFFER_BYTES: usize = 1 << 16;

fn non_finite(index: usize) -> io::Error {
    io::Error::new(
        io::ErrorKind::InvalidData,
        format!("point {} is not finite; nothing is written", index + 1),
    )
}

fn check_finite<const D: usize>(index: usize, p: &[f64; D]) -> io::Result<()> {
    if p.iter().all(|c| c.is_finite()) {
        Ok(())
    } else {
        Err(non_finite(index))
    }
}

/// Lines formatted per task of [`write_lines`].
const LINES_PER_TASK: usize = 2048;

/// Writes `line(i, buf)` for `i` in `0..n` to `w`, in order. The lines are formatted into
/// buffers on the pool, two tasks of [`LINES_PER_TASK`] lines per thread at a time (so what is
/// held stays a few hundred kilobytes, whatever `n`), and each group is written in order when
/// it is done: the bytes of writing the lines one by one, in a fraction of the time (formatting
/// numbers is most of writing a file). Returns the first error by `i`.
pub(crate) fn write_lines<W: Write + ?Sized>(
    w: &mut W,
    n: usize,
    line: impl Fn(usize, &mut Vec<u8>) -> io::Result<()> + Sync,
) -> io::Result<()> {
    let tasks = 2 * rayon::current_num_threads().max(1);
    let mut buffers = vec![Vec::new(); tasks.min(n.div_ceil(LINES_PER_TASK))];
    let group = tasks * LINES_PER_TASK;
    for start in (0..n).step_by(group) {
        let end = start.saturating_add(group).min(n);
        let done: Vec<io::Result<()>> = buffers
            .par_iter_mut()
            .enumerate()
            .map(|(k, buf)| {
                buf.clear();
                let first = start + k * LINES_PER_TASK;
                (first..(first + LINES_PER_TASK).min(end)).try_for_each(|i| line(i, buf))
            })
            .collect();
        for (buf, result) in buffers.iter().zip(done) {
            result?;
            w.write_all(buf)?;
        }
    }
    Ok(())
}

/// The index of the first point with a non-finite coordinate, if any.
pub fn first_non_finite<const D: usize>(points: &[[f64; D]]) -> Option<usize> {
    points.iter().position(|p| p.iter().any(|c| !c.is_finite()))
}

/// Writes `D`-dimensional points as CSV, one point per line, with full `f64` precision (the
/// shortest form that reads back to the same number).
pub fn write_csv<W: Write + ?Sized, const D: usize>(
    w: &mut W,
    points: &[[f64; D]],
) -> io::Result<()> {
    write_lines(w, points.len(), |i, buf| {
        let p = &points[i];
        check_finite(i, p)?;
        let mut sep = "";
        for c in p {
            write!(buf, "{sep}{}", Num(*c))?;
            sep = ",";
        }
        writeln!(buf)
    })
}

/// Writes points as CSV with one more column: a header `x,y[,z],NAME`, then each point and its
/// value, full `f64` precision.
pub fn write_csv_with_column<W: Write + ?Sized, const D: usize>(
    w: &mut W,
    points: &[[f64; D]],
    name: &str,
    column: &[f64],
) -> io::Result<()> {
    let axes = ["x", "y", "z"];
    writeln!(w, "{},{name}", axes[..D.min(3)].join(","))?;
    for (i, (p, v)) in points.iter().zip(column).enumerate() {
        check_finite(i, p)?;
        check_finite(i, &[*v])?;
        for c in p {
            write!(w, "{},", Num(*c))?;
        }
        writeln!(w, "{}", Num(*v))?;
    }
    Ok(())
}

/// Writes points as CSV with full `f64` precision: `x,y` when `dimension` is 2, else `x,y,z`.
pub fn write_points_csv<W: Write>(
    mut w: W,
    points: &[[f64; 3]],
    dimension: usize,
) -> io::Result<()> {
    if dimension == 2 {
        write_lines(&mut w, points.len(), |i, buf| {
            let p = &points[i];
            check_finite(i, p)?;
            writeln!(buf, "{},{}", Num(p[0]), Num(p[1]))
        })
    } else {
        write_csv(&mut w, points)
    }
}

/// `x y z` of a point of dimension `D` (2 or 3; `z = 0` in the plane).
fn write_xyz<W: Write + ?Sized, const D: usize>(w: &mut W, p: &[f64; D]) -> io::Result<()> {
    let c = |k: usize| p.get(k).copied().unwrap_or(0.0);
    write!(w, "{} {} {}", Num(c(0)), Num(c(1)), Num(c(2)))
}

/// Writes a curve of `D`-dimensional points as OBJ: its vertices (`z = 0` in the plane) and one
/// polyline `l` (closing back to the first vertex for a closed curve).
pub fn write_curve_obj_points<W: Write + ?Sized, const D: usize>(
    w: &mut W,
    name: &str,
    points: &[[f64; D]],
    closed: bool,
) -> io::Result<()> {
    let count = crate::error::counted(points.len() as u64, "point", "points");
    writeln!(w, "# wlsub refined curve, {count}")?;
    writeln!(w, "o {name}")?;
    write_lines(w, points.len(), |i, buf| {
        let p = &points[i];
        check_finite(i, p)?;
        write!(buf, "v ")?;
        write_xyz(buf, p)?;
        writeln!(buf)
    })?;
    // A polyline joins two vertices at least; a single point is a vertex alone.
    if points.len() > 1 {
        write!(w, "l")?;
        write_lines(w, points.len(), |i, buf| write!(buf, " {}", i + 1))?;
        if closed && points.len() > 2 {
            write!(w, " 1")?;
        }
        writeln!(w)?;
    }
    Ok(())
}

/// Writes a curve as OBJ: its vertices and one polyline `l` (closing back to the first vertex
/// for a closed curve).
pub fn write_curve_obj<W: Write>(
    mut w: W,
    name: &str,
    points: &[[f64; 3]],
    closed: bool,
) -> io::Result<()> {
    write_curve_obj_points(&mut w, name, points, closed)
}

/// The quads `[p(r,c), p(r+1,c), p(r+1,c+1), p(r,c+1)]` of a `rows × cols` grid, row-major
/// indices from 0, counter-clockwise about the normal (as [`SurfaceMesh::quads`], one at a time).
pub fn grid_quads(
    rows: usize,
    cols: usize,
    wrap_u: bool,
    wrap_v: bool,
) -> impl ExactSizeIterator<Item = [usize; 4]> + Clone {
    let (count, quad) = grid_quad(rows, cols, wrap_u, wrap_v);
    (0..count).map(quad)
}

/// The quads of a refined surface as [`SurfaceMesh::quads`] gives them (wound the other way
/// where it is [`SurfaceMesh::reversed`]), one at a time.
pub fn surface_quads(mesh: &SurfaceMesh) -> impl ExactSizeIterator<Item = [usize; 4]> + Clone {
    grid_quads(mesh.rows, mesh.cols, mesh.wrap_u, mesh.wrap_v).map(move |q| mesh.wound(q))
}

/// The number of quads of a `rows × cols` grid and quad `k` of [`grid_quads`].
fn grid_quad(
    rows: usize,
    cols: usize,
    wrap_u: bool,
    wrap_v: bool,
) -> (usize, impl Fn(usize) -> [usize; 4] + Clone + Sync) {
    let cells = |n: usize, wrap: bool| if wrap { n } else { n.saturating_sub(1) };
    let (r_cells, c_cells) = (cells(rows, wrap_u), cells(cols, wrap_v));
    let count = if rows == 0 || cols == 0 {
        0
    } else {
        r_cells.saturating_mul(c_cells)
    };
    let quad = move |k: usize| {
        let (r, c) = (k / c_cells, k % c_cells);
        let (r1, c1) = ((r + 1) % rows, (c + 1) % cols);
        [r * cols + c, r1 * cols + c, r1 * cols + c1, r * cols + c1]
    };
    (count, quad)
}

/// Writes a surface as OBJ: vertices row-major over the refined grid, unit normals, quad faces
/// `f v//vn`. `first_vertex` is the 1-based index of the first vertex (for several objects in
/// one file).
pub fn write_surface_obj<W: Write>(
    mut w: W,
    name: &str,
    mesh: &SurfaceMesh,
    first_vertex: usize,
) -> io::Result<()> {
    writeln!(w, "o {name}")?;
    write_vectors(&mut w, "v", &mesh.positions)?;
    write_vectors(&mut w, "vn", &mesh.normals)?;
    let (count, quad) = grid_quad(mesh.rows, mesh.cols, mesh.wrap_u, mesh.wrap_v);
    write_lines(&mut w, count, |k, buf| {
        let [a, b, c, d] = mesh.wound(quad(k).map(|i| i + first_vertex));
        writeln!(buf, "f {a}//{a} {b}//{b} {c}//{c} {d}//{d}")
    })
}

/// A coordinate as the files write it: the shortest digits that read back as the same `f64`
/// (Rust's `{}`), with an exponent from 1e21 up and below 1e-21, where plain digits run to
/// hundreds of zeros (1e300 is 301 characters plain, `1e300` with one).
#[derive(Clone, Copy, Debug)]
pub struct Num(pub f64);

impl std::fmt::Display for Num {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let a = self.0.abs();
        if a >= 1e21 || (a != 0.0 && a < 1e-21) {
            write!(f, "{:e}", self.0)
        } else {
            write!(f, "{}", self.0)
        }
    }
}

/// Writes one OBJ line `KEY x y z` per vector, refusing a non-finite one.
pub(crate) fn write_vectors<W: Write + ?Sized>(
    w: &mut W,
    key: &str,
    vectors: &[[f64; 3]],
) -> io::Result<()> {
    write_lines(w, vectors.len(), |i, buf| {
        let p = &vectors[i];
        check_finite(i, p)?;
        writeln!(buf, "{key} {} {} {}", Num(p[0]), Num(p[1]), Num(p[2]))
    })
}

/// Writes a control net as OBJ lines (its rows and columns, closed where the net wraps), for
/// export beside the surface. `first_vertex` is the 1-based index of its first vertex.
pub fn write_net_obj<W: Write>(
    mut w: W,
    name: &str,
    net: &Net,
    first_vertex: usize,
) -> io::Result<()> {
    writeln!(w, "o {name}")?;
    write_vectors(&mut w, "v", &net.points)?;
    let index = |r: usize, c: usize| r * net.cols + c + first_vertex;
    let line = |w: &mut W, ids: &mut dyn Iterator<Item = usize>| -> io::Result<()> {
        write!(w, "l")?;
        for i in ids {
            write!(w, " {i}")?;
        }
        writeln!(w)
    };
    for r in 0..net.rows {
        let close = net.wrap_v.then_some(index(r, 0));
        line(&mut w, &mut (0..net.cols).map(|c| index(r, c)).chain(close))?;
    }
    for c in 0..net.cols {
        let close = net.wrap_u.then_some(index(0, c));
        line(&mut w, &mut (0..net.rows).map(|r| index(r, c)).chain(close))?;
    }
    Ok(())
}

/// A point as a JSON array, refusing non-finite coordinates.
struct JsonPoint<'a, const D: usize>(&'a [f64; D]);

impl<const D: usize> Serialize for JsonPoint<'_, D> {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        if self.0.iter().any(|c| !c.is_finite()) {
            return Err(serde::ser::Error::custom("a point is not finite"));
        }
        s.collect_seq(self.0.iter())
    }
}

/// Points as a JSON array of arrays, serialized one by one.
struct JsonPoints<'a, const D: usize>(&'a [[f64; D]]);

impl<const D: usize> Serialize for JsonPoints<'_, D> {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.collect_seq(self.0.iter().map(JsonPoint))
    }
}

/// A grid's quads as a JSON array, generated one by one.
struct JsonQuads<'a>(&'a SurfaceMesh);

impl Serialize for JsonQuads<'_> {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.collect_seq(surface_quads(self.0))
    }
}

/// How a refined curve is described in its JSON file.
#[derive(Clone, Copy, Debug)]
pub struct CurveJson<'a> {
    /// Closed (cyclic) or open.
    pub closed: bool,
    /// Refinement steps made.
    pub levels: u32,
    /// The scheme, as [`crate::SchemeParams::describe`] says it.
    pub scheme: &'a str,
}

struct CurveDocument<'a, const D: usize> {
    about: CurveJson<'a>,
    points: &'a [[f64; D]],
    curvature: Option<&'a [f64]>,
}

impl<const D: usize> Serialize for CurveDocument<'_, D> {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        // Keys in sorted order, as a `serde_json::Value` object prints them.
        let mut st = s.serialize_struct("curve", 7)?;
        st.serialize_field("closed", &self.about.closed)?;
        if let Some(k) = self.curvature {
            st.serialize_field("curvature", k)?;
        }
        st.serialize_field("dimension", &D)?;
        st.serialize_field("kind", "curve")?;
        st.serialize_field("levels", &self.about.levels)?;
        st.serialize_field("points", &JsonPoints(self.points))?;
        st.serialize_field("scheme", self.about.scheme)?;
        st.end()
    }
}

struct SurfaceDocument<'a>(&'a SurfaceMesh);

impl Serialize for SurfaceDocument<'_> {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        let m = self.0;
        let mut st = s.serialize_struct("surface", 8)?;
        st.serialize_field("cols", &m.cols)?;
        st.serialize_field("kind", "surface")?;
        st.serialize_field("normals", &JsonPoints(&m.normals))?;
        st.serialize_field("positions", &JsonPoints(&m.positions))?;
        st.serialize_field("quads", &JsonQuads(m))?;
        st.serialize_field("rows", &m.rows)?;
        st.serialize_field("wrap_u", &m.wrap_u)?;
        st.serialize_field("wrap_v", &m.wrap_v)?;
        st.end()
    }
}

fn json_error(e: serde_json::Error) -> io::Error {
    if e.is_io() {
        io::Error::from(e)
    } else {
        io::Error::new(io::ErrorKind::InvalidData, e)
    }
}

/// Writes a refined curve as one line of JSON: `{"closed", "dimension", "kind": "curve",
/// "levels", "points": [[x, y], …], "scheme"}`, streamed point by point.
pub fn write_curve_json<W: Write + ?Sized, const D: usize>(
    w: &mut W,
    about: CurveJson<'_>,
    points: &[[f64; D]],
) -> io::Result<()> {
    write_curve_json_with(w, about, points, None)
}

/// [`write_curve_json`] with a `"curvature"` array beside the points when given.
pub fn write_curve_json_with<W: Write + ?Sized, const D: usize>(
    w: &mut W,
    about: CurveJson<'_>,
    points: &[[f64; D]],
    curvature: Option<&[f64]>,
) -> io::Result<()> {
    let doc = CurveDocument {
        about,
        points,
        curvature,
    };
    serde_json::to_writer(w, &doc).map_err(json_error)
}

/// Writes a refined surface as one line of JSON: `{"cols", "kind": "surface", "normals",
/// "positions", "quads", "rows", "wrap_u", "wrap_v"}`, streamed point by point.
pub fn write_surface_json<W: Write + ?Sized>(w: &mut W, mesh: &SurfaceMesh) -> io::Result<()> {
    serde_json::to_writer(w, &SurfaceDocument(mesh)).map_err(json_error)
}

/// Writes a file atomically: the content goes to a new temporary file beside `path`, which is
/// flushed to disk and renamed over `path`, and then the directory is flushed. On failure
/// `path` is untouched.
///
/// The temporary file is created exclusively under a random name ([`TEMP_PREFIX`], at most
/// 32 bytes of the target's name, random characters, [`TEMP_SUFFIX`]), so a file or symlink
/// planted at any name is never opened. A replaced regular file keeps its permissions and, as
/// far as this user may give them, its owner and group; a new
/// one gets the usual `0666` less the umask. Temporary files of ours left by killed runs in the
/// same directory (unchanged for [`STALE_AFTER`]) are removed.
///
/// What `path` names is kept as the shell's `>` keeps it: a symlink stays a link and the file
/// it leads to is replaced (atomically, beside that file); a device, named pipe or socket is
/// written to in place (so `/dev/null` stays a device, and a full `/dev/full` is an error);
/// a file without write permission (for anyone, or for this user) is refused and left as it
/// is. A path to the file this process's standard output or error is (`/dev/stdout`,
/// `/proc/self/fd/1`, or the file's own name) is written through that stream, where the
/// shell put it, instead of replacing the file under it (which would drop what the shell
/// writes before and after).
pub fn write_atomic<F>(path: &Path, write: F) -> io::Result<()>
where
    F: FnOnce(&mut dyn Write) -> io::Result<()>,
{
    if let Some(stream) = standard_stream_file(path) {
        return write_buffered(stream, write);
    }
    // The kernel follows `/proc`'s links to pipes and sockets (`/dev/stdout` into `| less`),
    // whose targets (`pipe:[…]`) name no path that could be followed by hand.
    if fs::metadata(path).is_ok_and(|m| is_special(&m)) {
        return write_in_place(path, write);
    }
    let path = &follow_links(path)?;
    let folder = |what: &str| {
        io::Error::new(
            io::ErrorKind::IsADirectory,
            format!("{what} a folder; name a file to write"),
        )
    };
    if path.as_os_str().as_encoded_bytes().ends_with(b"/") {
        return Err(folder("a name ending in / is"));
    }
    if let Ok(meta) = fs::metadata(path) {
        if is_special(&meta) {
            return write_in_place(path, write);
        }
        if meta.is_dir() {
            return Err(folder("that is"));
        }
        if meta.is_file() {
            check_writable(path, &meta)?;
        }
    }
    let dir = match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d.to_path_buf(),
        _ => PathBuf::from("."),
    };
    let prefix = format!("{TEMP_PREFIX}{}.", name_hint(path));
    let mut builder = tempfile::Builder::new();
    builder
        .prefix(&prefix)
        .suffix(TEMP_SUFFIX)
        .rand_bytes(RANDOM_CHARS);
    #[cfg(unix)]
    {
        use std::os::unix::fs::PermissionsExt;
        builder.permissions(fs::Permissions::from_mode(0o666));
    }
    let mut tmp = builder
        .tempfile_in(&dir)
        .map_err(|e| folder_error(&dir, e))?;
    if let Ok(old) = fs::symlink_metadata(path)
        && old.is_file()
    {
        keep_owner(tmp.as_file(), &old);
        tmp.as_file().set_permissions(old.permissions())?;
    }
    remove_stale_temps(&dir, tmp.path());
    let _live = LiveTemp::register(tmp.path());
    {
        let mut buffered = BufWriter::with_capacity(BUFFER_BYTES, tmp.as_file_mut());
        write(&mut buffered)?;
        buffered.flush()?;
    }
    tmp.as_file().sync_all()?;
    tmp.persist(path).map_err(|e| e.error)?;
    sync_dir(&dir)
}

/// Gives the new file the owner and group of the file it replaces, as far as this user may
/// (any user may give a file of theirs to a group they are in, only the superuser to another
/// user): a project shared with a group stays readable by it after a save. Set before the
/// permissions, which a change of owner may clear the set-id bits of.
#[cfg(unix)]
fn keep_owner(new: &fs::File, old: &fs::Metadata) {
    use std::os::unix::fs::MetadataExt;
    let Ok(now) = new.metadata() else { return };
    if (now.uid(), now.gid()) == (old.uid(), old.gid()) {
        return;
    }
    if std::os::unix::fs::fchown(new, Some(old.uid()), Some(old.gid())).is_err() {
        let _ = std::os::unix::fs::fchown(new, None, Some(old.gid()));
    }
}

#[cfg(not(unix))]
fn keep_owner(_: &fs::File, _: &fs::Metadata) {}

/// The temporary files [`write_atomic`] is writing now, for [`remove_live_temps`].
static LIVE_TEMPS: Mutex<Vec<PathBuf>> = Mutex::new(Vec::new());

fn live_temps() -> MutexGuard<'static, Vec<PathBuf>> {
    LIVE_TEMPS.lock().unwrap_or_else(PoisonError::into_inner)
}

/// A temporary file listed in [`LIVE_TEMPS`] while it lives (until it is renamed into place
/// or dropped).
struct LiveTemp(PathBuf);

impl LiveTemp {
    fn register(path: &Path) -> Self {
        live_temps().push(path.to_path_buf());
        LiveTemp(path.to_path_buf())
    }
}

impl Drop for LiveTemp {
    fn drop(&mut self) {
        let mut live = live_temps();
        if let Some(i) = live.iter().position(|p| *p == self.0) {
            live.swap_remove(i);
        }
    }
}

/// Removes the temporary files that [`write_atomic`] calls are writing at this moment and
/// returns how many it removed: what a process about to end on a signal (Ctrl-C) calls, since
/// ending skips the destructors that would remove them. The files being replaced are
/// untouched; a write that has already put its file in place has nothing left to remove.
pub fn remove_live_temps() -> usize {
    let live = std::mem::take(&mut *live_temps());
    live.iter().filter(|p| fs::remove_file(p).is_ok()).count()
}

/// Symbolic links followed from `path` to what they lead to (which need not exist yet), as
/// opening the path for writing would follow them.
fn follow_links(path: &Path) -> io::Result<PathBuf> {
    let mut p = path.to_path_buf();
    // As many links as Linux follows in one path.
    for _ in 0..40 {
        match fs::symlink_metadata(&p) {
            Ok(m) if m.file_type().is_symlink() => {
                let target = fs::read_link(&p)?;
                p = match p.parent() {
                    Some(dir) if target.is_relative() => dir.join(target),
                    _ => target,
                };
            }
            _ => return Ok(p),
        }
    }
    Err(io::Error::other(format!(
        "too many levels of symbolic links ({})",
        path.display()
    )))
}

/// A device, named pipe or socket: written to in place, never replaced.
#[cfg(unix)]
fn is_special(meta: &fs::Metadata) -> bool {
    use std::os::unix::fs::FileTypeExt;
    let t = meta.file_type();
    t.is_char_device() || t.is_block_device() || t.is_fifo() || t.is_socket()
}

#[cfg(not(unix))]
fn is_special(_: &fs::Metadata) -> bool {
    false
}

/// Whether `path` is a device, named pipe or socket, or the regular file this process's
/// standard output or error writes to: what [`write_atomic`] writes to as it is, whatever the
/// name says (`/dev/null`, `/dev/stdout`, a FIFO).
pub fn is_stream_target(path: &Path) -> bool {
    fs::metadata(path).is_ok_and(|m| is_special(&m)) || standard_stream_file(path).is_some()
}

/// A new handle of this process's standard output or error if `path` is the regular file it
/// writes to (the same device and inode), sharing its offset and append mode.
#[cfg(unix)]
fn standard_stream_file(path: &Path) -> Option<fs::File> {
    use std::os::fd::AsFd;
    use std::os::unix::fs::MetadataExt;
    let target = fs::metadata(path).ok().filter(fs::Metadata::is_file)?;
    let streams = [
        io::stdout().as_fd().try_clone_to_owned(),
        io::stderr().as_fd().try_clone_to_owned(),
    ];
    streams.into_iter().flatten().map(fs::File::from).find(|f| {
        f.metadata()
            .is_ok_and(|m| (m.dev(), m.ino()) == (target.dev(), target.ino()))
    })
}

#[cfg(not(unix))]
fn standard_stream_file(_: &Path) -> Option<fs::File> {
    None
}

/// Writes to a device or named pipe as it is (no temporary file can stand in for one).
fn write_in_place<F>(path: &Path, write: F) -> io::Result<()>
where
    F: FnOnce(&mut dyn Write) -> io::Result<()>,
{
    write_buffered(fs::OpenOptions::new().write(true).open(path)?, write)
}

/// `write` into `file` through a buffer, flushed.
fn write_buffered<F>(file: fs::File, write: F) -> io::Result<()>
where
    F: FnOnce(&mut dyn Write) -> io::Result<()>,
{
    let mut buffered = BufWriter::with_capacity(BUFFER_BYTES, file);
    write(&mut buffered)?;
    buffered.flush()
}

/// Refuses to replace a regular file that is marked read-only, or that this user may not
/// write (probed by opening it for writing, which changes nothing): a rename in a writable
/// folder would replace it where the shell's `>` is refused.
/// Whether [`write_atomic`] would be refused for an existing file at `path` (after its links)
/// because the file is read-only or not this user's to write: the reason, as the write gives
/// it, so that a save dialog can say so before it asks to replace the file.
pub fn replace_refused(path: &Path) -> Option<io::Error> {
    let path = follow_links(path).ok()?;
    let meta = fs::metadata(&path).ok()?;
    if !meta.is_file() {
        return None;
    }
    check_writable(&path, &meta).err()
}

fn check_writable(path: &Path, meta: &fs::Metadata) -> io::Result<()> {
    let refused = |why: &str| {
        io::Error::new(
            io::ErrorKind::PermissionDenied,
            format!(
                "{why} ({}); make it writable or choose another name",
                path.display()
            ),
        )
    };
    if meta.permissions().readonly() {
        return Err(refused("the file is read-only"));
    }
    match fs::OpenOptions::new().write(true).open(path) {
        Err(e) if e.kind() == io::ErrorKind::PermissionDenied => {
            Err(refused("no permission to write the file"))
        }
        _ => Ok(()),
    }
}

/// Why no temporary file could be made in `dir`, naming the folder: the temporary file's own
/// name, which the error carries, means nothing to whoever saves.
fn folder_error(dir: &Path, e: io::Error) -> io::Error {
    let why = match e.kind() {
        io::ErrorKind::NotFound if !dir.is_dir() => "the folder does not exist".to_owned(),
        // A folder whose file system makes no files (such as /proc).
        io::ErrorKind::NotFound => "the folder does not take new files".to_owned(),
        io::ErrorKind::NotADirectory => "it is not a folder".to_owned(),
        io::ErrorKind::PermissionDenied => "no permission to create files in the folder".to_owned(),
        io::ErrorKind::ReadOnlyFilesystem => "the folder is on a read-only file system".to_owned(),
        // The error beneath the temporary file's path (`tempfile` wraps it).
        _ => e
            .get_ref()
            .and_then(|inner| inner.source())
            .map_or_else(|| e.to_string(), ToString::to_string),
    };
    io::Error::new(e.kind(), format!("{why} ({})", dir.display()))
}

/// Up to [`NAME_HINT_BYTES`] bytes of the file name of `path`, letters, digits, `.`, `-`, `_`
/// (anything else becomes `_`).
fn name_hint(path: &Path) -> String {
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    name.chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || matches!(c, '.' | '-' | '_') {
                c
            } else {
                '_'
            }
        })
        .take(NAME_HINT_BYTES)
        .collect()
}

/// Whether `name` is one of [`write_atomic`]'s temporary names.
pub fn is_temp_name(name: &str) -> bool {
    name.len() > TEMP_PREFIX.len() + TEMP_SUFFIX.len() + RANDOM_CHARS
        && name.starts_with(TEMP_PREFIX)
        && name.ends_with(TEMP_SUFFIX)
}

/// Removes our temporary files in `dir` (regular files with our name pattern and the owner of
/// `ours`) that have not been written to for [`STALE_AFTER`]; a file another run is still
/// writing is newer than that. Failures are ignored: this is housekeeping.
fn remove_stale_temps(dir: &Path, ours: &Path) {
    let Ok(entries) = fs::read_dir(dir) else {
        return;
    };
    let owner = fs::symlink_metadata(ours).ok().map(|m| owner_of(&m));
    for entry in entries.flatten() {
        let name = entry.file_name();
        if !name.to_str().is_some_and(is_temp_name) || entry.path() == ours {
            continue;
        }
        let Ok(meta) = fs::symlink_metadata(entry.path()) else {
            continue;
        };
        let stale = meta
            .modified()
            .ok()
            .and_then(|t| t.elapsed().ok())
            .is_some_and(|age| age > STALE_AFTER);
        if meta.is_file() && stale && Some(owner_of(&meta)) == owner {
            let _ = fs::remove_file(entry.path());
        }
    }
}

#[cfg(unix)]
fn owner_of(meta: &fs::Metadata) -> u32 {
    use std::os::unix::fs::MetadataExt;
    meta.uid()
}

#[cfg(not(unix))]
fn owner_of(_: &fs::Metadata) -> u32 {
    0
}

/// Flushes the directory entry of a rename to disk (Unix; elsewhere the rename is enough).
fn sync_dir(dir: &Path) -> io::Result<()> {
    #[cfg(unix)]
    {
        match File::open(dir).and_then(|d| d.sync_all()) {
            // Some file systems cannot sync a directory; the rename itself has happened.
            Err(e)
                if matches!(
                    e.kind(),
                    io::ErrorKind::InvalidInput | io::ErrorKind::Unsupported
                ) =>
            {
                Ok(())
            }
            r => r,
        }
    }
    #[cfg(not(unix))]
    {
        let _ = dir;
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::io::read_points_csv;

    proptest::proptest! {
        /// Every finite number reads back to its bits, in at most 41 characters, and as plain
        /// digits (`{}`) from 1e-21 to 1e21.
        #[test]
        fn numbers_read_back_short(bits in proptest::prelude::any::<u64>()) {
            let x = f64::from_bits(bits);
            proptest::prop_assume!(x.is_finite());
            let text = Num(x).to_string();
            let back: f64 = text.parse().expect("a number");
            proptest::prop_assert_eq!(back.to_bits(), x.to_bits(), "{}", text);
            proptest::prop_assert!(text.len() <= 41, "{}", text);
            let a = x.abs();
            if a == 0.0 || (1e-21..1e21).contains(&a) {
                proptest::prop_assert_eq!(text, x.to_string());
            }
        }
    }

    #[test]
    fn exponents_start_at_1e21_and_below_1e_21() {
        assert_eq!(Num(1e300).to_string(), "1e300");
        assert_eq!(Num(-2.5e-300).to_string(), "-2.5e-300");
        assert_eq!(Num(1e21).to_string(), "1e21");
        assert_eq!(Num(9.99e20).to_string(), "999000000000000000000");
        assert_eq!(Num(1e-21).to_string(), "0.000000000000000000001");
        assert_eq!(Num(9.99e-22).to_string(), "9.99e-22");
        assert_eq!(Num(0.0).to_string(), "0");
        assert_eq!(Num(-0.0).to_string(), "-0");
        assert_eq!(
            Num(f64::MIN_POSITIVE / 4.0).to_string(),
            "5.562684646268003e-309"
        );
    }

    /// Outputs of many blocks of lines (formatted on the pool) have the bytes of writing the
    /// lines one by one, and the first non-finite point is the one named.
    #[test]
    fn long_outputs_are_written_line_by_line() {
        let mut rng = crate::sweep::testing::Rng::new(7);
        let mut points: Vec<[f64; 3]> = (0..10_007)
            .map(|i| {
                let scale = 10f64.powi(i % 41 - 20);
                std::array::from_fn(|_| rng.signed() * scale)
            })
            .collect();
        let mut csv = String::new();
        let mut obj = format!("# wlsub refined curve, {} points\no c\n", points.len());
        for p in &points {
            csv += &format!("{},{},{}\n", Num(p[0]), Num(p[1]), Num(p[2]));
            obj += &format!("v {} {} {}\n", Num(p[0]), Num(p[1]), Num(p[2]));
        }
        obj += "l";
        for i in 1..=points.len() {
            obj += &format!(" {i}");
        }
        obj += " 1\n";
        let write_both = || {
            let (mut csv, mut obj) = (Vec::new(), Vec::new());
            write_csv(&mut csv, &points).expect("csv");
            write_curve_obj_points(&mut obj, "c", &points, true).expect("obj");
            (csv, obj)
        };
        // On four threads (more tasks per group) and on the machine's own pool.
        for (got_csv, got_obj) in [
            crate::sweep::testing::pool().install(write_both),
            write_both(),
        ] {
            assert!(got_csv == csv.as_bytes(), "the CSV differs from its lines");
            assert!(got_obj == obj.as_bytes(), "the OBJ differs from its lines");
        }
        let mut got = Vec::new();
        write_csv::<_, 3>(&mut got, &[]).expect("empty");
        assert!(got.is_empty());
        points[9000][2] = f64::INFINITY;
        points[9500][0] = f64::NAN;
        let err = write_csv(&mut Vec::new(), &points).expect_err("inf");
        assert_eq!(
            err.to_string(),
            "point 9001 is not finite; nothing is written"
        );
    }

    #[test]
    fn csv_round_trips_full_precision() {
        let pts = [[0.1 + 0.2, 1.0 / 3.0, 0.0]];
        let mut buf = Vec::new();
        write_points_csv(&mut buf, &pts, 2).expect("write");
        let t = read_points_csv(buf.as_slice()).expect("read");
        assert_eq!(t.points, pts.to_vec());
        let mut two = Vec::new();
        write_csv(&mut two, &[[0.1 + 0.2, 1.0 / 3.0]]).expect("write");
        assert_eq!(two, buf);
    }

    #[test]
    fn writers_refuse_non_finite_points() {
        let pts = [[1.0, 2.0], [f64::INFINITY, 0.0]];
        let mut buf = Vec::new();
        let e = write_csv(&mut buf, &pts).err().map(|e| e.to_string());
        assert_eq!(
            e.as_deref(),
            Some("point 2 is not finite; nothing is written")
        );
        let mut buf = Vec::new();
        assert!(write_curve_obj_points(&mut buf, "c", &pts, false).is_err());
        let mut buf = Vec::new();
        let about = CurveJson {
            closed: false,
            levels: 1,
            scheme: "s",
        };
        assert!(write_curve_json(&mut buf, about, &pts).is_err());
        assert_eq!(first_non_finite(&pts), Some(1));
        assert_eq!(first_non_finite(&pts[..1]), None);
    }

    #[test]
    fn quads_match_the_mesh() {
        for (rows, cols, wu, wv) in [
            (3, 4, false, false),
            (3, 4, true, false),
            (2, 5, true, true),
        ] {
            let mesh = SurfaceMesh::from_grid(rows, cols, vec![[0.0; 3]; rows * cols], wu, wv);
            let streamed: Vec<[u32; 4]> = grid_quads(rows, cols, wu, wv)
                .map(|q| q.map(|i| i as u32))
                .collect();
            assert_eq!(streamed, mesh.quads());
        }
        // A closed 2×2 grid: 4 quads, the first p(0,0) p(1,0) p(1,1) p(0,1).
        let q: Vec<[usize; 4]> = grid_quads(2, 2, true, true).collect();
        assert_eq!(q.len(), 4);
        assert_eq!(q[0], [0, 2, 3, 1]);
        assert_eq!(q[3], [3, 1, 0, 2]);
        assert_eq!(grid_quads(0, 5, true, true).len(), 0);
    }

    #[test]
    fn net_lines_close_where_the_net_wraps() {
        let pts = vec![[0.0; 3]; 6];
        let net = Net::new(2, 3, pts, false, true).expect("net");
        let mut buf = Vec::new();
        write_net_obj(&mut buf, "net", &net, 1).expect("write");
        let text = String::from_utf8(buf).expect("utf-8");
        let lines: Vec<&str> = text.lines().filter(|l| l.starts_with('l')).collect();
        assert_eq!(
            lines,
            vec!["l 1 2 3 1", "l 4 5 6 4", "l 1 4", "l 2 5", "l 3 6"]
        );
    }

    /// Saving into a folder that is missing or is a file names the folder and why, not the
    /// temporary file that could not be made.
    #[test]
    fn saves_into_missing_folders_name_the_folder() {
        let dir = tempfile::tempdir().expect("dir");
        let missing = dir.path().join("no such folder");
        let e = write_atomic(&missing.join("out.obj"), |w| w.write_all(b"x"))
            .expect_err("missing folder");
        assert_eq!(e.kind(), io::ErrorKind::NotFound);
        let text = e.to_string();
        assert_eq!(
            text,
            format!("the folder does not exist ({})", missing.display())
        );
        let file = dir.path().join("a file");
        fs::write(&file, b"kept").expect("file");
        let e = write_atomic(&file.join("out.obj"), |w| w.write_all(b"x"))
            .expect_err("a file as the folder");
        assert_eq!(
            e.to_string(),
            format!("it is not a folder ({})", file.display())
        );
        assert_eq!(fs::read(&file).expect("read"), b"kept");
        // procfs exists but makes no regular files: not a missing folder.
        let proc = Path::new("/proc");
        if proc.is_dir() {
            let e = write_atomic(&proc.join("out.obj"), |w| w.write_all(b"x"))
                .expect_err("procfs takes no files");
            assert!(!e.to_string().contains("does not exist"), "{e}");
        }
    }

    /// A folder as the output (named as one, or found to be one) is refused as such, not
    /// with the rename's "Not a directory" or "Device or resource busy", and nothing is made.
    #[test]
    fn a_folder_as_the_output_is_refused_as_a_folder() {
        let dir = tempfile::tempdir().expect("dir");
        let sub = dir.path().join("sub");
        fs::create_dir(&sub).expect("sub");
        let slash = |p: &Path| PathBuf::from(format!("{}/", p.display()));
        for (path, why) in [
            (sub.clone(), "that is a folder; name a file to write"),
            (sub.join("."), "that is a folder; name a file to write"),
            (
                slash(&sub),
                "a name ending in / is a folder; name a file to write",
            ),
            (
                slash(&dir.path().join("new")),
                "a name ending in / is a folder; name a file to write",
            ),
        ] {
            let e = write_atomic(&path, |w| w.write_all(b"x")).expect_err("a folder");
            assert_eq!(e.to_string(), why, "{}", path.display());
        }
        assert_eq!(fs::read_dir(dir.path()).expect("list").count(), 1);
        assert_eq!(fs::read_dir(&sub).expect("list").count(), 0);
    }

    #[test]
    fn temp_names_are_recognised_and_short() {
        let long = "x".repeat(250);
        let hint = name_hint(Path::new(&long));
        assert_eq!(hint.len(), NAME_HINT_BYTES);
        let name = format!(
            "{TEMP_PREFIX}{hint}.{}{TEMP_SUFFIX}",
            "a".repeat(RANDOM_CHARS)
        );
        assert!(name.len() <= 255 && is_temp_name(&name));
        assert!(!is_temp_name(".wlsub-tmp-.tmp"));
        assert!(!is_temp_name("out.csv"));
        assert_eq!(name_hint(Path::new("d/a b é\r.csv")), "a_b___.csv");
    }
}
