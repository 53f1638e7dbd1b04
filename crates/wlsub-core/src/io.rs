//! File formats: point CSV in, CSV / OBJ / JSON out. Readers take any `Read`, writers any
//! `Write`; [`write_atomic`] puts a file in place only when it is complete.
//!
//! CSV: one point per line, 2 or 3 comma-separated numbers; `#` starts a comment; one header
//! line (a first line with no numeric field) is allowed, and a UTF-8 byte order mark is skipped.
//! Lines are at most [`MAX_LINE_BYTES`] bytes and files at most [`MAX_FILE_BYTES`]. A surface is
//! its grid, row-major.

use std::fs;
use std::io::{self, BufRead, BufReader, Read, Write};
use std::path::Path;

use thiserror::Error;

use crate::error::quote;
use crate::surface::{Net, SurfaceMesh};

/// The longest line the CSV reader accepts, in bytes.
pub const MAX_LINE_BYTES: usize = 64 * 1024;

/// The largest file the CSV reader accepts, in bytes (256 MiB, some 5 million points).
pub const MAX_FILE_BYTES: u64 = 256 * 1024 * 1024;

/// Why a file could not be read.
#[derive(Debug, Error)]
pub enum ReadError {
    /// The underlying reader failed.
    #[error("cannot read: {0}")]
    Io(io::Error),
    /// A line is malformed.
    #[error("line {line}: {message}")]
    Malformed {
        /// 1-based line number.
        line: usize,
        /// What is wrong.
        message: String,
    },
    /// The file is longer than the limit ([`MAX_FILE_BYTES`] by default).
    #[error("the file is larger than {limit} bytes, the limit of the CSV reader")]
    TooLarge {
        /// The limit in bytes.
        limit: u64,
    },
    /// The file is in another format.
    #[error("{0}")]
    NotCsv(String),
    /// No points at all.
    #[error("the file has no points")]
    Empty,
}

/// Points read from CSV: all of one dimension, 2 or 3.
#[derive(Clone, Debug, PartialEq)]
pub struct PointTable {
    /// 2 or 3.
    pub dimension: usize,
    /// The points; 2D points have `z = 0`.
    pub points: Vec<[f64; 3]>,
}

impl PointTable {
    /// The points as 2D (drops `z`).
    pub fn points_2d(&self) -> Vec<[f64; 2]> {
        self.points.iter().map(|p| [p[0], p[1]]).collect()
    }
}

/// One CSV field as a number, or why it is not one.
fn parse_field(field: &str) -> Result<f64, String> {
    if field.is_empty() {
        return Err("a field is empty".to_owned());
    }
    match field.parse::<f64>() {
        Ok(v) if v.is_finite() => Ok(v),
        Ok(v) => {
            let word = field.trim_start_matches(['+', '-']).to_ascii_lowercase();
            if v.is_nan() || word.starts_with("inf") {
                Err(format!("{} is not a finite number", quote(field)))
            } else {
                Err(format!(
                    "{} is out of the range of f64 numbers (magnitude at most {:e})",
                    quote(field),
                    f64::MAX
                ))
            }
        }
        Err(_) => {
            let words: Vec<&str> = field.split_whitespace().collect();
            if words.len() > 1 && words.iter().all(|w| w.parse::<f64>().is_ok()) {
                Err(format!(
                    "{} holds several numbers: separate them with commas",
                    quote(field)
                ))
            } else {
                Err(format!("{} is not a number", quote(field)))
            }
        }
    }
}

/// Reads the next line into `buf` (without its line end); `Ok(false)` at the end of the input.
fn next_line<R: BufRead>(
    reader: &mut R,
    buf: &mut Vec<u8>,
    line_no: usize,
    total: &mut u64,
    limits: &CsvLimits,
) -> Result<bool, ReadError> {
    buf.clear();
    let n = reader
        .by_ref()
        .take(limits.line_bytes as u64 + 1)
        .read_until(b'\n', buf)
        .map_err(ReadError::Io)?;
    if n == 0 {
        return Ok(false);
    }
    *total += n as u64;
    if *total > limits.file_bytes {
        return Err(ReadError::TooLarge {
            limit: limits.file_bytes,
        });
    }
    if buf.last() == Some(&b'\n') {
        buf.pop();
    } else if n > limits.line_bytes {
        return Err(ReadError::Malformed {
            line: line_no,
            message: format!(
                "the line is longer than {} bytes (a CSV point file has short lines)",
                limits.line_bytes
            ),
        });
    }
    if buf.last() == Some(&b'\r') {
        buf.pop();
    }
    Ok(true)
}

