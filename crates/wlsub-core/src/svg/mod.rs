//! SVG paths and shapes as control polygons: the shapes designers draw in Inkscape, brought in
//! as points.
//!
//! A path's data (`d`) is read with the `svgtypes` parser. Every point the path names becomes a
//! control point, in order: the end points of `M`, `L`, `H`, `V`, and of `C`/`Q` segments with
//! their control points before them (`S`/`T` with the reflected control point they imply);
//! relative forms count from the current point as SVG says. An elliptical arc (`A`) is drawn as
//! SVG's implementation notes say (SVG 1.1 appendix F.6: the centre found from the end points,
//! radii too small to reach from one end to the other scaled up, negative radii taken as
//! positive, the x-axis rotation, the large-arc and sweep flags) and written as cubic Bézier
//! pieces, as few as keep each within 90°, with handles `4/3·tan(Δθ/4)` of the radius long;
//! each piece gives its two control points and its end point as a `C` segment does, the last
//! end point being the arc's own. An arc with a zero radius is a straight line to its end
//! point; one that ends where it starts draws nothing and gives no point. After an arc, as
//! after any segment but `C`/`S` (`Q`/`T`), an `S` (`T`) has no control point to reflect and
//! takes the current point. `Z` closes the polygon (a last point equal to the first is
//! dropped). Equal consecutive points are kept once. A moveto that draws nothing (followed by
//! another moveto, or by the end of the data, as the lone `M` Inkscape may leave after a `Z`)
//! is passed over; a second subpath that draws is refused with the reason.
//!
//! The input may be the path data itself or a whole SVG file, whose first drawn shape is read,
//! in document order, placed by the `transform` attributes of that element and of the elements
//! around it (an affine map takes control points to the control points of the mapped curve, so
//! the polygon is mapped point by point). A shape is read as the path SVG 2 defines for it:
//!
//! - `<path>`: its `d` (a path without one is passed over);
//! - `<polyline>` (open) and `<polygon>` (closed): the points of `points` (a list of numbers
//!   separated by commas or spaces; an odd count is refused rather than the last number dropped,
//!   as it is most likely a slip; a shape without `points` is passed over);
//! - `<line>`: from (`x1`, `y1`) to (`x2`, `y2`), open;
//! - `<rect>`: from (`x`, `y`) along `+x`, then `+y`, closed: its 4 corners, or with rounded
//!   corners (`rx`, `ry`: one alone, or with the other `auto`, stands for both, each at most
//!   half the side, a negative one as if absent, as SVG 2 says) the end points of its straight
//!   sides and the arcs between them (as above); a missing, zero or negative `width` or
//!   `height` is refused, as nothing is drawn;
//! - `<circle>` (`cx`, `cy`, `r`) and `<ellipse>` (`cx`, `cy`, `rx`, `ry`, one alone or with
//!   the other `auto` standing for both): four quarter arcs from (`cx + rx`, `cy`) through
//!   (`cx`, `cy + ry`), closed, which give 12 control points; a missing, zero or negative
//!   radius is refused.
//!
//! A length is a number in user units, optionally in `px`, or in an absolute unit at 96 per
//! inch (`in` 96, `cm` 96/2.54, `mm` 96/25.4, `pt` 4/3, `pc` 16, as CSS has it); `%`, `em` and
//! `ex` depend on what is around the shape and are refused, naming the attribute. Shapes
//! inside `<defs>` and the like, hidden ones and `<use>` copies are not read.

use crate::error::{SchemeError, sanitize};
use std::borrow::Cow;

/// The largest SVG text read (16 MiB).
pub const MAX_SVG_BYTES: usize = 16 << 20;

/// The most control points a path may give.
pub const MAX_SVG_POINTS: usize = 1_000_000;

/// A control polygon read from an SVG path, in SVG coordinates (`y` down).
#[derive(Clone, Debug, PartialEq)]
pub struct SvgPolygon {
    /// The points in path order.
    pub points: Vec<[f64; 2]>,
    /// The path ends with `Z`.
    pub closed: bool,
}

impl SvgPolygon {
    /// The same polygon with `y` up (`y ↦ -y`), as the editor draws.
    pub fn y_up(mut self) -> Self {
        for p in &mut self.points {
            p[1] = -p[1];
        }
        self
    }
}

fn invalid(msg: String) -> SchemeError {
    SchemeError::InvalidInput(sanitize(&msg, 200))
}

/// The path data of `text`: the `d` attribute of the first drawn shape of an SVG file when it
/// is a `<path>`, the equivalent path data of a basic shape (module docs: `M 1 2 H 4 V 6 H 1 Z`
/// for `<rect x="1" y="2" width="3" height="4"/>`, arcs for a circle), or `text` itself when
/// it is not markup.
pub fn path_data(text: &str) -> Result<Cow<'_, str>, SchemeError> {
    placed_path(text).map(|(d, _)| d)
}

