//! SVG paths as control polygons: the shapes designers draw in Inkscape, brought in as points.
//!
//! A path's data (`d`) is read with the `svgtypes` parser. Every point the path names becomes a
//! control point, in order: the end points of `M`, `L`, `H`, `V`, and of `C`/`Q` segments with
//! their control points before them (`S`/`T` with the reflected control point they imply);
//! relative forms count from the current point as SVG says. `Z` closes the polygon (a last point
//! equal to the first is dropped). Equal consecutive points are kept once. Arcs (`A`) and a
//! second subpath are refused with the reason.
//!
//! The input may be the path data itself or a whole SVG file, whose first `<path>` element's
//! `d` attribute is read, placed by the `transform` attributes of that element and of the
//! elements around it (an affine map takes control points to the control points of the mapped
//! curve, so the polygon is mapped point by point).

use crate::error::{SchemeError, sanitize};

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

/// The path data of `text`: the `d` attribute of the first `<path>` element of an SVG file, or
/// `text` itself when it is not markup.
pub fn path_data(text: &str) -> Result<std::borrow::Cow<'_, str>, SchemeError> {
    placed_path(text).map(|(d, _)| d)
}

/// An affine map of the plane as SVG writes it, `[a, b, c, d, e, f]`:
/// `(x, y) ↦ (a x + c y + e, b x + d y + f)`.
type Affine = [f64; 6];

const IDENTITY: Affine = [1.0, 0.0, 0.0, 1.0, 0.0, 0.0];

/// `outer ∘ inner`.
fn compose(outer: Affine, inner: Affine) -> Affine {
    let [a, b, c, d, e, f] = outer;
    let [p, q, r, s, t, u] = inner;
    [
        a * p + c * q,
        b * p + d * q,
        a * r + c * s,
        b * r + d * s,
        a * t + c * u + e,
        b * t + d * u + f,
    ]
}

fn apply(m: Affine, p: [f64; 2]) -> [f64; 2] {
    [
        m[0] * p[0] + m[2] * p[1] + m[4],
        m[1] * p[0] + m[3] * p[1] + m[5],
    ]
}

/// The `transform` attribute of a tag's attributes (the identity without one).
fn transform_of(attrs: &str) -> Result<Affine, SchemeError> {
    let Some(text) = attribute(attrs, "transform") else {
        return Ok(IDENTITY);
    };
    let t: svgtypes::Transform = text.parse().map_err(|e| {
        invalid(format!(
            "the transform \"{}\" cannot be read: {e}",
            sanitize(text, 60)
        ))
    })?;
    Ok([t.a, t.b, t.c, t.d, t.e, t.f])
}

/// Where the tag whose text starts `tag` (after its `<`) ends: its `>`, not one inside a
/// quoted attribute value (`data-note="a > b"`).
fn tag_end(tag: &str) -> usize {
    let mut quote = None;
    for (i, c) in tag.char_indices() {
        match (quote, c) {
            (None, '"' | '\'') => quote = Some(c),
            (Some(q), c) if c == q => quote = None,
            (None, '>') => return i,
            _ => {}
        }
    }
    tag.len()
}

/// Whether a tag's attributes hide it and what it holds: `display="none"`,
/// `visibility="hidden"` (or `collapse`), as attributes or in its `style` (a hidden Inkscape
/// layer is a group with `style="display:none"`).
fn hidden(attrs: &str) -> bool {
    let says = |key: &str, values: &[&str]| {
        let direct = attribute(attrs, key).map(str::trim);
        let styled = attribute(attrs, "style").and_then(|style| {
            style.split(';').find_map(|decl| {
                let (k, v) = decl.split_once(':')?;
                (k.trim() == key).then(|| v.trim())
            })
        });
        [direct, styled]
            .into_iter()
            .flatten()
            .any(|v| values.iter().any(|w| v.eq_ignore_ascii_case(w)))
    };
    says("display", &["none"]) || says("visibility", &["hidden", "collapse"])
}

/// The path data of a `<polyline>` or `<polygon>`'s `points`: `M x0 y0 L x1 y1 …`, closed for
/// a polygon.
fn points_path(points: &str, closed: bool) -> String {
    let mut out = String::from("M ");
    out.push_str(points.trim());
    // After the first pair, lines: a second number pair with no command is a line in SVG.
    if closed {
        out.push_str(" Z");
    }
    out
}

