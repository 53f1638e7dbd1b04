//! File formats: point CSV in, CSV / OBJ / JSON out. Readers take any `Read`, writers any
//! `Write` (the writers live in [`crate::output`] and are re-exported here); [`write_atomic`]
//! puts a file in place only when it is complete.
//!
//! CSV: one point per line, 2 or 3 numbers separated by commas (fields may be quoted, as RFC
//! 4180 says), semicolons or tabs (where decimal commas are read as decimal points, as regional
//! spreadsheets write them) or spaces (`numpy.savetxt`, `.xyz` files), one separator per file
//! (see [`fields`]); `#` starts a comment; one header line (a first line with no number in it)
//! is allowed, and a UTF-8 byte order mark is skipped. Excel's separator line (`sep=;`) before
//! it sets the separator; a header in another encoding than UTF-8 (Windows-1252, as Excel on
//! Windows saves one) is skipped as well, but every other line is UTF-8.
//! What is no point file is named, not read as numbers: UTF-16 text, NUL bytes, gzip, XML,
//! OBJ, JSON, an index column (`,x,y` or `id,x,y`, as pandas' `to_csv` writes one) and pandas'
//! column labels `0,1` over rows of fractions.
//! Lines are at most [`MAX_LINE_BYTES`] bytes and files at most [`MAX_FILE_BYTES`]. A surface is
//! its grid, row-major.

use std::borrow::Cow;
use std::io::{self, BufRead, BufReader, Read};

use thiserror::Error;

use crate::error::quote;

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

/// What a file's first bytes say it is where that is no text to read as CSV: compressed or
/// UTF-16 (which a line-by-line reading would take for bytes and NULs).
fn not_text(head: &[u8]) -> Option<String> {
    const SAVE_AS_UTF8: &str = "save it as UTF-8 (e.g. Excel's \"CSV UTF-8\")";
    if head.starts_with(&[0x1f, 0x8b]) {
        Some(
            "the file is compressed (gzip): decompress it first (an .svgz is an SVG file: gunzip \
             it and open the .svg in the editor)"
                .to_owned(),
        )
    } else if head.starts_with(&[0xff, 0xfe]) {
        Some(format!(
            "this is UTF-16 text, as Excel's \"Unicode Text\" saves it (line 1 begins with the \
             byte order mark FF FE): {SAVE_AS_UTF8}"
        ))
    } else if head.starts_with(&[0xfe, 0xff]) {
        Some(format!(
            "this is UTF-16 text (line 1 begins with the byte order mark FE FF): {SAVE_AS_UTF8}"
        ))
    } else {
        None
    }
}

/// Reads the first bytes of `reader` into `head`, as many as it has up to its length.
fn read_head<R: Read>(reader: &mut R, head: &mut [u8]) -> Result<usize, ReadError> {
    let mut n = 0;
    while n < head.len() {
        match reader.read(&mut head[n..]) {
            Ok(0) => break,
            Ok(k) => n = (n + k).min(head.len()),
            Err(e) if e.kind() == io::ErrorKind::Interrupted => {}
            Err(e) => return Err(ReadError::Io(e)),
        }
    }
    Ok(n)
}