mod arc;
mod markup;
#[cfg(test)]
mod tests;

use arc::arc_points;
use markup::{IDENTITY, apply, drawn_shape_count, placed_path};

/// Reads the control polygon of an SVG file's bytes, as [`parse_path`] reads its text, saying
/// what the file is where it is not UTF-8 text: compressed (`.svgz`), UTF-16; and that entities
/// (`<!ENTITY …>` in a document type) are not expanded where the path data uses one.
pub fn parse_svg_bytes(bytes: &[u8]) -> Result<SvgPolygon, SchemeError> {
    if bytes.starts_with(&[0x1f, 0x8b]) {
        return Err(invalid(
            "the file is gzip-compressed (an .svgz): decompress it (gunzip) and import the .svg"
                .to_owned(),
        ));
    }
    if bytes.starts_with(b"\xFF\xFE") || bytes.starts_with(b"\xFE\xFF") || bytes.contains(&0) {
        return Err(invalid(
            "the file is UTF-16 text (or binary); an SVG file to import is UTF-8: save it as UTF-8"
                .to_owned(),
        ));
    }
    let text = String::from_utf8_lossy(bytes);
    let text = text.strip_prefix('\u{feff}').unwrap_or(&text);
    parse_path(text).map_err(|e| {
        let uses_entity = placed_path(text)
            .map(|(d, _)| d.contains('&'))
            .unwrap_or(false);
        if text.contains("<!ENTITY") && uses_entity {
            invalid(
                "the path data uses an entity (&name;) of the file's document type, and entities \
                 are not expanded: write the path data out in the d attribute"
                    .to_owned(),
            )
        } else {
            e
        }
    })
}

/// How many drawn shapes an SVG file (as [`parse_svg_bytes`] takes it) holds, of which the
/// import reads the first: counted in document order up to one that cannot be read.
pub fn drawn_shapes_in_bytes(bytes: &[u8]) -> usize {
    let text = String::from_utf8_lossy(bytes);
    drawn_shape_count(text.strip_prefix('\u{feff}').unwrap_or(&text))
}

