//! File formats: point CSV in, CSV / OBJ / JSON out. Readers take any `Read`, writers any
//! `Write` (the writers live in [`crate::output`] and are re-exported here); [`write_atomic`]
//! puts a file in place only when it is complete.
//!
//! CSV: one point per line, 2 or 3 numbers separated by commas (fields may be quoted, as RFC
//! 4180 says), semicolons or tabs (where decimal commas are read as decimal points, as regional
//! spreadsheets write them) or spaces (`numpy.savetxt`, `.xyz` files), one separator per file
//! (see [`fields`]); `#` starts a comment; one header line (a first line with no number in it)
//! is allowed, and a UTF-8 byte order mark is skipped.
//! Lines are at most [`MAX_LINE_BYTES`] bytes and files at most [`MAX_FILE_BYTES`]. A surface is
//! its grid, row-major.

use std::io::{self, BufRead, BufReader, Read};

use thiserror::Error;

mod fields;
use fields::Separator;

pub use crate::output::{
    write_atomic, write_curve_obj, write_net_obj, write_points_csv, write_surface_obj,
};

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
    /// More points than [`CsvLimits::points`].
    #[error("line {line}: more than {limit} points, the most this run holds")]
    TooManyPoints {
        /// 1-based line number of the first point past the limit.
        line: usize,
        /// The limit.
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

/// Reads the next line into `buf` (without its line end); `Ok(false)` at the end of the input.
fn next_line<R: BufRead>(
    reader: &mut R,
    buf: &mut Vec<u8>,
    line_no: usize,
    total: &mut u64,
    limits: &CsvLimits,
) -> Result<bool, ReadError> {
    buf.clear();
    let (n, ended) = read_line_any_ending(reader, buf, limits.line_bytes + 1)?;
    if n == 0 {
        return Ok(false);
    }
    *total += n as u64;
    if *total > limits.file_bytes {
        return Err(ReadError::TooLarge {
            limit: limits.file_bytes,
        });
    }
    if !ended && n > limits.line_bytes {
        return Err(ReadError::Malformed {
            line: line_no,
            message: format!(
                "the line is longer than {} bytes (a CSV point file has short lines)",
                limits.line_bytes
            ),
        });
    }
    Ok(true)
}

/// Reads one line into `buf` without its ending, which may be `\n`, `\r\n` or a lone `\r`
/// (files of old Mac spreadsheets), reading at most `max` bytes of the line. Returns the bytes
/// consumed (the ending included) and whether the line ended within them.
fn read_line_any_ending<R: BufRead>(
    reader: &mut R,
    buf: &mut Vec<u8>,
    max: usize,
) -> Result<(usize, bool), ReadError> {
    let mut consumed = 0;
    loop {
        let chunk = match reader.fill_buf() {
            Ok(chunk) => chunk,
            Err(e) if e.kind() == std::io::ErrorKind::Interrupted => continue,
            Err(e) => return Err(ReadError::Io(e)),
        };
        if chunk.is_empty() {
            return Ok((consumed, false));
        }
        let room = max.saturating_sub(buf.len());
        if room == 0 {
            return Ok((consumed, false));
        }
        let chunk = &chunk[..chunk.len().min(room)];
        match chunk.iter().position(|&b| b == b'\n' || b == b'\r') {
            Some(i) => {
                let cr = chunk[i] == b'\r';
                buf.extend_from_slice(&chunk[..i]);
                reader.consume(i + 1);
                consumed += i + 1;
                if cr {
                    // `\r\n` is one ending.
                    let next = loop {
                        match reader.fill_buf() {
                            Ok(next) => break next,
                            Err(e) if e.kind() == std::io::ErrorKind::Interrupted => {}
                            Err(e) => return Err(ReadError::Io(e)),
                        }
                    };
                    if next.first() == Some(&b'\n') {
                        reader.consume(1);
                        consumed += 1;
                    }
                }
                return Ok((consumed, true));
            }
            None => {
                let len = chunk.len();
                buf.extend_from_slice(chunk);
                reader.consume(len);
                consumed += len;
            }
        }
    }
}

/// The size limits of the CSV reader.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct CsvLimits {
    /// The longest line, in bytes (default [`MAX_LINE_BYTES`]).
    pub line_bytes: usize,
    /// The largest file, in bytes (default [`MAX_FILE_BYTES`]).
    pub file_bytes: u64,
    /// The most points (default: no limit but the file's size); a caller with a memory
    /// budget stops the reading here rather than after the table has grown past it.
    pub points: u64,
}

