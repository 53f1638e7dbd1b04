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

/// `v` as path data writes it, exactly: the shorter of its plain and exponent forms, each the
/// shortest text that reads back as `v` (`1e308`, not 309 digits).
fn num(v: f64) -> String {
    let plain = format!("{v}");
    let exp = format!("{v:e}");
    if exp.len() < plain.len() { exp } else { plain }
}

/// The error for an attribute value of a shape that cannot be read, saying what to write; a
/// value naming an entity (`&w;`) says that entities are not expanded.
fn unreadable(shape: &str, name: &str, value: &str, what: &str) -> SchemeError {
    if value.contains('&') {
        return invalid(format!(
            "the <{shape}>'s {name} \"{}\" uses an entity (&name;), and entities are not \
             expanded: write the {what} out",
            sanitize(value, 40)
        ));
    }
    invalid(format!(
        "the <{shape}>'s {name} \"{}\" cannot be read: write {what}",
        sanitize(value, 40)
    ))
}

/// The length attribute `name` of a `<shape>` in user units (module docs), `None` when absent.
fn length(attrs: &str, shape: &str, name: &str) -> Result<Option<f64>, SchemeError> {
    use svgtypes::LengthUnit as U;
    let Some(text) = attribute(attrs, name) else {
        return Ok(None);
    };
    let text = text.trim_matches(|c: char| c.is_ascii_whitespace());
    let what = "a number, in px or an absolute unit (in, cm, mm, pt, pc)";
    let length: svgtypes::Length = text
        .parse()
        .map_err(|_| unreadable(shape, name, text, what))?;
    let per_unit = match length.unit {
        U::None | U::Px => 1.0,
        U::In => 96.0,
        U::Cm => 96.0 / 2.54,
        U::Mm => 96.0 / 25.4,
        U::Pt => 4.0 / 3.0,
        U::Pc => 16.0,
        U::Percent | U::Em | U::Ex => {
            return Err(invalid(format!(
                "the <{shape}>'s {name} \"{}\" is relative (%, em or ex), which is not read: \
                 give it in px or an absolute unit (in, cm, mm, pt, pc)",
                sanitize(text, 40)
            )));
        }
    };
    let value = length.number * per_unit;
    if !value.is_finite() {
        return Err(invalid(format!(
            "the <{shape}>'s {name} \"{}\" is beyond the range of numbers (±1.8e308)",
            sanitize(text, 40)
        )));
    }
    Ok(Some(value))
}

/// A positive length attribute `name` of a `<shape>` (a size or radius): missing, zero or
/// negative is refused, as the shape draws nothing.
fn positive(attrs: &str, shape: &str, name: &str) -> Result<f64, SchemeError> {
    match length(attrs, shape, name)? {
        Some(v) if v > 0.0 => Ok(v),
        Some(v) => Err(invalid(format!(
            "the <{shape}>'s {name} is {}, and it draws nothing unless that is positive: give \
             it a positive {name}",
            num(v)
        ))),
        None => Err(invalid(format!(
            "the <{shape}> has no {name}, so it draws nothing: give it a positive {name}"
        ))),
    }
}

/// The error for a shape whose points are past the range of `f64`.
fn out_of_range(shape: &str) -> SchemeError {
    invalid(format!(
        "the <{shape}> reaches beyond the range of numbers (±1.8e308): bring it nearer the origin"
    ))
}

/// The path data of a `<polyline>`'s or `<polygon>`'s `points`: `M x0 y0 L x1 y1 …`, closed
/// (`Z`) for a polygon.
fn points_path(points: &str, shape: &str) -> Result<String, SchemeError> {
    let mut out = String::new();
    let mut count = 0usize;
    for number in svgtypes::NumberListParser::from(points) {
        let v = number.map_err(|_| {
            unreadable(
                shape,
                "points",
                points,
                "x,y pairs of numbers, separated by spaces or commas",
            )
        })?;
        // A closed polygon may repeat its first point last: one point over the cap.
        if count == 2 * (MAX_SVG_POINTS + 1) {
            return Err(invalid(format!(
                "the <{shape}> has more than {MAX_SVG_POINTS} points"
            )));
        }
        out.push_str(match count {
            0 => "M ",
            c if c % 2 == 0 => " L ",
            _ => " ",
        });
        out.push_str(&num(v));
        count += 1;
    }
    if count % 2 == 1 {
        return Err(invalid(format!(
            "the <{shape}>'s points list has an odd count of numbers ({count}): give every \
             point both x and y"
        )));
    }
    if count == 0 {
        return Err(invalid(format!(
            "the <{shape}>'s points list is empty, so it draws nothing: give it x,y pairs"
        )));
    }
    if shape == "polygon" {
        out.push_str(" Z");
    }
    Ok(out)
}

/// The path data of a `<line>`: from (`x1`, `y1`) to (`x2`, `y2`), each 0 when absent.
fn line_path(attrs: &str) -> Result<String, SchemeError> {
    let coordinate = |name| Ok::<_, SchemeError>(length(attrs, "line", name)?.unwrap_or(0.0));
    let [x1, y1, x2, y2] = [
        coordinate("x1")?,
        coordinate("y1")?,
        coordinate("x2")?,
        coordinate("y2")?,
    ];
    Ok(format!(
        "M {} {} L {} {}",
        num(x1),
        num(y1),
        num(x2),
        num(y2)
    ))
}

/// Whether a `<rect>`'s or `<ellipse>`'s radius `name` is given: present, and not `auto`
/// (SVG 2: as if absent, the other radius standing for it).
fn radius_given(attrs: &str, name: &str) -> bool {
    attribute(attrs, name).is_some_and(|v| v.trim() != "auto")
}