/// The size limits of the CSV reader.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct CsvLimits {
    /// The longest line, in bytes (default [`MAX_LINE_BYTES`]).
    pub line_bytes: usize,
    /// The largest file, in bytes (default [`MAX_FILE_BYTES`]).
    pub file_bytes: u64,
}

impl Default for CsvLimits {
    fn default() -> Self {
        CsvLimits {
            line_bytes: MAX_LINE_BYTES,
            file_bytes: MAX_FILE_BYTES,
        }
    }
}

/// Reads point CSV.
pub fn read_points_csv<R: Read>(reader: R) -> Result<PointTable, ReadError> {
    read_points_csv_with(reader, &CsvLimits::default())
}

/// Reads point CSV within `limits`.
pub fn read_points_csv_with<R: Read>(
    reader: R,
    limits: &CsvLimits,
) -> Result<PointTable, ReadError> {
    let mut reader = BufReader::new(reader);
    let mut points = Vec::new();
    let mut dimension = None;
    let mut first_content = true;
    let mut buf = Vec::new();
    let mut total = 0u64;
    let mut line_no = 0;
    while next_line(&mut reader, &mut buf, line_no + 1, &mut total, limits)? {
        line_no += 1;
        let malformed = |message: String| ReadError::Malformed {
            line: line_no,
            message,
        };
        let mut line =
            std::str::from_utf8(&buf).map_err(|_| malformed("not valid UTF-8 text".to_owned()))?;
        if line_no == 1 {
            line = line.strip_prefix('\u{feff}').unwrap_or(line);
        }
        let content = line.split('#').next().unwrap_or("").trim();
        if content.is_empty() {
            continue;
        }
        if first_content && (content.starts_with('{') || content.starts_with('[')) {
            return Err(ReadError::NotCsv(
                "this is JSON, not CSV: give one point per line, 2 or 3 comma-separated numbers"
                    .to_owned(),
            ));
        }
        let fields: Vec<&str> = content.split(',').map(str::trim).collect();
        let parsed: Vec<Result<f64, String>> = fields.iter().map(|f| parse_field(f)).collect();
        // A header has no numeric field (nor one of space-separated numbers).
        let header = first_content
            && fields.iter().all(|f| {
                !f.is_empty()
                    && f.parse::<f64>().is_err()
                    && !f.split_whitespace().all(|w| w.parse::<f64>().is_ok())
            });
        first_content = false;
        if header {
            continue;
        }
        let values = parsed
            .into_iter()
            .collect::<Result<Vec<f64>, String>>()
            .map_err(malformed)?;
        if !(2..=3).contains(&values.len()) {
            return Err(malformed(format!(
                "expected 2 or 3 numbers, found {}",
                values.len()
            )));
        }
        match dimension {
            None => dimension = Some(values.len()),
            Some(d) if d != values.len() => {
                return Err(malformed(format!(
                    "this row has {} numbers but the rows before it have {d}",
                    values.len()
                )));
            }
            _ => {}
        }
        points.push([values[0], values[1], values.get(2).copied().unwrap_or(0.0)]);
    }
    match dimension {
        Some(dimension) => Ok(PointTable { dimension, points }),
        None => Err(ReadError::Empty),
    }
}

