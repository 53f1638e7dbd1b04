//! The CSV and OBJ writers format their lines in blocks on the thread pool. Whatever the
//! points, the number of threads and the writer, the bytes must be those of writing the lines
//! one by one (formatted here with `format!`), a refused point must be the first non-finite
//! one, and a writer that fails part way must get an error and a prefix of the file, never a
//! panic or lines out of order.

use std::io::{self, Write};

use proptest::prelude::*;
use wlsub_core::output::{
    Num, first_non_finite, write_csv, write_curve_obj_points, write_points_csv, write_surface_obj,
};
use wlsub_core::surface::SurfaceMesh;

/// Mostly ordinary numbers of every magnitude, sometimes zeros, subnormals and extremes, and
/// rarely a NaN or an infinity.
fn coordinate() -> impl Strategy<Value = f64> {
    prop_oneof![
        40 => -1e6f64..1e6,
        10 => any::<f64>().prop_filter("finite", |x| x.is_finite()),
        3 => prop::sample::select(vec![
            0.0,
            -0.0,
            f64::MIN_POSITIVE,
            5e-324,
            -f64::MAX,
            f64::MAX,
            1e308,
            0.1 + 0.2,
        ]),
        1 => prop::sample::select(vec![f64::NAN, f64::INFINITY, f64::NEG_INFINITY]),
    ]
}

/// Up to 9 000 points: several blocks of 2 048 lines on a pool of any size, and often none to
/// three, where a curve's polyline and its header's wording change.
fn points() -> impl Strategy<Value = Vec<[f64; 3]>> {
    prop_oneof![
        1 => prop::collection::vec(prop::array::uniform3(coordinate()), 0..4),
        3 => prop::collection::vec(prop::array::uniform3(coordinate()), 0..9_000),
    ]
}

fn pool(threads: usize) -> rayon::ThreadPool {
    rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .expect("a thread pool")
}

/// A writer that takes `limit` bytes, possibly in short writes, then fails as a full disk does.
struct FailAfter {
    written: Vec<u8>,
    limit: usize,
    chunk: usize,
}

impl Write for FailAfter {
    fn write(&mut self, buf: &[u8]) -> io::Result<usize> {
        let room = self.limit - self.written.len();
        if room == 0 && !buf.is_empty() {
            return Err(io::Error::new(io::ErrorKind::StorageFull, "disk full"));
        }
        let n = buf.len().min(room).min(self.chunk);
        self.written.extend_from_slice(&buf[..n]);
        Ok(n)
    }

    fn flush(&mut self) -> io::Result<()> {
        Ok(())
    }
}

/// The file one line at a time: `head`, then `line(p)` for each point.
fn by_lines(head: &str, points: &[[f64; 3]], line: impl Fn(&[f64; 3]) -> String) -> String {
    let mut s = head.to_string();
    for p in points {
        s += &line(p);
    }
    s
}