/// Reads the control polygon of an SVG path (path data, or a whole SVG file: its first drawn
/// shape).
pub fn parse_path(text: &str) -> Result<SvgPolygon, SchemeError> {
    if text.len() > MAX_SVG_BYTES {
        return Err(invalid(format!(
            "the SVG text has {} bytes, more than the {MAX_SVG_BYTES} read",
            text.len()
        )));
    }
    let (data, placed) = placed_path(text)?;
    let data: &str = &data;
    let lead = data.trim_start_matches(|c: char| c.is_ascii_whitespace());
    if lead.is_empty() {
        return Err(invalid(
            "there is no path data (the file is empty, or its path's d attribute is)".to_owned(),
        ));
    }
    if !lead.starts_with(['M', 'm']) {
        return Err(invalid("the SVG path does not start with M".to_owned()));
    }
    let mut points: Vec<[f64; 2]> = Vec::new();
    let mut closed = false;
    let mut current = [0.0, 0.0];
    let mut start = [0.0, 0.0];
    // The last control point of a C/S (cubic) or Q/T (quadratic) segment, for S and T.
    let mut last_cubic: Option<[f64; 2]> = None;
    let mut last_quad: Option<[f64; 2]> = None;
    // The segment (from 0) of the last moveto, while nothing has been drawn from it: a moveto
    // draws nothing until a drawing segment follows it, and one that none follows is passed
    // over.
    let mut pending_move: Option<usize> = None;
    // A segment other than a moveto has been read: the subpath is under way.
    let mut drawing = false;
    for (index, segment) in svgtypes::PathParser::from(data).enumerate() {
        use svgtypes::PathSegment as S;
        let segment = segment.map_err(|e| match e {
            svgtypes::Error::InvalidNumber(pos) => invalid(number_error(data, pos)),
            e => invalid(format!("not an SVG path: {e}")),
        })?;
        let at = |abs: bool, x: f64, y: f64, from: [f64; 2]| {
            if abs {
                [x, y]
            } else {
                [from[0] + x, from[1] + y]
            }
        };
        if let S::MoveTo { abs, x, y } = segment {
            current = at(abs, x, y, current);
            start = current;
            pending_move = Some(index);
            last_cubic = None;
            last_quad = None;
            continue;
        }
        // Up to 4 cubic pieces of an arc, and the moveto's point before them.
        let mut named: Vec<[f64; 2]> = Vec::with_capacity(13);
        match pending_move.take() {
            Some(m) if drawing => {
                return Err(invalid(format!(
                    "the path has more than one subpath (a second M at segment {}); import one at a time (in Inkscape, Path › Break Apart splits them)",
                    m + 1
                )));
            }
            Some(_) => named.push(start),
            None if closed => {
                return Err(invalid(format!(
                    "segment {} follows Z without a new M; import one subpath at a time",
                    index + 1
                )));
            }
            None if !drawing => {
                return Err(invalid("the SVG path does not start with M".to_owned()));
            }
            None => {}
        }
        drawing = true;
        let (mut cubic, mut quad) = (None, None);
        match segment {
            S::MoveTo { .. } => {}
            S::LineTo { abs, x, y } => {
                current = at(abs, x, y, current);
                named.push(current);
            }
            S::HorizontalLineTo { abs, x } => {
                current = [if abs { x } else { current[0] + x }, current[1]];
                named.push(current);
            }
            S::VerticalLineTo { abs, y } => {
                current = [current[0], if abs { y } else { current[1] + y }];
                named.push(current);
            }
            S::CurveTo {
                abs,
                x1,
                y1,
                x2,
                y2,
                x,
                y,
            } => {
                let c2 = at(abs, x2, y2, current);
                named.extend([at(abs, x1, y1, current), c2]);
                current = at(abs, x, y, current);
                named.push(current);
                cubic = Some(c2);
            }
            S::SmoothCurveTo { abs, x2, y2, x, y } => {
                let c1 = reflect(last_cubic, current);
                let c2 = at(abs, x2, y2, current);
                named.extend([c1, c2]);
                current = at(abs, x, y, current);
                named.push(current);
                cubic = Some(c2);
            }
            S::Quadratic { abs, x1, y1, x, y } => {
                let c = at(abs, x1, y1, current);
                named.push(c);
                current = at(abs, x, y, current);
                named.push(current);
                quad = Some(c);
            }
            S::SmoothQuadratic { abs, x, y } => {
                let c = reflect(last_quad, current);
                named.push(c);
                current = at(abs, x, y, current);
                named.push(current);
                quad = Some(c);
            }
            S::EllipticalArc {
                abs,
                rx,
                ry,
                x_axis_rotation,
                large_arc,
                sweep,
                x,
                y,
            } => {
                let end = at(abs, x, y, current);
                named.extend(arc_points(
                    current,
                    [rx, ry],
                    x_axis_rotation,
                    large_arc,
                    sweep,
                    end,
                ));
                current = end;
            }
            S::ClosePath { .. } => {
                closed = true;
                current = start;
            }
        }
        last_cubic = cubic;
        last_quad = quad;
        for p in named {
            if !(p[0].is_finite() && p[1].is_finite()) {
                return Err(invalid(format!(
                    "segment {} has a coordinate that is not a finite number",
                    index + 1
                )));
            }
            if points.last() != Some(&p) {
                if points.len() == MAX_SVG_POINTS {
                    return Err(invalid(format!(
                        "the SVG path has more than {MAX_SVG_POINTS} points"
                    )));
                }
                points.push(p);
            }
        }
    }
    // Movetos alone name their last point, which the count below refuses.
    if !drawing && pending_move.is_some() && start.iter().all(|c| c.is_finite()) {
        points.push(start);
    }
    if placed != IDENTITY {
        for p in &mut points {
            *p = apply(placed, *p);
            if !p.iter().all(|c| c.is_finite()) {
                return Err(invalid(
                    "the SVG path's transform takes it past the range of f64".to_owned(),
                ));
            }
        }
        points.dedup();
    }
    if closed && points.len() > 1 && points.first() == points.last() {
        points.pop();
    }
    if points.len() < 2 {
        return Err(invalid(format!(
            "the SVG path has {} distinct point{}; a control polygon needs at least 2",
            points.len(),
            if points.len() == 1 { "" } else { "s" }
        )));
    }
    Ok(SvgPolygon { points, closed })
}

/// The control point implied by `S`/`T`: the previous one reflected about the current point,
/// or the current point when the previous segment was of another kind.
fn reflect(previous: Option<[f64; 2]>, current: [f64; 2]) -> [f64; 2] {
    match previous {
        Some(c) => [2.0 * current[0] - c[0], 2.0 * current[1] - c[1]],
        None => current,
    }
}

/// Why the number at character `pos` (from 1) of the path data could not be read: out of
/// range (`1e400`), or not a number.
fn number_error(data: &str, pos: usize) -> String {
    let mut token = String::new();
    for c in data.chars().skip(pos.saturating_sub(1)) {
        let after_exponent = token.ends_with(['e', 'E']);
        let sign_ok = token.is_empty() || after_exponent;
        if c.is_ascii_digit()
            || c == '.'
            || matches!(c, 'e' | 'E')
            || (matches!(c, '+' | '-') && sign_ok)
        {
            token.push(c);
        } else {
            break;
        }
    }
    match token.parse::<f64>() {
        Ok(v) if !v.is_finite() => format!(
            "not an SVG path: the number {token} at position {pos} is beyond the range of \
             numbers (±1.8e308)"
        ),
        _ => format!("not an SVG path: invalid number at position {pos}"),
    }
}
