//! Whole SVG files: the first drawn shape, its transforms, the basic shapes and their
//! lengths, and arbitrary markup and numbers.

use super::super::markup::num;
use super::super::*;
use super::{K90, assert_near, msg, points, unit_circle};
use proptest::prelude::*;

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
    let quoted = r#"<svg><path id="x>y" data-d=' d="M 9 9 L 9 8"' d="M 0 0 L 1 0 L 1 1"/></svg>"#;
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
    // A file cut short inside a tag, a comment or a CDATA section says where, not that it
    // has no shape.
    assert_eq!(
        msg("<svg viewBox=\"0 0 9 9\">\n\n<path d=\"M10 10 L 20"),
        "the SVG file is cut short: the tag <path> (no closing '>') at line 3 does not end"
    );
    assert_eq!(
        msg("\n<svg>\n<!-- a note"),
        "the SVG file is cut short: a comment (<!--) at line 3 does not end"
    );
    assert!(msg("<svg><![CDATA[ x").contains("a <![CDATA[ section at line 1 does not end"));
    // Cut after the first shape: the shape is read.
    assert!(parse_svg_bytes(b"<svg><path d=\"M0 0 L1 1\"/><path d=\"M0").is_ok());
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

/// A polygon of at least two finite points, or a one-line error: what any input must give.
fn polygon_or_one_line(read: Result<SvgPolygon, SchemeError>) -> Result<(), TestCaseError> {
    match read {
        Ok(p) => prop_assert!(
            p.points.len() >= 2 && p.points.iter().all(|q| q.iter().all(|c| c.is_finite()))
        ),
        Err(e) => {
            let m = e.to_string();
            prop_assert!(!m.is_empty() && !m.contains('\n'), "{m:?}");
        }
    }
    Ok(())
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(512))]
    #[test]
    fn any_text_gives_a_polygon_or_one_line(text in any::<String>()) {
        polygon_or_one_line(parse_path(&text))?;
    }

    #[test]
    fn any_bytes_give_a_polygon_or_one_line(bytes in proptest::collection::vec(any::<u8>(), 0..300)) {
        match parse_svg_bytes(&bytes) {
            Err(e) => {
                let m = e.to_string();
                prop_assert!(!m.is_empty() && !m.contains('\n'), "{m:?}");
            }
            // What was read is counted among the file's shapes.
            Ok(_) => prop_assert!(drawn_shapes_in_bytes(&bytes) >= 1),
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
        polygon_or_one_line(parse_path(&text))?;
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
        let read = parse_svg_bytes(svg.as_bytes());
        if read.is_ok() {
            prop_assert_eq!(drawn_shapes_in_bytes(svg.as_bytes()), 1);
        }
        polygon_or_one_line(read)?;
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

/// The drawn shapes are counted as the import reads them: in document order, passing over
/// what is not drawn, bare path data as one, up to one that cannot be read.
#[test]
fn drawn_shapes_are_counted_as_the_import_reads_them() {
    let count = |text: &str| drawn_shapes_in_bytes(text.as_bytes());
    assert_eq!(count("M 0 0 L 1 1"), 1);
    assert_eq!(count("<svg><desc/></svg>"), 0);
    assert_eq!(
        count(
            r#"<svg><g style="display:none"><path d="M0 0 L1 1"/></g><defs><circle r="1"/></defs>
               <path d="M0 0 L1 1"/><g><rect width="1" height="2"/></g><polygon points="0 0 1 0 1 1"/></svg>"#
        ),
        3
    );
    // A third shape that cannot be read ends the count at two.
    assert_eq!(
        count(
            r#"<svg><circle r="1"/><line x2="1"/><rect width="x" height="1"/><circle r="2"/></svg>"#
        ),
        2
    );
    // A file with a BOM counts as it reads.
    assert_eq!(count("\u{feff}<svg><circle r=\"1\"/></svg>"), 1);
}