/// The path data of `text` and where it is drawn: for an SVG file, the `d` attribute of its
/// first drawn `<path>` (or the points of a `<polyline>` or `<polygon>`) and the transforms of
/// that element and of the elements around it (an Inkscape layer's `translate`, a group's
/// `scale` or `rotate`), composed; for bare path data, the data and the identity. Elements
/// that are not drawn are passed over: inside `<defs>` and the like, or hidden
/// (`display:none`, a hidden layer).
fn placed_path(text: &str) -> Result<(std::borrow::Cow<'_, str>, Affine), SchemeError> {
    use std::borrow::Cow;
    let t = text.trim_start_matches('\u{feff}').trim();
    if !t.starts_with('<') {
        return Ok((Cow::Borrowed(t), IDENTITY));
    }
    // The elements open at this point, outermost first: their transforms, and whether they
    // are drawn (what is inside `<defs>` or a `<symbol>`, `<clipPath>`, `<mask>`, `<pattern>`
    // or `<marker>` is not drawn where it stands).
    let mut open: Vec<(Affine, bool)> = Vec::new();
    const UNDRAWN: [&str; 6] = ["defs", "symbol", "clipPath", "mask", "pattern", "marker"];
    let mut rest = t;
    while let Some(at) = rest.find('<') {
        let tag = &rest[at + 1..];
        // Comments, declarations and processing instructions hold no elements.
        let skip_to = |end: &str| tag.find(end).map_or(tag.len(), |e| e + end.len());
        if tag.starts_with("!--") {
            rest = &tag[skip_to("-->")..];
            continue;
        }
        if tag.starts_with("![CDATA[") {
            rest = &tag[skip_to("]]>")..];
            continue;
        }
        let end = tag_end(tag);
        let body = &tag[..end];
        rest = &tag[(end + 1).min(tag.len())..];
        if body.starts_with(['?', '!']) {
            continue;
        }
        if body.starts_with('/') {
            open.pop();
            continue;
        }
        let name_end = body
            .find(|c: char| c.is_whitespace() || c == '/')
            .unwrap_or(body.len());
        let (name, attrs) = body.split_at(name_end);
        // `svg:path` as `path` (files that write the SVG namespace with a prefix).
        let local = name.rsplit_once(':').map_or(name, |(_, l)| l);
        let drawn =
            open.last().is_none_or(|&(_, d)| d) && !UNDRAWN.contains(&local) && !hidden(attrs);
        let data = match local {
            "path" => attribute(attrs, "d").map(Cow::Borrowed),
            "polyline" | "polygon" => {
                attribute(attrs, "points").map(|p| Cow::Owned(points_path(p, local == "polygon")))
            }
            _ => None,
        };
        if drawn && let Some(d) = data {
            let placed = open
                .iter()
                .map(|&(m, _)| m)
                .chain(std::iter::once(transform_of(attrs)?))
                .fold(IDENTITY, compose);
            return Ok((d, placed));
        }
        if !body.ends_with('/') {
            open.push((transform_of(attrs)?, drawn));
        }
    }
    Err(invalid(
        "the SVG file has no drawn <path>, <polyline> or <polygon> (shapes inside <defs>, \
         hidden ones and <use> copies are not read)"
            .to_owned(),
    ))
}

/// The value of attribute `name` in the text of a tag.
fn attribute<'a>(attrs: &'a str, name: &str) -> Option<&'a str> {
    let mut rest = attrs;
    while let Some(at) = rest.find(name) {
        let before = rest[..at].chars().next_back();
        let after = rest[at + name.len()..].trim_start();
        if before.is_some_and(char::is_whitespace)
            && let Some(value) = after.strip_prefix('=')
        {
            let value = value.trim_start();
            let quote = value.chars().next()?;
            if quote == '"' || quote == '\'' {
                let body = &value[1..];
                return body.find(quote).map(|e| &body[..e]);
            }
        }
        rest = &rest[at + name.len()..];
    }
    None
}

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