/// The path data of a `<rect>` as SVG 2 draws it (module docs): from (`x`, `y`) clockwise on
/// the screen, its corners, or with rounded corners the sides' end points and a quarter arc at
/// each corner.
fn rect_path(attrs: &str) -> Result<String, SchemeError> {
    let x = length(attrs, "rect", "x")?.unwrap_or(0.0);
    let y = length(attrs, "rect", "y")?.unwrap_or(0.0);
    let w = positive(attrs, "rect", "width")?;
    let h = positive(attrs, "rect", "height")?;
    let (right, bottom) = (x + w, y + h);
    if !(right.is_finite() && bottom.is_finite()) {
        return Err(out_of_range("rect"));
    }
    // A negative radius is as if absent (SVG 2: an invalid value is `auto`); one alone stands
    // for both; each is at most half its side.
    let radius = |name| {
        if radius_given(attrs, name) {
            Ok::<_, SchemeError>(length(attrs, "rect", name)?.filter(|v: &f64| *v >= 0.0))
        } else {
            Ok(None)
        }
    };
    let (rx, ry) = match (radius("rx")?, radius("ry")?) {
        (None, None) => (0.0, 0.0),
        (Some(r), None) | (None, Some(r)) => (r, r),
        (Some(rx), Some(ry)) => (rx, ry),
    };
    let (rx, ry) = (rx.min(w / 2.0), ry.min(h / 2.0));
    if rx == 0.0 || ry == 0.0 {
        let [x, y, right, bottom] = [x, y, right, bottom].map(num);
        return Ok(format!("M {x} {y} H {right} V {bottom} H {x} Z"));
    }
    let arc = format!("A {} {} 0 0 1", num(rx), num(ry));
    let [x, y, right, bottom, xr, yr, wr, hr] =
        [x, y, right, bottom, x + rx, y + ry, right - rx, bottom - ry].map(num);
    Ok(format!(
        "M {xr} {y} H {wr} {arc} {right} {yr} V {hr} {arc} {wr} {bottom} H {xr} {arc} {x} {hr} \
         V {yr} {arc} {xr} {y} Z"
    ))
}

/// The path data of a `<circle>` (`rx = ry = r`) or `<ellipse>` as SVG 2 draws it: four quarter
/// arcs from (`cx + rx`, `cy`) through (`cx`, `cy + ry`), (`cx - rx`, `cy`) and
/// (`cx`, `cy - ry`), closed.
fn ellipse_path(attrs: &str, shape: &str) -> Result<String, SchemeError> {
    let cx = length(attrs, shape, "cx")?.unwrap_or(0.0);
    let cy = length(attrs, shape, "cy")?.unwrap_or(0.0);
    let (rx, ry) = if shape == "circle" {
        let r = positive(attrs, shape, "r")?;
        (r, r)
    } else {
        // SVG 2: a radius left out (`auto`) is the other one.
        match (radius_given(attrs, "rx"), radius_given(attrs, "ry")) {
            (true, false) => {
                let r = positive(attrs, shape, "rx")?;
                (r, r)
            }
            (false, true) => {
                let r = positive(attrs, shape, "ry")?;
                (r, r)
            }
            _ => (positive(attrs, shape, "rx")?, positive(attrs, shape, "ry")?),
        }
    };
    let ends = [cx + rx, cx - rx, cy + ry, cy - ry];
    if !ends.iter().all(|v| v.is_finite()) {
        return Err(out_of_range(shape));
    }
    let [right, left, bottom, top] = ends.map(num);
    let (cx, cy) = (num(cx), num(cy));
    let arc = format!("A {} {} 0 0 1", num(rx), num(ry));
    Ok(format!(
        "M {right} {cy} {arc} {cx} {bottom} {arc} {left} {cy} {arc} {cx} {top} {arc} {right} {cy} Z"
    ))
}

/// The path data of a drawn element with local name `name` and attributes `attrs`, if it is a
/// shape (module docs): a `<path>`'s `d`, the equivalent path data of a basic shape; `None` for
/// another element, a `<path>` without `d` and a `<polyline>` or `<polygon>` without `points`.
fn shape_data<'a>(name: &str, attrs: &'a str) -> Result<Option<Cow<'a, str>>, SchemeError> {
    let data = match name {
        "path" => return Ok(attribute(attrs, "d").map(Cow::Borrowed)),
        "polyline" | "polygon" => match attribute(attrs, "points") {
            Some(points) => points_path(points, name)?,
            None => return Ok(None),
        },
        "line" => line_path(attrs)?,
        "rect" => rect_path(attrs)?,
        "circle" | "ellipse" => ellipse_path(attrs, name)?,
        _ => return Ok(None),
    };
    Ok(Some(Cow::Owned(data)))
}

/// The path data of `text` and where it is drawn: for an SVG file, that of its first drawn
/// shape (a `<path>`'s `d`, or the equivalent path data of a `<polyline>`, `<polygon>`,
/// `<line>`, `<rect>`, `<circle>` or `<ellipse>`) and the transforms of that element and of the
/// elements around it (an Inkscape layer's `translate`, a group's `scale` or `rotate`),
/// composed; for bare path data, the data and the identity. Elements that are not drawn are
/// passed over: inside `<defs>` and the like, or hidden (`display:none`, a hidden layer).
fn placed_path(text: &str) -> Result<(Cow<'_, str>, Affine), SchemeError> {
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
        // Only a drawn shape is read (and its faults reported); one in <defs> is passed over.
        let data = if drawn {
            shape_data(local, attrs)?
        } else {
            None
        };
        if let Some(d) = data {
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
        "the SVG file has no drawn shape (<path>, <polygon>, <polyline>, <line>, <rect>, \
         <circle> or <ellipse>; shapes inside <defs>, hidden ones and <use> copies are not read)"
            .to_owned(),
    ))
}

/// The value of attribute `name` in the text of a tag after its name. The attributes are read
/// in turn, each quoted value whole, so that text inside another attribute's value
/// (`data-note="x='1'"`) is no attribute; an unterminated quoted value is none.
fn attribute<'a>(attrs: &'a str, name: &str) -> Option<&'a str> {
    let mut rest = attrs;
    loop {
        rest = rest.trim_start_matches(|c: char| c.is_whitespace() || c == '/');
        if rest.is_empty() {
            return None;
        }
        let key_end = rest
            .find(|c: char| c.is_whitespace() || c == '=' || c == '/')
            .unwrap_or(rest.len());
        let (key, after) = rest.split_at(key_end);
        let after = after.trim_start();
        let Some(value) = after.strip_prefix('=') else {
            // A name without a value (not XML) is passed over.
            rest = after;
            continue;
        };
        let value = value.trim_start();
        let (found, next) = match value.chars().next() {
            Some(quote @ ('"' | '\'')) => {
                let body = &value[1..];
                let close = body.find(quote)?;
                (&body[..close], &body[close + 1..])
            }
            // An unquoted value (not XML) runs to the next space.
            _ => {
                let e = value.find(char::is_whitespace).unwrap_or(value.len());
                value.split_at(e)
            }
        };
        if key == name {
            return Some(found);
        }
        rest = next;
    }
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
                    "the path has more than one subpath (a second M at segment {}); import one at a time",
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

