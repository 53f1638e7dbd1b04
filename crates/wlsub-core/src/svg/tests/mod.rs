//! The SVG reader against hand-computed coordinates and closed forms: path data and arcs here,
//! files, shapes and arbitrary input in [`files`].

mod files;

use super::*;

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
        let by_formula = [0, 1].map(|d| (b[0][d] + 3.0 * b[1][d] + 3.0 * b[2][d] + b[3][d]) / 8.0);
        assert!((mid[0] - by_formula[0]).abs() < 1e-12 && (mid[1] - by_formula[1]).abs() < 1e-12);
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
    let on_curve = |points: &[[f64; 2]]| {
        for (i, p) in points.iter().enumerate().step_by(3) {
            assert!(
                (on_ellipse(*p) - 1.0).abs() < 1e-12,
                "{i}: {}",
                on_ellipse(*p)
            );
        }
    };
    on_curve(&small);
    let large = points(&format!(
        "M {} {} A 20 10 30 1 0 {} {}",
        a[0], a[1], b[0], b[1]
    ))
    .0;
    assert_near(&large, &pieces(0.0, -75.0, 3), 1e-12);
    on_curve(&large);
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
        "the path has more than one subpath (a second M at segment 4); import one at a time (in Inkscape, Path › Break Apart splits them)"
    );
    assert!(msg("M 0 0 L 1 1 M 5 5 Z").contains("more than one subpath"));
    assert!(msg("M 0 0 L 1 1 M 5 5 M 6 6 L 7 7").contains("a second M at segment 4"));
    assert!(msg("M 0 0 L 1 1 Z L 5 5").contains("follows Z without a new M"));
}