/// Reads the control polygon of an SVG path (path data or a whole SVG file).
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
    if !lead.is_empty() && !lead.starts_with(['M', 'm']) {
        return Err(invalid("the SVG path does not start with M".to_owned()));
    }
    let mut points: Vec<[f64; 2]> = Vec::new();
    let mut closed = false;
    let mut current = [0.0, 0.0];
    let mut start = [0.0, 0.0];
    // The last control point of a C/S (cubic) or Q/T (quadratic) segment, for S and T.
    let mut last_cubic: Option<[f64; 2]> = None;
    let mut last_quad: Option<[f64; 2]> = None;
    let mut started = false;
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
        let is_move = matches!(segment, S::MoveTo { .. });
        if closed && !is_move {
            return Err(invalid(format!(
                "segment {} follows Z without a new M; import one subpath at a time",
                index + 1
            )));
        }
        if is_move && started {
            return Err(invalid(format!(
                "the path has more than one subpath (a second M at segment {}); import one at a time",
                index + 1
            )));
        }
        let mut named: Vec<[f64; 2]> = Vec::with_capacity(3);
        let (mut cubic, mut quad) = (None, None);
        match segment {
            S::MoveTo { abs, x, y } => {
                current = at(abs, x, y, current);
                start = current;
                named.push(current);
            }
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
            S::EllipticalArc { .. } => {
                return Err(invalid(format!(
                    "segment {} is an arc (A), which has no control points; convert it to curves first (Inkscape: Path > Object to Path)",
                    index + 1
                )));
            }
            S::ClosePath { .. } => {
                closed = true;
                current = start;
            }
        }
        if !started && !is_move {
            return Err(invalid("the SVG path does not start with M".to_owned()));
        }
        started = true;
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

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    fn points(text: &str) -> (Vec<[f64; 2]>, bool) {
        let p = parse_path(text).expect("path");
        (p.points, p.closed)
    }

    #[test]
    fn lines_and_their_relative_forms() {
        let abs = points("M 10 20 L 30 20 H 50 V 60 Z");
        let rel = points("m10,20 l20,0 h20 v40 z");
        let expect = vec![[10.0, 20.0], [30.0, 20.0], [50.0, 20.0], [50.0, 60.0]];
        assert_eq!(abs, (expect.clone(), true));
        assert_eq!(rel, (expect, true));
        // Implicit line-tos after M, and a path back to its start before Z.
        assert_eq!(
            points("M0 0 1 0 1 1 0 0Z"),
            (vec![[0.0, 0.0], [1.0, 0.0], [1.0, 1.0]], true)
        );
        assert_eq!(points("M0 0 L1 0 L1 0 L2 5").0.len(), 3);
    }

    #[test]
    fn curves_give_their_control_points() {
        // C: both control points then the end; c counts from the current point.
        let c = points("M0 0 C 1 2, 3 4, 5 6 c 1 0 2 0 3 1");
        assert_eq!(
            c.0,
            vec![
                [0.0, 0.0],
                [1.0, 2.0],
                [3.0, 4.0],
                [5.0, 6.0],
                [6.0, 6.0],
                [7.0, 6.0],
                [8.0, 7.0]
            ]
        );
        assert!(!c.1);
        let q = points("M0 0 Q 1 1 2 0 q 1 -1 2 0");
        assert_eq!(
            q.0,
            vec![[0.0, 0.0], [1.0, 1.0], [2.0, 0.0], [3.0, -1.0], [4.0, 0.0]]
        );
        // S and T reflect the previous control point about the current point.
        let s = points("M0 0 C 0 1 1 1 1 0 S 2 -1 2 0");
        assert_eq!(s.0[4], [1.0, -1.0]);
        let t = points("M0 0 Q 1 1 2 0 T 4 0");
        assert_eq!(t.0[3], [3.0, -1.0]);
    }

    #[test]
    fn a_whole_svg_file_reads_its_first_path() {
        let file = r#"<?xml version="1.0"?>
<svg xmlns="http://www.w3.org/2000/svg" width="100" height="100">
  <rect x="0" y="0" width="10" height="10"/>
  <path id="p1" style="fill:none" d="M 0,0 L 10,0 10,10"/>
  <path d="M 5 5 L 6 6"/>
</svg>"#;
        assert_eq!(
            points(file),
            (vec![[0.0, 0.0], [10.0, 0.0], [10.0, 10.0]], false)
        );
        let up = parse_path("M 1 2 L 3 4").expect("path").y_up();
        assert_eq!(up.points, vec![[1.0, -2.0], [3.0, -4.0]]);
    }

    /// A path is placed where a browser draws it: its own transform inside those of the groups
    /// around it (the outer applied last), and not those of groups closed before it; a
    /// comment that mentions a path is no element. The points are those a browser's
    /// `getCTM` gives, worked out by hand.
    #[test]
    fn transforms_of_the_path_and_its_groups_place_it() {
        let svg = r#"<svg xmlns="http://www.w3.org/2000/svg">
  <!-- <path d="M 9 9 L 8 8"/> -->
  <g transform="rotate(90)"><rect width="1" height="1"/></g>
  <g transform="scale(2)"><path transform="translate(100,0)" d="M0 0 L10 0 L10 10"/></g>
</svg>"#;
        let (p, closed) = points(svg);
        assert!(!closed);
        assert_eq!(p, vec![[200.0, 0.0], [220.0, 0.0], [220.0, 20.0]]);
        // A rotation by 90° about (1, 0), in a layer moved by (0, 5): (x, y) ↦ (1 - y, x - 1 + 5).
        let svg = r#"<svg><g transform="translate(0 5)"><g transform="rotate(90 1 0)">
  <path d="M 1 0 L 3 0 L 3 2"/></g></g></svg>"#;
        let (p, _) = points(svg);
        let want = [[1.0, 5.0], [1.0, 7.0], [-1.0, 7.0]];
        for (a, b) in p.iter().zip(want) {
            assert!(
                (a[0] - b[0]).abs() < 1e-12 && (a[1] - b[1]).abs() < 1e-12,
                "{p:?}"
            );
        }
        assert_eq!(p.len(), 3);
        // A path in <defs> is not drawn there: the first drawn path is read; a prefixed
        // namespace reads as the plain one.
        let svg = r#"<svg:svg xmlns:svg="http://www.w3.org/2000/svg"><svg:defs>
  <svg:path id="p" d="M 50 50 L 60 60"/></svg:defs><svg:path d="M 1 2 L 3 4"/></svg:svg>"#;
        assert_eq!(points(svg).0, vec![[1.0, 2.0], [3.0, 4.0]]);
        let e = parse_path(r#"<svg><path transform="twist(3)" d="M 0 0 L 1 1"/></svg>"#)
            .expect_err("bad transform")
            .to_string();
        assert!(
            e.contains("the transform \"twist(3)\" cannot be read"),
            "{e}"
        );
    }

    #[test]
    fn hidden_shapes_are_passed_over_and_polylines_read() {
        // A hidden layer (Inkscape's group with display:none), a hidden path, an invisible
        // one: the drawn path after them is read.
        let svg = r#"<svg xmlns="http://www.w3.org/2000/svg">
  <g inkscape:groupmode="layer" style="display:none"><path d="M 9 9 L 8 8"/></g>
  <path style="fill:none; display : none" d="M 7 7 L 6 6"/>
  <path visibility="hidden" d="M 5 5 L 4 4"/>
  <path data-note="a > b" d="M 1 2 L 3 4"/></svg>"#;
        let p = parse_path(svg).expect("path");
        assert_eq!(p.points, vec![[1.0, 2.0], [3.0, 4.0]]);
        // A `>` in an attribute value does not end the tag.
        let quoted = r#"<svg><path id="x>y" d="M 0 0 L 1 0 L 1 1"/></svg>"#;
        assert_eq!(parse_path(quoted).expect("path").points.len(), 3);
        // Straight-segment shapes as Illustrator writes them.
        let line = r#"<svg><polyline points="0,0 10,0 10,5" fill="none"/></svg>"#;
        let p = parse_path(line).expect("polyline");
        assert_eq!(p.points, vec![[0.0, 0.0], [10.0, 0.0], [10.0, 5.0]]);
        assert!(!p.closed);
        let gon = r#"<svg><g transform="translate(1 1)"><polygon points="0 0 2 0 1 2"/></g></svg>"#;
        let p = parse_path(gon).expect("polygon");
        assert_eq!(p.points, vec![[1.0, 1.0], [3.0, 1.0], [2.0, 3.0]]);
        assert!(p.closed);
    }

    #[test]
    fn what_cannot_be_read_says_why() {
        let msg = |t: &str| {
            parse_path(t)
                .err()
                .map(|e| e.to_string())
                .unwrap_or_default()
        };
        assert!(msg("M0 0 A 5 5 0 0 1 10 0").contains("is an arc (A)"));
        assert!(msg("M0 0 L1 1 M 5 5 L 6 6").contains("more than one subpath"));
        assert!(msg("M 0 0").contains("1 distinct point;"));
        assert!(msg("L 1 1 L 2 2").contains("does not start with M"));
        assert!(msg("M 1e308 0 l 1e308 0").contains("not a finite number"));
        assert!(msg("M 0 0 X 1").starts_with("not an SVG path"));
        assert_eq!(
            msg("M 0 0 L 1e400 0"),
            "not an SVG path: the number 1e400 at position 9 is beyond the range of numbers \
             (±1.8e308)"
        );
        assert_eq!(
            msg("M 0 0 L -2E+999-1 0"),
            "not an SVG path: the number -2E+999 at position 9 is beyond the range of numbers \
             (±1.8e308)"
        );
        assert!(msg("<svg><rect/></svg>").contains("no drawn <path>"));
        assert_eq!(
            msg(""),
            "there is no path data (the file is empty, or its path's d attribute is)"
        );
        assert_eq!(
            msg("M 1 1"),
            "the SVG path has 1 distinct point; a control polygon needs at least 2"
        );
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(512))]
        #[test]
        fn any_text_gives_a_polygon_or_one_line(text in any::<String>()) {
            match parse_path(&text) {
                Ok(p) => prop_assert!(p.points.len() >= 2 && p.points.iter().all(|q| q.iter().all(|c| c.is_finite()))),
                Err(e) => {
                    let m = e.to_string();
                    prop_assert!(!m.is_empty() && !m.contains('\n'), "{m:?}");
                }
            }
        }

        #[test]
        fn any_bytes_give_a_polygon_or_one_line(bytes in proptest::collection::vec(any::<u8>(), 0..300)) {
            if let Err(e) = parse_svg_bytes(&bytes) {
                let m = e.to_string();
                prop_assert!(!m.is_empty() && !m.contains('\n'), "{m:?}");
            }
        }

        #[test]
        fn path_like_text_gives_a_polygon_or_one_line(
            text in "[MmLlHhVvCcSsQqTtAaZz0-9 ,.eE+-]{0,80}",
        ) {
            if let Err(e) = parse_path(&text) {
                let m = e.to_string();
                prop_assert!(!m.is_empty() && !m.contains('\n'), "{m:?}");
            }
        }
    }

    /// Files that are not UTF-8 text say what they are; a path written with an entity says
    /// that entities are not expanded (and none is: no "billion laughs").
    #[test]
    fn svg_files_that_are_not_plain_text_say_what_they_are() {
        let svg = r#"<svg xmlns="http://www.w3.org/2000/svg"><path d="M 0 0 L 1 0 L 1 1"/></svg>"#;
        assert_eq!(
            parse_svg_bytes(svg.as_bytes()).expect("svg").points.len(),
            3
        );
        let msg = |b: &[u8]| {
            parse_svg_bytes(b)
                .err()
                .map(|e| e.to_string())
                .unwrap_or_default()
        };
        assert!(msg(&[0x1f, 0x8b, 8, 0, 0]).contains("gzip-compressed"));
        let utf16: Vec<u8> = [0xFF, 0xFE]
            .into_iter()
            .chain(svg.encode_utf16().flat_map(u16::to_le_bytes))
            .collect();
        assert!(msg(&utf16).contains("UTF-16"));
        let entity = r#"<?xml version="1.0"?><!DOCTYPE svg [<!ENTITY p "M 0 0 L 1 1">]><svg><path d="&p;"/></svg>"#;
        assert!(
            msg(entity.as_bytes()).contains("entities are not expanded"),
            "{}",
            msg(entity.as_bytes())
        );
        // A byte-order mark is no fault.
        let bom: Vec<u8> = b"\xEF\xBB\xBF"
            .iter()
            .chain(svg.as_bytes())
            .copied()
            .collect();
        assert!(parse_svg_bytes(&bom).is_ok());
    }
}
