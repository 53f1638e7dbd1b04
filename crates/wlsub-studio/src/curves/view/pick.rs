//! Picking in a 2D view: what is under the pointer (a control point, a polygon edge, or empty
//! space) and where a click on empty space adds a point.

use egui::{Pos2, Rect};

use super::Camera2d;
use crate::document::Document;
use crate::widgets::PICK_RADIUS;

/// Pixel distance within which a pointer picks a polygon edge.
pub const EDGE_PICK_DISTANCE: f32 = 6.0;

/// What is under the pointer.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Hit {
    /// A control point.
    Point {
        /// The curve.
        curve: usize,
        /// The point.
        index: usize,
    },
    /// A polygon edge from point `index` to the next one.
    Edge {
        /// The curve.
        curve: usize,
        /// The edge's first point.
        index: usize,
        /// The world position on the edge nearest the pointer.
        at: [f64; 2],
    },
    /// Nothing.
    Empty {
        /// The world position.
        at: [f64; 2],
    },
}

fn distance_to_segment(p: Pos2, a: Pos2, b: Pos2) -> (f32, f32) {
    let ab = b - a;
    let len2 = ab.length_sq();
    let t = if len2 > 0.0 {
        ((p - a).dot(ab) / len2).clamp(0.0, 1.0)
    } else {
        0.0
    };
    ((a + ab * t - p).length(), t)
}

/// What is under screen position `pos` in a view of `rect`.
pub fn hit_test(doc: &Document, camera: &Camera2d, rect: Rect, pos: Pos2) -> Hit {
    let mut best: Option<(f32, Hit)> = None;
    for (ci, curve) in doc.curves.iter().enumerate() {
        for (i, p) in curve.points.iter().enumerate() {
            let d = camera.to_screen(rect, *p).distance(pos);
            if d <= PICK_RADIUS && best.is_none_or(|(bd, _)| d < bd) {
                best = Some((
                    d,
                    Hit::Point {
                        curve: ci,
                        index: i,
                    },
                ));
            }
        }
    }
    if let Some((_, hit)) = best {
        return hit;
    }
    if doc.view.control_polygon {
        let mut best_edge: Option<(f32, Hit)> = None;
        for (ci, curve) in doc.curves.iter().enumerate() {
            let n = curve.points.len();
            let edges = if curve.closed && n > 2 {
                n
            } else {
                n.saturating_sub(1)
            };
            for i in 0..edges {
                let a = curve.points[i];
                let b = curve.points[(i + 1) % n];
                let (d, t) =
                    distance_to_segment(pos, camera.to_screen(rect, a), camera.to_screen(rect, b));
                if d <= EDGE_PICK_DISTANCE && best_edge.is_none_or(|(bd, _)| d < bd) {
                    let t = f64::from(t);
                    let at = [a[0] + t * (b[0] - a[0]), a[1] + t * (b[1] - a[1])];
                    best_edge = Some((
                        d,
                        Hit::Edge {
                            curve: ci,
                            index: i,
                            at,
                        },
                    ));
                }
            }
        }
        if let Some((_, hit)) = best_edge {
            return hit;
        }
    }
    Hit::Empty {
        at: camera.to_world(rect, pos),
    }
}

/// Where a click on empty space adds a point to `curve`: the nearer end of an open curve.
pub(super) fn append_index(doc: &Document, curve: usize, at: [f64; 2]) -> usize {
    let Some(c) = doc.curves.get(curve) else {
        return 0;
    };
    let n = c.points.len();
    let d = |p: [f64; 2]| (p[0] - at[0]).hypot(p[1] - at[1]);
    if c.closed && n >= 3 {
        // Into the edge whose detour through the new point is shortest, so a closed polygon
        // grows without a crossing edge back to its start.
        let detour = |i: usize| {
            let (a, b) = (c.points[i], c.points[(i + 1) % n]);
            d(a) + d(b) - (a[0] - b[0]).hypot(a[1] - b[1])
        };
        let best = (0..n)
            .min_by(|&i, &j| detour(i).total_cmp(&detour(j)))
            .unwrap_or(n - 1);
        return best + 1;
    }
    if c.closed || n < 2 {
        return n;
    }
    if d(c.points[0]) < d(c.points[n - 1]) {
        0
    } else {
        n
    }
}