/// A writer's result against the file written line by line: the same bytes when every point
/// is finite, else the error naming the first bad point after a prefix of the lines before it.
fn check_against_lines(
    got: io::Result<()>,
    written: &[u8],
    points: &[[f64; 3]],
    want: &str,
    before_bad: impl Fn(usize) -> String,
) -> Result<(), TestCaseError> {
    match first_non_finite(points) {
        None => {
            prop_assert!(got.is_ok(), "refused finite points: {got:?}");
            prop_assert!(
                written == want.as_bytes(),
                "the bytes differ from the lines"
            );
        }
        Some(bad) => {
            let err = got.err().map(|e| e.to_string());
            let named = format!("point {} is not finite; nothing is written", bad + 1);
            prop_assert_eq!(err.as_deref(), Some(named.as_str()));
            let head = before_bad(bad);
            prop_assert!(
                head.as_bytes().starts_with(written),
                "what was written is not a prefix of the lines before the bad point"
            );
        }
    }
    Ok(())
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 48, ..ProptestConfig::default() })]

    /// CSV in 3-D and 2-D, on pools of one to four threads.
    #[test]
    fn csv_is_written_line_by_line(points in points(), threads in 1usize..=4) {
        let line3 = |p: &[f64; 3]| format!("{},{},{}\n", Num(p[0]), Num(p[1]), Num(p[2]));
        let line2 = |p: &[f64; 3]| format!("{},{}\n", Num(p[0]), Num(p[1]));
        let (mut three, mut two) = (Vec::new(), Vec::new());
        let (got3, got2) = pool(threads).install(|| {
            (write_csv(&mut three, &points), write_points_csv(&mut two, &points, 2))
        });
        check_against_lines(got3, &three, &points, &by_lines("", &points, line3), |bad| {
            by_lines("", &points[..bad], line3)
        })?;
        // The 2-D file still refuses a point whose dropped `z` is not finite.
        check_against_lines(got2, &two, &points, &by_lines("", &points, line2), |bad| {
            by_lines("", &points[..bad], line2)
        })?;
    }

    /// A curve OBJ: a header, the vertices, one polyline (closed back to the first vertex).
    #[test]
    fn curve_objs_are_written_line_by_line(
        points in points(),
        closed in any::<bool>(),
        threads in 1usize..=4,
    ) {
        let count = match points.len() {
            1 => "1 point".to_string(),
            n => format!("{n} points"),
        };
        let head = format!("# wlsub refined curve, {count}\no c\n");
        let vertex = |p: &[f64; 3]| format!("v {} {} {}\n", Num(p[0]), Num(p[1]), Num(p[2]));
        let mut want = by_lines(&head, &points, vertex);
        // A polyline joins two vertices at least: a single point is written as a vertex alone.
        if points.len() > 1 {
            want += "l";
            for i in 1..=points.len() {
                want += &format!(" {i}");
            }
            if closed && points.len() > 2 {
                want += " 1";
            }
            want += "\n";
        }
        let mut got = Vec::new();
        let result =
            pool(threads).install(|| write_curve_obj_points(&mut got, "c", &points, closed));
        check_against_lines(result, &got, &points, &want, |bad| {
            by_lines(&head, &points[..bad], vertex)
        })?;
    }

    /// A writer that fails after any number of bytes, in short writes or long ones: an error
    /// (the writer's own), and what it took is the start of the file.
    #[test]
    fn failing_writers_get_an_error_and_a_prefix(
        n in 0usize..7_000,
        cut in 0.0f64..1.2,
        chunk in prop::sample::select(vec![1usize, 7, 4096, usize::MAX]),
        threads in 1usize..=3,
    ) {
        let points: Vec<[f64; 3]> = (0..n)
            .map(|i| [i as f64 * 0.37, (i as f64).sqrt(), -1.0 / (1.0 + i as f64)])
            .collect();
        let want = by_lines("", &points, |p| format!("{},{},{}\n", Num(p[0]), Num(p[1]), Num(p[2])));
        let limit = ((want.len() as f64 * cut) as usize).min(want.len() + 10);
        // Byte-by-byte writes of a long file take long in debug builds: short files only.
        let chunk = if chunk == 1 && want.len() > 20_000 { 7 } else { chunk };
        let mut w = FailAfter { written: Vec::new(), limit, chunk };
        let result = pool(threads).install(|| write_csv(&mut w, &points));
        if limit >= want.len() {
            prop_assert!(result.is_ok(), "{result:?}");
            prop_assert!(w.written == want.as_bytes());
        } else {
            let err = result.err().map(|e| (e.kind(), e.to_string()));
            prop_assert_eq!(err, Some((io::ErrorKind::StorageFull, "disk full".to_string())));
            prop_assert!(want.as_bytes().starts_with(&w.written));
        }
    }

    /// A surface OBJ of any grid size and wrapping: vertices, normals, then the quads of
    /// `SurfaceMesh::quads` numbered from `first`.
    #[test]
    fn surface_objs_are_written_line_by_line(
        rows in 0usize..80,
        cols in 0usize..100,
        wrap_u in any::<bool>(),
        wrap_v in any::<bool>(),
        first in 1usize..1_000_000,
        seed in any::<u64>(),
        threads in 1usize..=4,
    ) {
        let mut state = seed | 1;
        let mut next = move || {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            (state >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
        };
        let points: Vec<[f64; 3]> = (0..rows * cols).map(|_| [next(), next(), next()]).collect();
        let mesh = SurfaceMesh::from_grid(rows, cols, points, wrap_u, wrap_v);
        let mut want = String::from("o s\n");
        for p in &mesh.positions {
            want += &format!("v {} {} {}\n", Num(p[0]), Num(p[1]), Num(p[2]));
        }
        for n in &mesh.normals {
            want += &format!("vn {} {} {}\n", Num(n[0]), Num(n[1]), Num(n[2]));
        }
        for q in mesh.quads() {
            let [a, b, c, d] = q.map(|i| i as usize + first);
            want += &format!("f {a}//{a} {b}//{b} {c}//{c} {d}//{d}\n");
        }
        let mut got = Vec::new();
        let result = pool(threads).install(|| write_surface_obj(&mut got, "s", &mesh, first));
        prop_assert!(result.is_ok(), "{result:?}");
        prop_assert!(got == want.as_bytes(), "the OBJ differs from its lines");
    }
}