impl Default for CsvLimits {
    fn default() -> Self {
        CsvLimits {
            line_bytes: MAX_LINE_BYTES,
            file_bytes: MAX_FILE_BYTES,
            points: u64::MAX,
        }
    }
}

/// Whether a first line of content is an OBJ statement (`o`, `g`, `v`, `vn`, `vt`, `f`,
/// `mtllib`, `usemtl`, `s` followed by a space, and no comma): no CSV point line starts with
/// a letter and a space.
pub fn looks_like_obj(content: &str) -> bool {
    const KEYS: [&str; 9] = ["o", "g", "v", "vn", "vt", "f", "mtllib", "usemtl", "s"];
    !content.contains(',')
        && content
            .split_once(char::is_whitespace)
            .is_some_and(|(key, _)| KEYS.contains(&key))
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
    // Fixed by the first line of numbers (a header may use another).
    let mut separator: Option<Separator> = None;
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
        if first_content && looks_like_obj(content) {
            return Err(ReadError::NotCsv(
                "this is OBJ, not CSV: a mesh is read from a file whose name ends in .obj"
                    .to_owned(),
            ));
        }
        if first_content && (content.starts_with('{') || content.starts_with('[')) {
            return Err(ReadError::NotCsv(
                "this is JSON, not CSV: give one point per line, 2 or 3 comma-separated numbers"
                    .to_owned(),
            ));
        }
        let header = first_content && fields::is_header(content);
        let sep = match separator {
            Some(sep) => sep,
            None if header => Separator::of_header(content),
            None => Separator::of_numbers(content).unwrap_or(Separator::Comma),
        };
        let mut fields = fields::split(content, sep).map_err(malformed)?;
        // Empty columns at the end of every line, as spreadsheets write them (`x,y,,`).
        let mut dropped = false;
        while fields.len() > 1 && fields.last().is_some_and(|f| f.is_empty()) {
            fields.pop();
            dropped = true;
        }
        if first_content
            && fields.len() > 2
            && fields[0].is_empty()
            && fields[1..]
                .iter()
                .all(|f| !f.is_empty() && f.parse::<f64>().is_err())
        {
            return Err(malformed(
                "the first column has no name: an index column (as pandas writes one with \
                 to_csv), not a coordinate; write the file without it (index=False)"
                    .to_owned(),
            ));
        }
        first_content = false;
        if header {
            // The header `--with curvature` writes: its last column is no coordinate.
            if fields.len() > 2 && fields[fields.len() - 1].eq_ignore_ascii_case("curvature") {
                return Err(malformed(
                    "the last column is curvature (as --with curvature writes it), not a \
                     coordinate: give the points alone, x,y or x,y,z"
                        .to_owned(),
                ));
            }
            continue;
        }
        separator = Some(sep);
        let values = fields
            .iter()
            .map(|f| fields::number(f, sep))
            .collect::<Result<Vec<f64>, String>>()
            .map_err(malformed)?;
        if !(2..=3).contains(&values.len()) {
            let empty = if dropped && values.len() < 2 {
                ", then an empty field"
            } else {
                ""
            };
            return Err(malformed(format!(
                "expected 2 or 3 numbers, found {}{empty}",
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
        if points.len() as u64 >= limits.points {
            return Err(ReadError::TooManyPoints {
                line: line_no,
                limit: limits.points,
            });
        }
        points.push([values[0], values[1], values.get(2).copied().unwrap_or(0.0)]);
    }
    match dimension {
        Some(dimension) => Ok(PointTable { dimension, points }),
        None => Err(ReadError::Empty),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn spreadsheet_csv_is_read_or_named() {
        let read = |text: &str| read_points_csv(text.as_bytes()).map_err(|e| e.to_string());
        // Empty columns at the end, as spreadsheets write them.
        let t = read("x,y,,\n1,2,,\n3,4,,\n").expect("trailing empty columns");
        assert_eq!(
            (t.dimension, t.points_2d()),
            (2, vec![[1.0, 2.0], [3.0, 4.0]])
        );
        // Regional CSV: semicolons between numbers with decimal commas.
        let t = read("x;y\n1,5;2,25\n3;-4,5e1\n").expect("regional");
        assert_eq!(t.points_2d(), vec![[1.5, 2.25], [3.0, -45.0]]);
        // pandas' index column.
        let e = read(",x,y\n0,1.5,2\n1,2.5,3\n").expect_err("index column");
        assert!(e.contains("index column"), "{e}");
        // A missing coordinate inside a line is still a missing field.
        let e = read("1,,2\n").expect_err("empty field");
        assert!(e.contains("a field is empty"), "{e}");
    }

    #[test]
    fn a_curvature_column_is_not_read_as_a_coordinate() {
        // What `wlsub refine --with curvature` writes for a plane curve.
        let csv = "x,y,curvature\n0.8,-0.17,1.21\n0.8,0.17,1.21\n";
        match read_points_csv(csv.as_bytes()) {
            Err(ReadError::Malformed { line: 1, message }) => {
                assert!(
                    message.starts_with("the last column is curvature"),
                    "{message}"
                )
            }
            other => panic!("{other:?}"),
        }
        // Any other header is skipped as before.
        let t = read_points_csv("x,y,z\n1,2,3\n".as_bytes()).expect("csv");
        assert_eq!((t.dimension, t.points.len()), (3, 1));
    }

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
        // A line in another separator than the file's first line of numbers.
        let e = read_points_csv("0,0\n1;1\n".as_bytes())
            .err()
            .map(|e| e.to_string());
        assert_eq!(
            e.as_deref(),
            Some("line 2: '1;1' holds several numbers: the file's numbers are separated by commas")
        );
    }

    /// The dialects other programs write, each with the points a reader of the file sees.
    #[test]
    fn semicolons_tabs_spaces_and_quotes_are_read() {
        let read = |text: &str| read_points_csv(text.as_bytes()).map_err(|e| e.to_string());
        let want = vec![[1.5, -2.0], [3.0, 4.25]];
        for text in [
            // RFC 4180, every field quoted (pandas' QUOTE_ALL).
            "\"x\",\"y\"\n\"1.5\",\"-2\"\n\"3\", \"4.25\"\n",
            // Semicolons with decimal points, and with decimal commas.
            "1.5;-2\n3;4.25\n",
            "x;y\n1,5;-2\n3;4,25\n",
            // Tabs (a spreadsheet's text export), with decimal commas too.
            "x\ty\n1.5\t-2\n3\t4,25\n",
            // Runs of spaces (numpy.savetxt, gnuplot), with a header.
            "# x y\n   1.500000e+00  -2.000000e+00\n3 4.25\n",
            "x y\n1.5 -2\n3    4.25\n",
            // Commas with spaces or tabs after them.
            "1.5,\t-2\n3, 4.25\n",
        ] {
            let t = read(text).unwrap_or_else(|e| panic!("{text:?}: {e}"));
            assert_eq!(t.points_2d(), want, "{text:?}");
        }
        // A quoted field may hold the separator and doubled quotes; only a number is read.
        let e = read("\"1,5\",2\n").expect_err("decimal comma between commas");
        assert!(
            e.contains("decimal comma in a file separated by commas"),
            "{e}"
        );
        let e = read("\"1.5,2\n").expect_err("open quote");
        assert!(e.contains("not closed"), "{e}");
        let e = read("\"1.5\"x,2\n").expect_err("text after the quote");
        assert!(e.contains("after its closing quote"), "{e}");
        // An empty cell at the end of a line is named.
        let e = read("1,2\n3,\n").expect_err("empty cell");
        assert_eq!(
            e,
            "line 2: expected 2 or 3 numbers, found 1, then an empty field"
        );
        // A decimal comma needs digits on both sides; thousands groups are not numbers.
        let e = read("1;2\n1,;2\n").expect_err("bare comma");
        assert_eq!(e, "line 2: '1,' is not a number");
        let e = read("1;2\n1,000,5;2\n").expect_err("groups");
        assert_eq!(e, "line 2: '1,000,5' is not a number");
    }

    /// A reader that hands out its bytes `step` at a time, so that line endings fall across
    /// the buffer's refills.
    struct Trickle<'a> {
        bytes: &'a [u8],
        step: usize,
    }

    impl Read for Trickle<'_> {
        fn read(&mut self, out: &mut [u8]) -> std::io::Result<usize> {
            let n = self.step.min(out.len()).min(self.bytes.len());
            out[..n].copy_from_slice(&self.bytes[..n]);
            self.bytes = &self.bytes[n..];
            Ok(n)
        }
    }

    #[test]
    fn lines_end_in_lf_crlf_or_a_lone_cr() {
        let want = vec![[1.0, 2.0, 0.0], [3.0, 4.0, 0.0], [5.0, 6.5, 0.0]];
        for csv in [
            "x,y\n1,2\n3,4\n5,6.5\n",
            "x,y\r\n1,2\r\n3,4\r\n5,6.5\r\n",
            // Old Mac spreadsheets end lines in a lone CR.
            "x,y\r1,2\r3,4\r5,6.5\r",
            "x,y\r1,2\r\n3,4\n5,6.5",
        ] {
            let t = read_points_csv(csv.as_bytes()).expect("csv");
            assert_eq!(t.points, want, "{csv:?}");
            // A line number counts lone CRs as line ends.
            let bad = csv.replace("3,4", "3,x");
            let e = read_points_csv(bad.as_bytes()).err().map(|e| e.to_string());
            assert_eq!(e.as_deref(), Some("line 3: 'x' is not a number"), "{csv:?}");
        }
    }

    proptest::proptest! {
        /// Any points, each line ended by LF, CRLF or CR at random and the bytes arriving in
        /// any pieces, read back as written; a line over the limit is refused whatever ends it.
        #[test]
        fn any_line_endings_read_the_same_points(
            points in proptest::collection::vec((-1e6f64..1e6, -1e6f64..1e6), 1..40),
            endings in proptest::collection::vec(0usize..3, 40),
            step in 1usize..9,
            long in 0usize..3,
        ) {
            let mut text = String::new();
            for (k, (x, y)) in points.iter().enumerate() {
                text.push_str(&format!("{x},{y}"));
                text.push_str(["\n", "\r\n", "\r"][endings[k]]);
            }
            let reader = Trickle { bytes: text.as_bytes(), step };
            let t = read_points_csv(reader).expect("csv");
            let want: Vec<[f64; 3]> = points.iter().map(|&(x, y)| [x, y, 0.0]).collect();
            proptest::prop_assert_eq!(t.points, want);
            let limits = CsvLimits { line_bytes: 16, ..CsvLimits::default() };
            let line = format!("1,{}{}", "0".repeat(20), ["\n", "\r\n", "\r"][long]);
            let e = read_points_csv_with(Trickle { bytes: line.as_bytes(), step }, &limits)
                .err()
                .map(|e| e.to_string())
                .unwrap_or_default();
            proptest::prop_assert!(e.contains("longer than 16 bytes"), "{}", e);
        }
    }
}
