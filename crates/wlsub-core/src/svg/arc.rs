//! Elliptical arcs as cubic Bézier pieces (SVG 1.1 appendix F.6).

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
pub(super) fn arc_points(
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
