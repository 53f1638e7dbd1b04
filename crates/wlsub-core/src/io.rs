//! File formats: point CSV in, CSV / OBJ / JSON out. Readers take any `Read`, writers any
//! `Write` (the writers live in [`crate::output`] and are re-exported here); [`write_atomic`]
//! puts a file in place only when it is complete.
//!
//! CSV: one point per line, 2 or 3 comma-separated numbers; `#` starts a comment; one header
//! line (a first data line that is not numeric) is allowed. A surface is its grid, row-major.

use std::io::{self, BufRead, BufReader, Read};

use thiserror::Error;

pub use crate::output::{
    write_atomic, write_curve_obj, write_net_obj, write_points_csv, write_surface_obj,
};

/// Why a file could not be read.
#[derive(Debug, Error)]
pub enum ReadError {
    /// The underlying reader failed.
    #[error("cannot read: {0}")]
    Io(#[from] io::Error),
    /// A line is malformed.
    #[error("line {line}: {message}")]
    Malformed {
        /// 1-based line number.
        line: usize,
        /// What is wrong.
        message: String,
    },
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

/// Reads point CSV.
pub fn read_points_csv<R: Read>(reader: R) -> Result<PointTable, ReadError> {
    let reader = BufReader::new(reader);
    let mut points = Vec::new();
    let mut dimension = None;
    let mut seen_data_line = false;
    for (index, line) in reader.lines().enumerate() {
        let line_no = index + 1;
        let line = line.map_err(|e| {
            if e.kind() == io::ErrorKind::InvalidData {
                ReadError::Malformed {
                    line: line_no,
                    message: "not valid UTF-8 text".to_owned(),
                }
            } else {
                ReadError::Io(e)
            }
        })?;
        let content = line.split('#').next().unwrap_or("").trim();
        if content.is_empty() {
            continue;
        }
        let fields: Vec<&str> = content.split(',').map(str::trim).collect();
        let parsed: Result<Vec<f64>, _> = fields.iter().map(|f| f.parse::<f64>()).collect();
        let values = match parsed {
            Ok(v) => v,
            Err(_) if !seen_data_line && fields.iter().any(|f| f.parse::<f64>().is_err()) => {
                // One header line before the data is allowed.
                seen_data_line = true;
                continue;
            }
            Err(_) => {
                let bad = fields
                    .iter()
                    .find(|f| f.parse::<f64>().is_err())
                    .copied()
                    .unwrap_or("");
                return Err(ReadError::Malformed {
                    line: line_no,
                    message: format!("'{bad}' is not a number"),
                });
            }
        };
        seen_data_line = true;
        if !(2..=3).contains(&values.len()) {
            return Err(ReadError::Malformed {
                line: line_no,
                message: format!("expected 2 or 3 numbers, found {}", values.len()),
            });
        }
        if let Some(v) = values.iter().find(|v| !v.is_finite()) {
            return Err(ReadError::Malformed {
                line: line_no,
                message: format!("{v} is not a finite number"),
            });
        }
        match dimension {
            None => dimension = Some(values.len()),
            Some(d) if d != values.len() => {
                return Err(ReadError::Malformed {
                    line: line_no,
                    message: format!(
                        "this row has {} numbers but the rows before it have {d}",
                        values.len()
                    ),
                });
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
        assert_eq!(e.as_deref(), Some("line 2: NaN is not a finite number"));
        assert!(matches!(
            read_points_csv("# nothing\n".as_bytes()),
            Err(ReadError::Empty)
        ));
        assert!(read_points_csv("a,b\nc,d\n".as_bytes()).is_err());
    }
}