/// The control points of the elliptical arc from `from` to `to` with radii `radii`, its
/// x axis turned by `rotation` degrees, and SVG's large-arc and sweep flags, as SVG 1.1
/// appendix F.6 draws it: none for an arc that ends where it starts, the end point alone for a
/// zero radius (a straight line), otherwise, for each cubic Bézier piece of at most 90° that
/// draws it, its two control points and its end point, the last end point being `to` itself.
///
/// Radii are taken as positive and scaled up by `√Λ` when they cannot reach from one end to
/// the other (F.6.6); the centre then follows from the flags (F.6.5). A piece from angle `θ0`
/// to `θ1` of the unit circle has control points `e(θ0) + k e′(θ0)` and `e(θ1) - k e′(θ1)`,
/// `k = 4/3·tan((θ1 - θ0)/4)`, mapped by the radii, the rotation and the centre. The numbers
/// are worked at the scale of the arc (divided by its largest radius or half chord), so that a
/// finite arc does not overflow on the way; points past the range of `f64` come out infinite
/// or NaN, for the caller's check.
fn arc_points(
    from: [f64; 2],
    radii: [f64; 2],
    rotation: f64,
    large_arc: bool,
    sweep: bool,
    to: [f64; 2],
) -> Vec<[f64; 2]> {
    if from == to {
        return Vec::new();
    }
    let (rx, ry) = (radii[0].abs(), radii[1].abs());
    if rx == 0.0 || ry == 0.0 {
        return vec![to];
    }
    // F.6.5.1: half the chord (halves first: no overflow), the midpoint.
    let half = [from[0] / 2.0 - to[0] / 2.0, from[1] / 2.0 - to[1] / 2.0];
    let mid = [from[0] / 2.0 + to[0] / 2.0, from[1] / 2.0 + to[1] / 2.0];
    let scale = half[0].abs().max(half[1].abs()).max(rx).max(ry);
    let (sin, cos) = rotation.rem_euclid(360.0).to_radians().sin_cos();
    let (hx, hy) = (half[0] / scale, half[1] / scale);
    let (mut rx, mut ry) = (rx / scale, ry / scale);
    // A radius that vanishes beside the chord at this scale is zero.
    if rx == 0.0 || ry == 0.0 {
        return vec![to];
    }
    // The half chord in the ellipse's axes.
    let x1 = cos * hx + sin * hy;
    let y1 = -sin * hx + cos * hy;
    // √Λ (F.6.6.2), and the half chord's direction on the unit circle.
    let root = (x1 / rx).hypot(y1 / ry);
    // Ends nearer than f64 halves (subnormal): as good as a line.
    if root.is_nan() || root == 0.0 {
        return vec![to];
    }
    let (ux, uy) = (x1 / rx / root, y1 / ry / root);
    // F.6.5.2: the centre in the ellipse's axes, `±√(1/Λ - 1)·(rx y1/ry, -ry x1/rx)`, the
    // midpoint of the chord when the radii are scaled up to reach (F.6.6.3).
    let coef = if root >= 1.0 {
        rx *= root;
        ry *= root;
        0.0
    } else {
        let c = ((1.0 - root) * (1.0 + root)).sqrt();
        if large_arc == sweep { -c } else { c }
    };
    let (cx, cy) = (coef * rx * uy, -coef * ry * ux);
    // F.6.5.5-6: the start angle and the signed sweep, positive with the sweep flag (clockwise
    // on the screen, as SVG's y points down).
    let theta = ((y1 - cy) / ry).atan2((x1 - cx) / rx);
    let end = ((-y1 - cy) / ry).atan2((-x1 - cx) / rx);
    let mut delta = end - theta;
    if sweep && delta < 0.0 {
        delta += std::f64::consts::TAU;
    } else if !sweep && delta > 0.0 {
        delta -= std::f64::consts::TAU;
    }
    // The fewest pieces of at most 90° (a rounding's worth over is one piece).
    let pieces = ((delta.abs() / std::f64::consts::FRAC_PI_2 - 1e-9).ceil() as usize).clamp(1, 4);
    let step = delta / pieces as f64;
    let k = 4.0 / 3.0 * (step / 4.0).tan();
    // A point (u, v) of the unit circle's plane on the ellipse's: scaled by the radii, moved to
    // the centre, turned by the rotation, brought back to scale about the midpoint.
    let place = |u: f64, v: f64| {
        let (ex, ey) = (cx + rx * u, cy + ry * v);
        [
            mid[0] + scale * (cos * ex - sin * ey),
            mid[1] + scale * (sin * ex + cos * ey),
        ]
    };
    let mut out = Vec::with_capacity(3 * pieces);
    let (mut s0, mut c0) = theta.sin_cos();
    for i in 1..=pieces {
        let (s1, c1) = (theta + step * i as f64).sin_cos();
        out.push(place(c0 - k * s0, s0 + k * c0));
        out.push(place(c1 + k * s1, s1 - k * c1));
        out.push(if i == pieces { to } else { place(c1, s1) });
        (s0, c0) = (s1, c1);
    }
    out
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

    /// The error message of reading `text`, or nothing when it reads.
    fn msg(text: &str) -> String {
        parse_path(text)
            .err()
            .map(|e| e.to_string())
            .unwrap_or_default()
    }

    /// Asserts that `got` is `want` point by point within `tol` in each coordinate.
    fn assert_near(got: &[[f64; 2]], want: &[[f64; 2]], tol: f64) {
        assert_eq!(got.len(), want.len(), "{got:?}\n{want:?}");
        for (i, (a, b)) in got.iter().zip(want).enumerate() {
            assert!(
                (a[0] - b[0]).abs() <= tol && (a[1] - b[1]).abs() <= tol,
                "point {i}: {a:?} is not {b:?}\n{got:?}"
            );
        }
    }

    /// `4/3·tan(Δθ/4)` for a quarter turn: `4/3·tan(π/8) = 4/3·(√2 - 1)`.
    const K90: f64 = 4.0 / 3.0 * (std::f64::consts::SQRT_2 - 1.0);

    /// The 12 control points of a unit circle drawn as four quarter cubics from (1, 0) in
    /// SVG's positive-angle direction (through (0, 1)), the closing (1, 0) left out.
    fn unit_circle() -> Vec<[f64; 2]> {
        let k = K90;
        vec![
            [1.0, 0.0],
            [1.0, k],
            [k, 1.0],
            [0.0, 1.0],
            [-k, 1.0],
            [-1.0, k],
            [-1.0, 0.0],
            [-1.0, -k],
            [-k, -1.0],
            [0.0, -1.0],
            [k, -1.0],
            [1.0, -k],
        ]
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

    /// A circle of radius 10 drawn as two half arcs is four quarter cubics: the end points on
    /// the circle at 0°, 90°, 180° and 270° (sweep 1 turns from +x to +y, clockwise on the
    /// screen), the control points at `√(1 + k²)·r` from the centre with
    /// `k = 4/3·tan(π/8) = 0.5522847498…`, each cubic's midpoint on the circle, and no point of
    /// a cubic farther from it than 2.8e-4·r (the approximation's known worst, 2.7e-4·r).
    #[test]
    fn arcs_of_a_full_circle_are_four_quarter_cubics() {
        let r = 10.0;
        let (p, closed) = points("M 10 0 A 10 10 0 0 1 -10 0 A 10 10 0 0 1 10 0 Z");
        assert!(closed);
        assert!((K90 - 0.552_284_749_830_793_4).abs() < 1e-15);
        let want: Vec<[f64; 2]> = unit_circle().iter().map(|q| [r * q[0], r * q[1]]).collect();
        assert_near(&p, &want, 1e-12 * r);
        // The arcs' own end points exactly; the quarter points in between on the circle.
        assert_eq!(p[0], [10.0, 0.0]);
        assert_eq!(p[6], [-10.0, 0.0]);
        for (i, q) in p.iter().enumerate() {
            let d = q[0].hypot(q[1]);
            let want = if i % 3 == 0 { r } else { r * K90.hypot(1.0) };
            assert!(
                (d - want).abs() < 1e-12 * r,
                "point {i}: {d} from the centre"
            );
        }
        for piece in 0..4 {
            let b = [
                p[3 * piece],
                p[3 * piece + 1],
                p[3 * piece + 2],
                p[(3 * piece + 3) % 12],
            ];
            let at = |t: f64| {
                let s = 1.0 - t;
                let w = [s * s * s, 3.0 * s * s * t, 3.0 * s * t * t, t * t * t];
                [0, 1].map(|d| (0..4).map(|j| w[j] * b[j][d]).sum::<f64>())
            };
            let mid = at(0.5);
            let by_formula =
                [0, 1].map(|d| (b[0][d] + 3.0 * b[1][d] + 3.0 * b[2][d] + b[3][d]) / 8.0);
            assert!(
                (mid[0] - by_formula[0]).abs() < 1e-12 && (mid[1] - by_formula[1]).abs() < 1e-12
            );
            assert!((by_formula[0].hypot(by_formula[1]) - r).abs() < 1e-12 * r);
            let worst = (0..=1000)
                .map(|i| {
                    let q = at(f64::from(i) / 1000.0);
                    (q[0].hypot(q[1]) - r).abs()
                })
                .fold(0.0, f64::max);
            assert!(
                worst < 2.8e-4 * r && worst > 2.7e-4 * r,
                "piece {piece}: {worst}"
            );
        }
    }

    /// The four arcs of radius 10 from (10, 0) to (0, 10), by hand: the small arc about (0, 0)
    /// or (10, 10) as the sweep flag turns, the large (270°) one about the other centre, in
    /// three quarter cubics.
    #[test]
    fn the_sweep_and_large_arc_flags_choose_the_arc() {
        let k = 10.0 * K90;
        let arc = |flags: &str| points(&format!("M 10 0 A 10 10 0 {flags} 0 10")).0;
        // Small, sweep 1: a quarter about (0, 0) through +x+y.
        assert_near(
            &arc("0 1"),
            &[[10.0, 0.0], [10.0, k], [k, 10.0], [0.0, 10.0]],
            1e-12,
        );
        // Small, sweep 0: a quarter about (10, 10), bowed towards the origin.
        assert_near(
            &arc("0 0"),
            &[[10.0, 0.0], [10.0 - k, 0.0], [0.0, 10.0 - k], [0.0, 10.0]],
            1e-12,
        );
        // Large, sweep 1: 270° about (10, 10), through (20, 10) and (10, 20).
        assert_near(
            &arc("1 1"),
            &[
                [10.0, 0.0],
                [10.0 + k, 0.0],
                [20.0, 10.0 - k],
                [20.0, 10.0],
                [20.0, 10.0 + k],
                [10.0 + k, 20.0],
                [10.0, 20.0],
                [10.0 - k, 20.0],
                [0.0, 10.0 + k],
                [0.0, 10.0],
            ],
            1e-12,
        );
        // Large, sweep 0: 270° about (0, 0), through (0, -10) and (-10, 0).
        assert_near(
            &arc("1 0"),
            &[
                [10.0, 0.0],
                [10.0, -k],
                [k, -10.0],
                [0.0, -10.0],
                [-k, -10.0],
                [-10.0, -k],
                [-10.0, 0.0],
                [-10.0, k],
                [-k, 10.0],
                [0.0, 10.0],
            ],
            1e-12,
        );
        // A half circle turns through +y with sweep 1 and through -y with sweep 0.
        assert_near(
            &points("M 10 0 A 10 10 0 0 0 -10 0").0,
            &[
                [10.0, 0.0],
                [10.0, -k],
                [k, -10.0],
                [0.0, -10.0],
                [-k, -10.0],
                [-10.0, -k],
                [-10.0, 0.0],
            ],
            1e-12,
        );
    }

    /// An ellipse of radii 20 and 10 turned by 30° about the origin, `e(t) = R(30°)(20 cos t,
    /// 10 sin t)`: the arc from `e(0°)` to `e(135°)` is two pieces of 67.5° with their end points
    /// on it and control points `R(30°)(20 (cos t - k sin t), 10 (sin t + k cos t))` (and the
    /// mirror at the piece's end), `k = 4/3·tan(67.5°/4)`; the large arc the other way is three
    /// pieces of 75°.
    #[test]
    fn a_rotated_ellipse_arc_keeps_its_points_on_the_ellipse() {
        let (s30, c30) = (0.5, 3f64.sqrt() / 2.0);
        let turn = |u: f64, v: f64| {
            [
                c30 * 20.0 * u - s30 * 10.0 * v,
                s30 * 20.0 * u + c30 * 10.0 * v,
            ]
        };
        let e = |deg: f64| {
            let (s, c) = deg.to_radians().sin_cos();
            turn(c, s)
        };
        let on_ellipse = |p: [f64; 2]| {
            let (u, v) = (c30 * p[0] + s30 * p[1], -s30 * p[0] + c30 * p[1]);
            (u / 20.0).powi(2) + (v / 10.0).powi(2)
        };
        let (a, b) = (e(0.0), e(135.0));
        let pieces = |from: f64, step: f64, n: usize| {
            let k = 4.0 / 3.0 * (step.to_radians() / 4.0).tan();
            let mut want = vec![e(from)];
            for i in 0..n {
                let (t0, t1) = (
                    (from + step * i as f64).to_radians(),
                    (from + step * (i + 1) as f64).to_radians(),
                );
                want.push(turn(t0.cos() - k * t0.sin(), t0.sin() + k * t0.cos()));
                want.push(turn(t1.cos() + k * t1.sin(), t1.sin() - k * t1.cos()));
                want.push(e(from + step * (i + 1) as f64));
            }
            want
        };
        let small = points(&format!(
            "M {} {} A 20 10 30 0 1 {} {}",
            a[0], a[1], b[0], b[1]
        ))
        .0;
        assert_near(&small, &pieces(0.0, 67.5, 2), 1e-12);
        assert_eq!(small[6], b);
        for i in [0, 3, 6] {
            assert!(
                (on_ellipse(small[i]) - 1.0).abs() < 1e-12,
                "{i}: {}",
                on_ellipse(small[i])
            );
        }
        let large = points(&format!(
            "M {} {} A 20 10 30 1 0 {} {}",
            a[0], a[1], b[0], b[1]
        ))
        .0;
        assert_near(&large, &pieces(0.0, -75.0, 3), 1e-12);
        for i in [0, 3, 6, 9] {
            assert!(
                (on_ellipse(large[i]) - 1.0).abs() < 1e-12,
                "{i}: {}",
                on_ellipse(large[i])
            );
        }
        // The rotation counts modulo 360°, either way.
        let turned = points(&format!(
            "M {} {} A 20 10 -330 0 1 {} {}",
            a[0], a[1], b[0], b[1]
        ))
        .0;
        assert_near(&turned, &small, 1e-12);
    }

    /// Radii too small to reach are scaled up (`M0 0 A 1 1 0 0 1 10 0` is a half circle of
    /// radius 5 about (5, 0), through (5, -5)); negative radii count as positive; a zero radius
    /// is a straight line; an arc back to its start point draws nothing.
    #[test]
    fn radii_are_corrected_and_degenerate_arcs_are_lines_or_nothing() {
        let k = 5.0 * K90;
        let half = [
            [0.0, 0.0],
            [0.0, -k],
            [5.0 - k, -5.0],
            [5.0, -5.0],
            [5.0 + k, -5.0],
            [10.0, -k],
            [10.0, 0.0],
        ];
        let (p, closed) = points("M0 0 A 1 1 0 0 1 10 0");
        assert!(!closed);
        assert_near(&p, &half, 1e-12);
        for q in [p[0], p[3], p[6]] {
            assert!(((q[0] - 5.0).hypot(q[1]) - 5.0).abs() < 1e-12);
        }
        // Any too-small radii and rotation give the same circle; sweep 0 goes through (5, 5).
        assert_near(&points("M0 0 A 2 2 45 1 1 10 0").0, &half, 1e-12);
        let below: Vec<[f64; 2]> = half.iter().map(|q| [q[0], -q[1]]).collect();
        assert_near(&points("M0 0 A 1 1 0 0 0 10 0").0, &below, 1e-12);
        assert_eq!(
            points("M 10 0 A -10 -10 0 0 1 0 10"),
            points("M 10 0 A 10 10 0 0 1 0 10")
        );
        assert_eq!(
            points("M 0 0 A 0 5 0 0 1 10 0").0,
            vec![[0.0, 0.0], [10.0, 0.0]]
        );
        assert_eq!(
            points("M 0 0 A 5 0 0 1 1 10 0").0,
            vec![[0.0, 0.0], [10.0, 0.0]]
        );
        assert_eq!(
            points("M 0 0 L 10 0 A 5 5 0 1 1 10 0 L 10 10").0,
            vec![[0.0, 0.0], [10.0, 0.0], [10.0, 10.0]]
        );
    }

    /// A relative arc counts from the current point; one of 60° is one cubic with
    /// `k = 4/3·tan(15°)`; an `S` or `T` after an arc takes the current point as its first
    /// control point (nothing to reflect).
    #[test]
    fn relative_and_short_arcs_and_what_follows_them() {
        assert_eq!(
            points("M 10 0 a 10 10 0 0 1 -10 10"),
            points("M 10 0 A 10 10 0 0 1 0 10")
        );
        let (s60, c60) = (3f64.sqrt() / 2.0, 0.5);
        let k = 4.0 / 3.0 * 15f64.to_radians().tan();
        assert!((k - 0.357_265_589_908_163_6).abs() < 1e-15);
        let (p, _) = points(&format!(
            "M 10 0 A 10 10 0 0 1 {} {}",
            10.0 * c60,
            10.0 * s60
        ));
        assert_near(
            &p,
            &[
                [10.0, 0.0],
                [10.0, 10.0 * k],
                [10.0 * (c60 + k * s60), 10.0 * (s60 - k * c60)],
                [5.0, 10.0 * s60],
            ],
            1e-12,
        );
        let (p, _) = points("M 10 0 A 10 10 0 0 1 0 10 S -10 20 -10 30");
        assert_eq!(p.len(), 6, "{p:?}");
        assert_eq!(p[3..], [[0.0, 10.0], [-10.0, 20.0], [-10.0, 30.0]]);
        let (p, _) = points("M 10 0 A 10 10 0 0 1 0 10 T -10 30");
        assert_eq!(p[3..], [[0.0, 10.0], [-10.0, 30.0]]);
    }

    /// Arcs count towards the cap like any point: half circles of 6 points each, 12 000 and 1
    /// points for 1000 round trips, the cap's error past a million.
    #[test]
    fn a_path_of_many_arcs_meets_the_point_cap() {
        let trips = |n: usize| format!("M 0 0{}", " a 1 1 0 0 1 0 2 a 1 1 0 0 1 0 -2".repeat(n));
        assert_eq!(points(&trips(1000)).0.len(), 12_001);
        assert_eq!(
            msg(&trips(MAX_SVG_POINTS / 12 + 1)),
            format!("the SVG path has more than {MAX_SVG_POINTS} points")
        );
    }

    /// A moveto that nothing follows, or only another moveto, draws nothing and is passed
    /// over; a second subpath that draws is refused.
    #[test]
    fn a_moveto_that_draws_nothing_is_passed_over() {
        let square = (vec![[10.0, 10.0], [30.0, 10.0], [30.0, 30.0]], true);
        assert_eq!(points("M 10,10 L 30,10 L 30,30 Z M 50,50"), square);
        assert_eq!(
            points("M 10,10 L 30,10 L 30,30 Z M 50,50 m 5 5 M 1 1"),
            square
        );
        let file = r#"<svg><path d="M 10,10 L 30,10 L 30,30 Z M 50,50"/></svg>"#;
        assert_eq!(points(file), square);
        assert_eq!(
            points("M 0 0 L 1 0 m 5 5"),
            (vec![[0.0, 0.0], [1.0, 0.0]], false)
        );
        // Movetos before the drawing: the last one starts it (relative ones count on).
        assert_eq!(
            points("M 9 9 m 1 1 L 20 20"),
            (vec![[10.0, 10.0], [20.0, 20.0]], false)
        );
        assert_eq!(
            msg("M 10,10 L 30,10 Z M 50,50 L 60 60"),
            "the path has more than one subpath (a second M at segment 4); import one at a time"
        );
        assert!(msg("M 0 0 L 1 1 M 5 5 Z").contains("more than one subpath"));
        assert!(msg("M 0 0 L 1 1 M 5 5 M 6 6 L 7 7").contains("a second M at segment 4"));
        assert!(msg("M 0 0 L 1 1 Z L 5 5").contains("follows Z without a new M"));
    }

    #[test]
    fn a_whole_svg_file_reads_its_first_shape() {
        let file = r#"<?xml version="1.0"?>
<svg xmlns="http://www.w3.org/2000/svg" width="100" height="100">
  <title>a drawing</title>
  <path id="p1" style="fill:none" d="M 0,0 L 10,0 10,10"/>
  <path d="M 5 5 L 6 6"/>
</svg>"#;
        assert_eq!(
            points(file),
            (vec![[0.0, 0.0], [10.0, 0.0], [10.0, 10.0]], false)
        );
        // In document order: a rect before the path is the shape read.
        let file = file.replace(
            "<title>a drawing</title>",
            r#"<rect width="4" height="2"/>"#,
        );
        assert_eq!(
            points(&file),
            (vec![[0.0, 0.0], [4.0, 0.0], [4.0, 2.0], [0.0, 2.0]], true)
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
  <g transform="rotate(90)"><text>1</text></g>
  <g transform="scale(2)"><path transform="translate(100,0)" d="M0 0 L10 0 L10 10"/></g>
</svg>"#;
        let (p, closed) = points(svg);
        assert!(!closed);
        assert_eq!(p, vec![[200.0, 0.0], [220.0, 0.0], [220.0, 20.0]]);
        // A rotation by 90° about (1, 0), in a layer moved by (0, 5): (x, y) ↦ (1 - y, x - 1 + 5).
        let svg = r#"<svg><g transform="translate(0 5)"><g transform="rotate(90 1 0)">
  <path d="M 1 0 L 3 0 L 3 2"/></g></g></svg>"#;
        let (p, _) = points(svg);
        assert_near(&p, &[[1.0, 5.0], [1.0, 7.0], [-1.0, 7.0]], 1e-12);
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
        // A `>` in an attribute value does not end the tag; an attribute's name inside
        // another's value is no attribute.
        let quoted =
            r#"<svg><path id="x>y" data-d=' d="M 9 9 L 9 8"' d="M 0 0 L 1 0 L 1 1"/></svg>"#;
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
        // Shapes in <defs> or hidden ones are passed over, faults and all.
        let svg = r#"<svg><defs><rect width="0" height="1"/></defs><rect width="5" height="5" style="display:none"/>
  <line x1="1" y1="2" x2="3" y2="4"/></svg>"#;
        assert_eq!(points(svg), (vec![[1.0, 2.0], [3.0, 4.0]], false));
    }

    /// Each basic shape in a group with a transform, against its points by hand; `k` is
    /// `4/3·tan(π/8)` times the radius.
    #[test]
    fn basic_shapes_read_as_svg_draws_them() {
        let shape = |group: &str, element: &str| {
            points(&format!(
                r#"<svg xmlns="http://www.w3.org/2000/svg"><g transform="{group}">{element}</g></svg>"#
            ))
        };
        // A rect from (x, y) along +x then +y, mapped by (x, y) ↦ (2x + 10, 2y).
        let rect = r#"<rect x="1" y="2" width="3" height="4"/>"#;
        assert_eq!(
            shape("translate(10 0) scale(2)", rect),
            (
                vec![[12.0, 4.0], [18.0, 4.0], [18.0, 12.0], [12.0, 12.0]],
                true
            )
        );
        assert_eq!(
            path_data(&format!("<svg>{rect}</svg>")).expect("data"),
            "M 1 2 H 4 V 6 H 1 Z"
        );
        // Rounded corners (ry as rx): each side's ends and a quarter arc about (8, 2), (8, 4),
        // (2, 4) and (2, 2), moved by (100, 0).
        let k = 2.0 * K90;
        let (p, closed) = shape(
            "translate(100 0)",
            r#"<rect width="10" height="6" rx="2"/>"#,
        );
        assert!(closed);
        let want: Vec<[f64; 2]> = [
            [2.0, 0.0],
            [8.0, 0.0],
            [8.0 + k, 0.0],
            [10.0, 2.0 - k],
            [10.0, 2.0],
            [10.0, 4.0],
            [10.0, 4.0 + k],
            [8.0 + k, 6.0],
            [8.0, 6.0],
            [2.0, 6.0],
            [2.0 - k, 6.0],
            [0.0, 4.0 + k],
            [0.0, 4.0],
            [0.0, 2.0],
            [0.0, 2.0 - k],
            [2.0 - k, 0.0],
        ]
        .iter()
        .map(|q| [q[0] + 100.0, q[1]])
        .collect();
        assert_near(&p, &want, 1e-12);
        // Radii past half the sides are clamped (rx 10 → 2, ry as rx → 3): an ellipse about
        // (2, 3) from its top, the zero-length sides dropped.
        let (p, _) = shape("", r#"<rect width="4" height="6" rx="10"/>"#);
        let ellipse_from_top = [
            [2.0, 0.0],
            [2.0 + 2.0 * K90, 0.0],
            [4.0, 3.0 - 3.0 * K90],
            [4.0, 3.0],
            [4.0, 3.0 + 3.0 * K90],
            [2.0 + 2.0 * K90, 6.0],
            [2.0, 6.0],
            [2.0 - 2.0 * K90, 6.0],
            [0.0, 3.0 + 3.0 * K90],
            [0.0, 3.0],
            [0.0, 3.0 - 3.0 * K90],
            [2.0 - 2.0 * K90, 0.0],
        ];
        assert_near(&p, &ellipse_from_top, 1e-12);
        // A negative radius is as if absent.
        assert_eq!(
            shape("", r#"<rect width="4" height="2" rx="-1"/>"#).0,
            vec![[0.0, 0.0], [4.0, 0.0], [4.0, 2.0], [0.0, 2.0]]
        );
        // A circle about (5, 5) of radius 2, moved by (10, 20): 12 points about (15, 25).
        let (p, closed) = shape("translate(10,20)", r#"<circle cx="5" cy="5" r="2"/>"#);
        assert!(closed);
        let about = |c: [f64; 2], rx: f64, ry: f64, s: f64| -> Vec<[f64; 2]> {
            unit_circle()
                .iter()
                .map(|q| [s * (c[0] + rx * q[0]), s * (c[1] + ry * q[1])])
                .collect()
        };
        assert_near(&p, &about([15.0, 25.0], 2.0, 2.0, 1.0), 1e-12);
        assert_eq!(p[0], [17.0, 25.0]);
        assert_eq!(p[3], [15.0, 27.0]);
        // An ellipse about (1, 2), radii 4 and 3, scaled by 2.
        let (p, closed) = shape("scale(2)", r#"<ellipse cx="1" cy="2" rx="4" ry="3"/>"#);
        assert!(closed);
        assert_near(&p, &about([1.0, 2.0], 4.0, 3.0, 2.0), 1e-12);
        // An ellipse with one radius is a circle of it (SVG 2's auto).
        for one in [r#"<ellipse ry="3"/>"#, r#"<ellipse rx="auto" ry="3"/>"#] {
            assert_near(&shape("", one).0, &about([0.0, 0.0], 3.0, 3.0, 1.0), 1e-12);
        }
        assert_eq!(
            shape("", r#"<rect width="4" height="6" rx="auto" ry="10"/>"#).0,
            shape("", r#"<rect width="4" height="6" rx="10"/>"#).0
        );
        // A line turned by 90°: (x, y) ↦ (-y, x).
        let (p, closed) = shape("rotate(90)", r#"<line x1="1" y1="2" x2="3" y2="5"/>"#);
        assert!(!closed);
        assert_near(&p, &[[-2.0, 1.0], [-5.0, 3.0]], 1e-12);
        // A polygon and a polyline, numbers separated by commas, spaces or both.
        assert_eq!(
            shape("translate(0 -1)", r#"<polygon points="0,0,4,0 4 ,3"/>"#),
            (vec![[0.0, -1.0], [4.0, -1.0], [4.0, 2.0]], true)
        );
        assert_eq!(
            shape("scale(-1 1)", r#"<polyline points=" 1 1, 2 1e0, 2,-3 "/>"#),
            (vec![[-1.0, 1.0], [-2.0, 1.0], [-2.0, -3.0]], false)
        );
    }

    /// Lengths in px and absolute units at 96 per inch; relative ones, sizes that draw nothing
    /// and malformed numbers are refused naming the attribute.
    #[test]
    fn shape_lengths_and_their_faults() {
        let shape = |element: &str| format!("<svg>{element}</svg>");
        let (p, _) = points(&shape(
            r#"<rect x="72pt" y="6pc" width="1in" height="25.4mm"/>"#,
        ));
        assert_near(
            &p,
            &[[96.0, 96.0], [192.0, 96.0], [192.0, 192.0], [96.0, 192.0]],
            1e-12,
        );
        let (p, _) = points(&shape(r#"<line x1="2.54cm" x2="10px" y2=" 3 "/>"#));
        assert_near(&p, &[[96.0, 0.0], [10.0, 3.0]], 1e-12);
        let m = |e: &str| msg(&shape(e));
        assert_eq!(
            m(r#"<rect width="50%" height="10"/>"#),
            "the <rect>'s width \"50%\" is relative (%, em or ex), which is not read: give it in \
             px or an absolute unit (in, cm, mm, pt, pc)"
        );
        assert!(m(r#"<circle r="2em"/>"#).contains("the <circle>'s r \"2em\" is relative"));
        assert_eq!(
            m(r#"<rect width="10" height="wide"/>"#),
            "the <rect>'s height \"wide\" cannot be read: write a number, in px or an absolute \
             unit (in, cm, mm, pt, pc)"
        );
        assert_eq!(
            m("<rect/>"),
            "the <rect> has no width, so it draws nothing: give it a positive width"
        );
        assert_eq!(
            m(r#"<rect width="3" height="0"/>"#),
            "the <rect>'s height is 0, and it draws nothing unless that is positive: give it a \
             positive height"
        );
        assert!(m(r#"<rect width="-3" height="1"/>"#).contains("width is -3"));
        assert!(m(r#"<circle cx="1"/>"#).contains("the <circle> has no r"));
        assert!(m(r#"<circle r="0"/>"#).contains("r is 0"));
        assert!(m(r#"<ellipse rx="-1" ry="2"/>"#).contains("the <ellipse>'s rx is -1"));
        assert!(m("<ellipse/>").contains("the <ellipse> has no rx"));
        assert_eq!(
            m(r#"<polygon points="0 0 1 0 1"/>"#),
            "the <polygon>'s points list has an odd count of numbers (5): give every point both x \
             and y"
        );
        assert!(
            m(r#"<polyline points="0 0 1 x"/>"#)
                .starts_with("the <polyline>'s points \"0 0 1 x\" cannot be read")
        );
        assert!(m(r#"<polygon points=""/>"#).contains("points list is empty"));
        assert!(
            m(r#"<rect x="1e308" width="1e308" height="1"/>"#).contains("reaches beyond the range")
        );
        assert!(m(r#"<circle cy="-1e308" r="1e308"/>"#).contains("reaches beyond the range"));
        assert!(m(r#"<rect width="1e400" height="1"/>"#).contains("cannot be read"));
        assert!(m(r#"<line x1="3" y1="3" x2="3" y2="3"/>"#).contains("1 distinct point"));
        assert!(m("<text>hi</text>").contains("no drawn shape"));
        let entity = r#"<?xml version="1.0"?><!DOCTYPE svg [<!ENTITY w "4">]><svg><rect width="&w;" height="1"/></svg>"#;
        assert!(
            msg(entity).contains("uses an entity (&name;), and entities are not expanded"),
            "{}",
            msg(entity)
        );
        // A shape past f64 once placed says so.
        assert!(
            m(r#"<g transform="scale(1e300)"><circle r="1e10"/></g>"#)
                .contains("takes it past the range of f64")
        );
    }

    #[test]
    fn what_cannot_be_read_says_why() {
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
        // An arc that passes the range of f64: the long way round a circle of radius 1e308
        // about (1.25e308, ±…) reaches x = 2.25e308; the half circle from -1e308 to 1e308 stays
        // in range.
        assert!(parse_path("M -1e308 0 A 1e308 1e308 0 0 1 1e308 0").is_ok());
        assert_eq!(
            msg("M 1e308 0 A 1e308 1e308 0 1 1 1.5e308 0"),
            "segment 2 has a coordinate that is not a finite number"
        );
        assert!(msg("M 0 0 A 1 1 0 2 1 5 5").starts_with("not an SVG path"));
        assert!(msg("<svg><desc/></svg>").contains("no drawn shape"));
        assert_eq!(
            msg(""),
            "there is no path data (the file is empty, or its path's d attribute is)"
        );
        assert_eq!(
            msg("M 1 1"),
            "the SVG path has 1 distinct point; a control polygon needs at least 2"
        );
    }

    /// Numbers for arcs and shapes: the edges of f64 (zeros, the largest, subnormals) and
    /// ordinary ones.
    fn number() -> impl Strategy<Value = f64> {
        prop_oneof![
            1 => Just(0.0),
            1 => Just(-0.0),
            1 => Just(1e308),
            1 => Just(-1e308),
            1 => Just(f64::MAX),
            1 => Just(f64::MIN_POSITIVE),
            1 => Just(5e-324),
            1 => Just(1e-300),
            8 => -100.0..100.0f64,
            2 => proptest::num::f64::NORMAL | proptest::num::f64::SUBNORMAL | proptest::num::f64::ZERO,
        ]
    }

    /// Attribute values: numbers written out (with units), and text near a number.
    fn attribute_value() -> impl Strategy<Value = String> {
        prop_oneof![
            4 => number().prop_map(num),
            1 => (
                number(),
                prop::sample::select(vec!["px", "mm", "in", "pt", "%", "em", "q"])
            )
                .prop_map(|(v, u)| format!("{}{u}", num(v))),
            1 => "[-+0-9.eE%a-z ,]{0,12}",
        ]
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
            match parse_path(&text) {
                Ok(p) => prop_assert!(p.points.iter().all(|q| q.iter().all(|c| c.is_finite()))),
                Err(e) => {
                    let m = e.to_string();
                    prop_assert!(!m.is_empty() && !m.contains('\n'), "{m:?}");
                }
            }
        }

        /// Any arc, with any flags and radii (0, subnormal, 1e308, …), relative or not: finite
        /// points or a one-line error.
        #[test]
        fn any_arc_gives_finite_points_or_one_line(
            start in (number(), number()),
            radii in (number(), number()),
            rotation in number(),
            flags in (any::<bool>(), any::<bool>()),
            end in (number(), number()),
            relative in any::<bool>(),
        ) {
            let text = format!(
                "M {} {} {} {} {} {} {} {} {} {} L 0 0",
                num(start.0), num(start.1), if relative { 'a' } else { 'A' },
                num(radii.0), num(radii.1), num(rotation), u8::from(flags.0), u8::from(flags.1),
                num(end.0), num(end.1)
            );
            match parse_path(&text) {
                Ok(p) => prop_assert!(p.points.len() >= 2 && p.points.iter().all(|q| q.iter().all(|c| c.is_finite()))),
                Err(e) => {
                    let m = e.to_string();
                    prop_assert!(!m.is_empty() && !m.contains('\n'), "{m:?}");
                }
            }
        }

        /// The arc conversion itself on any floats, NaN and infinities too: no panic, at most
        /// four pieces, and the last point the end point itself.
        #[test]
        fn arc_points_take_any_floats(
            from in (any::<f64>(), any::<f64>()),
            radii in (any::<f64>(), any::<f64>()),
            rotation in any::<f64>(),
            flags in (any::<bool>(), any::<bool>()),
            to in (any::<f64>(), any::<f64>()),
        ) {
            let (from, to) = ([from.0, from.1], [to.0, to.1]);
            let p = arc_points(from, [radii.0, radii.1], rotation, flags.0, flags.1, to);
            prop_assert!(p.len() <= 12 && (p.is_empty() || p.len() == 1 || p.len().is_multiple_of(3)));
            if let Some(last) = p.last() {
                prop_assert!(last[0].to_bits() == to[0].to_bits() && last[1].to_bits() == to[1].to_bits());
            }
        }

        /// An ordinary arc drawn backwards (ends swapped, the sweep flag flipped) is the same
        /// curve: the same on-curve points, in reverse order.
        #[test]
        fn an_arc_backwards_is_the_same_curve(
            from in (-1e3..1e3f64, -1e3..1e3f64),
            to in (-1e3..1e3f64, -1e3..1e3f64),
            radii in (1e-2..1e3f64, 1e-2..1e3f64),
            rotation in -360.0..360.0f64,
            flags in (any::<bool>(), any::<bool>()),
        ) {
            let (from, to) = ([from.0, from.1], [to.0, to.1]);
            let there = arc_points(from, [radii.0, radii.1], rotation, flags.0, flags.1, to);
            let back = arc_points(to, [radii.0, radii.1], rotation, flags.0, !flags.1, from);
            prop_assert_eq!(there.len(), back.len());
            let scale = radii.0.max(radii.1).max(from[0].abs()).max(from[1].abs()).max(to[0].abs()).max(to[1].abs());
            let on_curve = |p: &[[f64; 2]], start: [f64; 2]| {
                let mut v = vec![start];
                v.extend(p.iter().skip(2).step_by(3));
                v
            };
            let mut back_points = on_curve(&back, to);
            back_points.reverse();
            for (a, b) in on_curve(&there, from).iter().zip(&back_points) {
                prop_assert!((a[0] - b[0]).abs() < 1e-6 * scale && (a[1] - b[1]).abs() < 1e-6 * scale, "{a:?} {b:?}");
            }
        }

        /// Any basic shape with any attribute values (numbers at f64's edges, units, text), in
        /// a group that may scale it past f64: finite points or a one-line error.
        #[test]
        fn any_shape_gives_finite_points_or_one_line(
            shape in prop::sample::select(vec!["rect", "circle", "ellipse", "line", "polygon", "polyline"]),
            values in proptest::collection::vec(attribute_value(), 6),
            points in "[-+0-9.eE, ]{0,40}",
            group in prop::sample::select(vec!["", "scale(2)", "scale(1e300)", "rotate(30)", "translate(1e308 0)"]),
        ) {
            let names = match shape {
                "rect" => vec!["x", "y", "width", "height", "rx", "ry"],
                "circle" => vec!["cx", "cy", "r"],
                "ellipse" => vec!["cx", "cy", "rx", "ry"],
                "line" => vec!["x1", "y1", "x2", "y2"],
                _ => vec![],
            };
            let mut attrs: String = names.iter().zip(&values).map(|(n, v)| format!(" {n}=\"{v}\"")).collect();
            if names.is_empty() {
                attrs = format!(" points=\"{points}\"");
            }
            let svg = format!("<svg><g transform=\"{group}\"><{shape}{attrs}/></g></svg>");
            match parse_svg_bytes(svg.as_bytes()) {
                Ok(p) => prop_assert!(p.points.len() >= 2 && p.points.iter().all(|q| q.iter().all(|c| c.is_finite()))),
                Err(e) => {
                    let m = e.to_string();
                    prop_assert!(!m.is_empty() && !m.contains('\n'), "{m:?}");
                }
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
