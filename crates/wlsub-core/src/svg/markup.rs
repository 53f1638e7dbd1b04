//! The markup around a path: the first drawn shape of an SVG file, its attributes and
//! transforms, and the path data of the basic shapes.

use std::borrow::Cow;

use super::{MAX_SVG_POINTS, invalid};
use crate::error::{SchemeError, sanitize};

/// An affine map of the plane as SVG writes it, `[a, b, c, d, e, f]`:
/// `(x, y) ↦ (a x + c y + e, b x + d y + f)`.
pub(super) type Affine = [f64; 6];

pub(super) const IDENTITY: Affine = [1.0, 0.0, 0.0, 1.0, 0.0, 0.0];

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

pub(super) fn apply(m: Affine, p: [f64; 2]) -> [f64; 2] {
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
pub(super) fn num(v: f64) -> String {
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
pub(super) fn placed_path(text: &str) -> Result<(Cow<'_, str>, Affine), SchemeError> {
    let mut first = None;
    drawn_shapes(text, |d, placed| {
        first = Some((d, placed));
        false
    })?;
    first.ok_or_else(|| {
        invalid(
            "the SVG file has no drawn shape (<path>, <polygon>, <polyline>, <line>, <rect>, \
             <circle> or <ellipse>; shapes inside <defs>, hidden ones and <use> copies are not \
             read)"
                .to_owned(),
        )
    })
}

/// How many shapes [`placed_path`] could have read: the drawn shapes of an SVG file in
/// document order, up to the first it cannot read (1 for bare path data, 0 for none).
pub(super) fn drawn_shape_count(text: &str) -> usize {
    let mut count = 0;
    let _ = drawn_shapes(text, |_, _| {
        count += 1;
        true
    });
    count
}

/// Calls `found` with the path data of each drawn shape of `text` and where it is drawn, in
/// document order, while it returns `true` (bare path data is one shape, drawn as it is).
fn drawn_shapes<'a>(
    text: &'a str,
    mut found: impl FnMut(Cow<'a, str>, Affine) -> bool,
) -> Result<(), SchemeError> {
    let t = text.trim_start_matches('\u{feff}').trim();
    if !t.starts_with('<') {
        found(Cow::Borrowed(t), IDENTITY);
        return Ok(());
    }
    // The elements open at this point, outermost first: their transforms, and whether they
    // are drawn (what is inside `<defs>` or a `<symbol>`, `<clipPath>`, `<mask>`, `<pattern>`
    // or `<marker>` is not drawn where it stands).
    let mut open: Vec<(Affine, bool)> = Vec::new();
    const UNDRAWN: [&str; 6] = ["defs", "symbol", "clipPath", "mask", "pattern", "marker"];
    // The line of a place in `t` (a suffix of it), counted in `text`, for messages.
    let lead = text.len() - text.trim_start_matches('\u{feff}').trim_start().len();
    let line_of = |suffix: &str| {
        let at = lead + (t.len() - suffix.len());
        text[..at.min(text.len())].matches('\n').count() + 1
    };
    let cut_short = |what: String, suffix: &str| {
        invalid(format!(
            "the SVG file is cut short: {what} at line {} does not end",
            line_of(suffix)
        ))
    };
    let mut rest = t;
    while let Some(at) = rest.find('<') {
        let tag = &rest[at + 1..];
        // Comments, declarations and processing instructions hold no elements.
        let skip_to = |end: &str| tag.find(end).map(|e| e + end.len());
        if tag.starts_with("!--") {
            let Some(to) = skip_to("-->") else {
                return Err(cut_short("a comment (<!--)".to_owned(), tag));
            };
            rest = &tag[to..];
            continue;
        }
        if tag.starts_with("![CDATA[") {
            let Some(to) = skip_to("]]>") else {
                return Err(cut_short("a <![CDATA[ section".to_owned(), tag));
            };
            rest = &tag[to..];
            continue;
        }
        let end = tag_end(tag);
        if end == tag.len() {
            let name: String = tag
                .chars()
                .take_while(|c| !c.is_whitespace() && *c != '/' && *c != '>')
                .take(40)
                .collect();
            return Err(cut_short(
                format!("the tag <{}> (no closing '>')", sanitize(&name, 40)),
                tag,
            ));
        }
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
            if !found(d, placed) {
                return Ok(());
            }
        }
        if !body.ends_with('/') {
            open.push((transform_of(attrs)?, drawn));
        }
    }
    Ok(())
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