/// Why a header of more than two fields names an index column, not a coordinate: the first
/// name is empty (pandas' `to_csv` with an unnamed index) or an index's name (`index`, `id`,
/// `idx`, or `Unnamed: 0` as pandas names an unnamed index it has read back).
fn index_column(fields: &[Cow<'_, str>]) -> Option<String> {
    let names = fields.len() > 2
        && fields[1..]
            .iter()
            .all(|f| !f.is_empty() && f.parse::<f64>().is_err());
    if !names {
        return None;
    }
    let first = fields[0].as_ref();
    let lower = first.to_ascii_lowercase();
    if first.is_empty() {
        Some(
            "the first column has no name: an index column (as pandas writes one with to_csv), \
             not a coordinate; write the file without it (index=False)"
                .to_owned(),
        )
    } else if ["index", "id", "idx"].contains(&lower.as_str()) || lower.starts_with("unnamed:") {
        Some(format!(
            "{} is a row index (as pandas writes one with to_csv), not a coordinate; write the \
             file without it (index=False) or drop the column",
            quote(first)
        ))
    } else {
        None
    }
}

/// Whether a first line is the column labels pandas writes for a DataFrame without names:
/// `0,1` or `0,1,2`, as integers.
fn pandas_labels(fields: &[Cow<'_, str>]) -> bool {
    (2..=3).contains(&fields.len())
        && fields
            .iter()
            .zip(["0", "1", "2"])
            .all(|(f, label)| f.as_ref() == label)
}

/// Reads point CSV within `limits`.
pub fn read_points_csv_with<R: Read>(
    reader: R,
    limits: &CsvLimits,
) -> Result<PointTable, ReadError> {
    let mut reader = reader;
    let mut head = [0u8; 2];
    let head_len = read_head(&mut reader, &mut head)?;
    if let Some(why) = not_text(&head[..head_len]) {
        return Err(ReadError::NotCsv(why));
    }
    let mut reader = BufReader::new((&head[..head_len]).chain(reader));
    let mut points = Vec::new();
    let mut dimension = None;
    let mut first_content = true;
    // Fixed by a separator line or the first line of numbers (a header may use another).
    let mut separator: Option<Separator> = None;
    // A first line `0,1` that may be pandas' column labels: its line and the message if the
    // next line has fractions.
    let mut labels: Option<(usize, String)> = None;
    let mut buf = Vec::new();
    let mut total = 0u64;
    let mut line_no = 0;
    while next_line(&mut reader, &mut buf, line_no + 1, &mut total, limits)? {
        line_no += 1;
        let malformed = |message: String| ReadError::Malformed {
            line: line_no,
            message,
        };
        // Text holds no NUL; UTF-16 without a byte order mark holds one in every ASCII
        // character.
        if buf.contains(&0) {
            return Err(malformed(
                "the file holds NUL bytes, so it is not a text file (perhaps UTF-16: save it as \
                 UTF-8)"
                    .to_owned(),
            ));
        }
        let not_utf8 = || {
            malformed(
                "not valid UTF-8 text: save the file as UTF-8 (e.g. Excel's \"CSV UTF-8\")"
                    .to_owned(),
            )
        };
        // Up to the first line of content a line in another encoding (a header as Excel on
        // Windows writes it) may be a header, to skip.
        let (text, valid) = match std::str::from_utf8(&buf) {
            Ok(text) => (Cow::Borrowed(text), true),
            Err(_) if first_content => (String::from_utf8_lossy(&buf), false),
            Err(_) => return Err(not_utf8()),
        };
        let mut line: &str = &text;
        if line_no == 1 {
            line = line.strip_prefix('\u{feff}').unwrap_or(line);
        }
        let content = line.split('#').next().unwrap_or("").trim();
        if content.is_empty() {
            continue;
        }
        if first_content && !valid && !fields::is_header(content) {
            return Err(not_utf8());
        }
        if first_content
            && separator.is_none()
            && let Some(named) = Separator::of_directive(line)
        {
            // Excel's `sep=;`: no header, but the separator of the file.
            separator = Some(named.map_err(malformed)?);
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
        if first_content && content.starts_with('<') {
            return Err(ReadError::NotCsv(
                "this is XML/SVG, not CSV: SVG paths open in the editor (wlsub FILE.svg), whose \
                 File › Export writes the refined curve"
                    .to_owned(),
            ));
        }
        let first = first_content;
        first_content = false;
        let header = first && fields::is_header(content);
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
        if first && let Some(message) = index_column(&fields) {
            return Err(malformed(message));
        }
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
            .map_err(|why| {
                // A line of names that a number in one of them kept from being a header.
                let names = content.chars().any(char::is_alphabetic)
                    && fields.iter().all(|f| fields::number(f, sep).is_err());
                match fields::number_word(content) {
                    Some(word) if first && names => malformed(format!(
                        "{why} (a first line is skipped as a header only when no word in it is \
                         a number, and {} is one)",
                        quote(word)
                    )),
                    _ => malformed(why),
                }
            })?;
        if first && pandas_labels(&fields) {
            let point = ["0.0", "1.0", "2.0"][..fields.len()].join(&sep.char().to_string());
            labels = Some((
                line_no,
                format!(
                    "{} looks like the column labels pandas writes for an unnamed DataFrame \
                     (to_csv(index=False)), not a point: write the file with header=False, or, \
                     if it is a point, write it as {}",
                    quote(content),
                    point
                ),
            ));
        } else if let Some((line, message)) = labels.take()
            && !fields.iter().any(|f| fields::plain_integer(f))
        {
            // The next line is all fractions, as pandas writes a float array (`3.0,0.0`): its
            // labels. A point with an integer in it (`0,1` then `0.5,2`) keeps `0,1` a point.
            return Err(ReadError::Malformed { line, message });
        }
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

    /// The error a file gets, as the user reads it, or the points read.
    fn read_bytes(bytes: &[u8]) -> Result<Vec<[f64; 3]>, String> {
        read_points_csv(bytes)
            .map(|t| t.points)
            .map_err(|e| e.to_string())
    }

    /// `text` as UTF-16, little- or big-endian, without a byte order mark.
    fn utf16(text: &str, little: bool) -> Vec<u8> {
        text.encode_utf16()
            .flat_map(|u| {
                if little {
                    u.to_le_bytes()
                } else {
                    u.to_be_bytes()
                }
            })
            .collect()
    }

    #[test]
    fn utf16_text_and_nul_bytes_are_named_without_escapes() {
        const NUL: &str = "the file holds NUL bytes, so it is not a text file (perhaps UTF-16: \
                           save it as UTF-8)";
        // Excel's "Unicode Text": UTF-16LE with a byte order mark, tab-separated.
        let mut excel = vec![0xff, 0xfe];
        excel.extend(utf16("x\ty\r\n1,5\t-2\r\n3\t4\r\n", true));
        match read_points_csv(excel.as_slice()) {
            Err(ReadError::NotCsv(message)) => assert_eq!(
                message,
                "this is UTF-16 text, as Excel's \"Unicode Text\" saves it (line 1 begins with \
                 the byte order mark FF FE): save it as UTF-8 (e.g. Excel's \"CSV UTF-8\")"
            ),
            other => panic!("{other:?}"),
        }
        let mut big = vec![0xfe, 0xff];
        big.extend(utf16("1,2\n3,4\n", false));
        match read_points_csv(big.as_slice()) {
            Err(ReadError::NotCsv(message)) => assert_eq!(
                message,
                "this is UTF-16 text (line 1 begins with the byte order mark FE FF): save it as \
                 UTF-8 (e.g. Excel's \"CSV UTF-8\")"
            ),
            other => panic!("{other:?}"),
        }
        // The mark is found however the bytes arrive.
        let trickled = read_points_csv(Trickle {
            bytes: &excel,
            step: 1,
        });
        assert!(
            matches!(trickled, Err(ReadError::NotCsv(_))),
            "{trickled:?}"
        );
        // UTF-16LE without a mark: its first line is no header but NULs.
        let e = read_bytes(&utf16("x,y\n3,0\n2.12,1.41\n", true)).expect_err("UTF-16LE");
        assert_eq!(e, format!("line 1: {NUL}"));
        // A NUL in a later line is named at its line, before its bytes are read as UTF-8.
        let e = read_bytes(b"1,2\n3,4\n\n\0\0\0-2.12,1\n").expect_err("NUL");
        assert_eq!(e, format!("line 4: {NUL}"));
        let e = read_bytes(b"1,2\n\xe9\0,3\n").expect_err("NUL and Latin-1");
        assert_eq!(e, format!("line 2: {NUL}"));
    }

    #[test]
    fn a_gzip_file_is_named_compressed() {
        // The first bytes of `gzip` output (an Inkscape .svgz).
        let svgz = [
            0x1f, 0x8b, 0x08, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x03, b'\n', 0xed,
        ];
        let want = "the file is compressed (gzip): decompress it first (an .svgz is an SVG \
                    file: gunzip it and open the .svg in the editor)";
        for step in [1, 64] {
            match read_points_csv(Trickle { bytes: &svgz, step }) {
                Err(ReadError::NotCsv(message)) => assert_eq!(message, want),
                other => panic!("{other:?}"),
            }
        }
        // Two bytes of a text file that are no magic are read as ever.
        assert_eq!(read_bytes(b"1,2"), Ok(vec![[1.0, 2.0, 0.0]]));
    }

    #[test]
    fn xml_and_svg_are_named_not_csv() {
        let want = "this is XML/SVG, not CSV: SVG paths open in the editor (wlsub FILE.svg), \
                    whose File › Export writes the refined curve";
        for svg in [
            "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n<!-- Inkscape -->\n<svg>\n</svg>\n",
            "\u{feff}# piped\n\n  <svg xmlns=\"http://www.w3.org/2000/svg\"><path d=\"M 0,0 L 1,1\"/></svg>",
        ] {
            match read_points_csv(svg.as_bytes()) {
                Err(ReadError::NotCsv(message)) => assert_eq!(message, want, "{svg:?}"),
                other => panic!("{svg:?}: {other:?}"),
            }
        }
    }

    #[test]
    fn an_excel_separator_line_sets_the_separator() {
        let want = vec![[1.5, 2.0, 0.0], [3.0, 4.25, 0.0]];
        for text in [
            // Excel's hint, then a header in the separator it names.
            "sep=;\nX;Y\n1,5;2\n3;4,25\n",
            "sep=;\r\n1.5;2\r\n3;4.25\r\n",
            "SEP=,\n\"x\",\"y\"\n1.5,2\n3,4.25\n",
            "\u{feff}Sep=\t\nx\ty\n1,5\t2\n3\t4,25\n",
            "sep= \nx y\n1.5 2\n3  4.25\n",
            // Empty cells after it, as a spreadsheet saves the line again.
            "sep=;;\nx;y\n1,5;2\n3;4,25\n",
        ] {
            assert_eq!(read_bytes(text.as_bytes()), Ok(want.clone()), "{text:?}");
        }
        // The separator is the one named, not the one the numbers suggest.
        let e = read_bytes(b"sep=,\n1;2\n").expect_err("another separator");
        assert_eq!(
            e,
            "line 2: '1;2' holds several numbers: the file's numbers are separated by commas"
        );
        let e = read_bytes(b"sep=|\n1|2\n").expect_err("unknown separator");
        assert_eq!(
            e,
            "line 1: 'sep=|' is a separator line (as Excel reads one) naming no separator this \
             reader knows: write sep=, or sep=; or sep= and a tab or a space"
        );
    }

    #[test]
    fn a_header_in_another_encoding_is_skipped_and_other_lines_say_how_to_fix_them() {
        let fix = "not valid UTF-8 text: save the file as UTF-8 (e.g. Excel's \"CSV UTF-8\")";
        // `Längé,Höhe` in Windows-1252, as Excel on Windows saves it, after a comment in it.
        let latin1 = b"# H\xf6hen\nL\xe4ng\xe9,H\xf6he\r\n1,2\r\n3,4.5\r\n";
        assert_eq!(
            read_bytes(latin1),
            Ok(vec![[1.0, 2.0, 0.0], [3.0, 4.5, 0.0]])
        );
        // A first line with a number is no header, so its bytes are an error.
        let e = read_bytes(b"L\xe4nge 1,H\xf6he\n1,2\n").expect_err("not a header");
        assert_eq!(e, format!("line 1: {fix}"));
        // Past the first line of content, every line is UTF-8.
        let e = read_bytes(b"x,y\n1,2\n# H\xf6he\n3,4\n").expect_err("comment");
        assert_eq!(e, format!("line 3: {fix}"));
    }

    #[test]
    fn a_first_line_of_names_with_a_number_says_why_it_is_no_header() {
        let e = read_bytes(b"col 1,col 2\n1,2\n3,4\n").expect_err("names with numbers");
        assert_eq!(
            e,
            "line 1: 'col 1' is not a number (a first line is skipped as a header only when no \
             word in it is a number, and '1' is one)"
        );
        let e = read_bytes(b"# exported\n\"point x\";\"Y 2\"\n1;2\n").expect_err("quoted");
        assert_eq!(
            e,
            "line 2: 'point x' is not a number (a first line is skipped as a header only when no \
             word in it is a number, and '2' is one)"
        );
        // A line of numbers with a typo is no header either, and says only the typo.
        assert_eq!(
            read_bytes(b"1,2,x\n3,4\n"),
            Err("line 1: 'x' is not a number".to_owned())
        );
        assert_eq!(
            read_bytes(b"x,2\n3,4\n"),
            Err("line 1: 'x' is not a number".to_owned())
        );
        // Names without a number are a header; names after the first line are no header.
        assert_eq!(read_bytes(b"x1,y1\n1,2\n"), Ok(vec![[1.0, 2.0, 0.0]]));
        assert_eq!(
            read_bytes(b"1,2\ncol 1,col 2\n"),
            Err("line 2: 'col 1' is not a number".to_owned())
        );
    }

    #[test]
    fn a_named_index_column_is_refused() {
        // `df.to_csv(index_label='id')`.
        let e = read_bytes(b"id,x,y\n0,3.0,0.0\n1,2.12,1.41\n2,0.0,3.0\n").expect_err("id");
        assert_eq!(
            e,
            "line 1: 'id' is a row index (as pandas writes one with to_csv), not a coordinate; \
             write the file without it (index=False) or drop the column"
        );
        // pandas' name for an unnamed index read back, and other spellings and separators.
        for (text, name) in [
            ("Unnamed: 0,x,y\n0,3.0,0.0\n", "'Unnamed: 0'"),
            ("\"INDEX\";\"x\";\"y\";\"z\"\n0;3,0;0,0;1\n", "'INDEX'"),
            ("idx x y\n0 3.0 0.0\n", "'idx'"),
        ] {
            let e = read_bytes(text.as_bytes()).expect_err(text);
            assert!(
                e.starts_with(&format!("line 1: {name} is a row index")),
                "{text:?}: {e}"
            );
        }
        // Two columns are a curve whatever they are named; another first name is a coordinate.
        assert_eq!(
            read_bytes(b"index,value\n0,1.5\n1,2.5\n"),
            Ok(vec![[0.0, 1.5, 0.0], [1.0, 2.5, 0.0]])
        );
        assert_eq!(read_bytes(b"t,x,y\n0,3,0\n"), Ok(vec![[0.0, 3.0, 0.0]]));
    }

    #[test]
    fn pandas_integer_column_labels_are_not_a_point() {
        // `pd.DataFrame(arr).to_csv(index=False)` over floats.
        let e = read_bytes(b"0,1\n3.0,0.0\n2.12,1.41\n").expect_err("labels");
        assert_eq!(
            e,
            "line 1: '0,1' looks like the column labels pandas writes for an unnamed DataFrame \
             (to_csv(index=False)), not a point: write the file with header=False, or, if it is \
             a point, write it as 0.0,1.0"
        );
        let e = read_bytes(b"# pandas\n0,1,2\n3.0,0.0,1e-3\n").expect_err("3-D labels");
        assert!(
            e.starts_with("line 2: '0,1,2' looks like the column labels")
                && e.ends_with("write it as 0.0,1.0,2.0"),
            "{e}"
        );
        // Decimal commas are fractions too; the suggestion is in the file's separator.
        let e = read_bytes(b"0;1\n3,5;0,25\n").expect_err("decimal comma");
        assert!(e.ends_with("write it as 0.0;1.0"), "{e}");
        // Integers after it (all or some), a single line, a written 0.0, or a later line: points.
        assert_eq!(
            read_bytes(b"0,1\n2,3\n-4,5\n"),
            Ok(vec![[0.0, 1.0, 0.0], [2.0, 3.0, 0.0], [-4.0, 5.0, 0.0]])
        );
        assert_eq!(read_bytes(b"0,1\n"), Ok(vec![[0.0, 1.0, 0.0]]));
        assert_eq!(
            read_bytes(b"0,1\n0.5,2\n"),
            Ok(vec![[0.0, 1.0, 0.0], [0.5, 2.0, 0.0]])
        );
        assert_eq!(
            read_bytes(b"0.0,1.0\n0.5,2\n"),
            Ok(vec![[0.0, 1.0, 0.0], [0.5, 2.0, 0.0]])
        );
        assert_eq!(
            read_bytes(b"x,y\n0,1\n0.5,2\n"),
            Ok(vec![[0.0, 1.0, 0.0], [0.5, 2.0, 0.0]])
        );
        assert_eq!(
            read_bytes(b"1,0\n0.5,2\n"),
            Ok(vec![[1.0, 0.0, 0.0], [0.5, 2.0, 0.0]])
        );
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