/// Writes points as CSV with full `f64` precision (shortest round-trip form).
pub fn write_points_csv<W: Write>(
    mut w: W,
    points: &[[f64; 3]],
    dimension: usize,
) -> io::Result<()> {
    for p in points {
        if dimension == 2 {
            writeln!(w, "{},{}", p[0], p[1])?;
        } else {
            writeln!(w, "{},{},{}", p[0], p[1], p[2])?;
        }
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
    writeln!(w, "# wlsub refined curve, {} points", points.len())?;
    writeln!(w, "o {name}")?;
    for p in points {
        writeln!(w, "v {} {} {}", p[0], p[1], p[2])?;
    }
    if !points.is_empty() {
        write!(w, "l")?;
        for i in 1..=points.len() {
            write!(w, " {i}")?;
        }
        if closed && points.len() > 2 {
            write!(w, " 1")?;
        }
        writeln!(w)?;
    }
    Ok(())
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
    for p in &mesh.positions {
        writeln!(w, "v {} {} {}", p[0], p[1], p[2])?;
    }
    for n in &mesh.normals {
        writeln!(w, "vn {} {} {}", n[0], n[1], n[2])?;
    }
    for q in mesh.quads() {
        let [a, b, c, d] = q.map(|i| i as usize + first_vertex);
        writeln!(w, "f {a}//{a} {b}//{b} {c}//{c} {d}//{d}")?;
    }
    Ok(())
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
    for p in &net.points {
        writeln!(w, "v {} {} {}", p[0], p[1], p[2])?;
    }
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

/// Writes a file atomically: the content goes to a temporary file beside `path`, which is
/// flushed to disk and then renamed over `path`. On failure `path` is untouched.
pub fn write_atomic<F>(path: &Path, write: F) -> io::Result<()>
where
    F: FnOnce(&mut dyn Write) -> io::Result<()>,
{
    let dir = match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d.to_path_buf(),
        _ => std::path::PathBuf::from("."),
    };
    let file_name = path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_else(|| "output".to_owned());
    let tmp = dir.join(format!(".{file_name}.{}.tmp", std::process::id()));
    let result = (|| {
        let file = fs::File::create(&tmp)?;
        let mut buffered = io::BufWriter::new(file);
        write(&mut buffered)?;
        let file = buffered.into_inner().map_err(|e| e.into_error())?;
        file.sync_all()?;
        fs::rename(&tmp, path)
    })();
    if result.is_err() {
        let _ = fs::remove_file(&tmp);
    }
    result
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reads_header_comments_and_dimensions() {
        let csv = "x,y\n# a comment\n1,2\n3.5, 4 # trailing\n\n-1e-3,5\n";
        let t = read_points_csv(csv.as_bytes()).expect("csv");
        assert_eq!(t.dimension, 2);
        assert_eq!(
            t.points,
            vec![[1.0, 2.0, 0.0], [3.5, 4.0, 0.0], [-1e-3, 5.0, 0.0]]
        );
    }

    #[test]
    fn reports_line_numbers() {
        let e = read_points_csv("1,2\n3,x\n".as_bytes())
            .err()
            .map(|e| e.to_string());
        assert_eq!(e.as_deref(), Some("line 2: 'x' is not a number"));
        let e = read_points_csv("1,2\n3,4,5\n".as_bytes())
            .err()
            .map(|e| e.to_string());
        assert_eq!(
            e.as_deref(),
            Some("line 2: this row has 3 numbers but the rows before it have 2")
        );
        let e = read_points_csv("1,2\nnan,4\n".as_bytes())
            .err()
            .map(|e| e.to_string());
        assert_eq!(e.as_deref(), Some("line 2: 'nan' is not a finite number"));
        assert!(matches!(
            read_points_csv("# nothing\n".as_bytes()),
            Err(ReadError::Empty)
        ));
        assert!(read_points_csv("a,b\nc,d\n".as_bytes()).is_err());
    }

    #[test]
    fn csv_round_trips_full_precision() {
        let pts = [[0.1 + 0.2, 1.0 / 3.0, 0.0]];
        let mut buf = Vec::new();
        write_points_csv(&mut buf, &pts, 2).expect("write");
        let t = read_points_csv(buf.as_slice()).expect("read");
        assert_eq!(t.points, pts.to_vec());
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

    #[test]
    fn atomic_write_leaves_old_file_on_failure() {
        let dir = std::env::temp_dir().join(format!("wlsub-atomic-{}", std::process::id()));
        fs::create_dir_all(&dir).expect("dir");
        let path = dir.join("keep.txt");
        fs::write(&path, "old").expect("seed");
        let r = write_atomic(&path, |w| {
            w.write_all(b"partial")?;
            Err(io::Error::other("disk full"))
        });
        assert!(r.is_err());
        assert_eq!(fs::read_to_string(&path).expect("read"), "old");
        write_atomic(&path, |w| w.write_all(b"new")).expect("write");
        assert_eq!(fs::read_to_string(&path).expect("read"), "new");
        let _ = fs::remove_dir_all(&dir);
    }
}
