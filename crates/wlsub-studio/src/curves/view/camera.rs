//! The view transform of a 2D view: the camera (centre and zoom, world to screen and back,
//! zoom about the pointer, pan, fit to a box) and the frame, the part of the world plane a view
//! shows and how many points of a curve it draws.

use crate::document::ZOOM_RANGE;
use egui::{Pos2, Rect, Vec2};
use wlsub_render::View2d;

/// A camera of a 2D view.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Camera2d {
    /// The world point at the centre of the view.
    pub center: [f64; 2],
    /// Zoom: logical points per world unit.
    pub points_per_unit: f64,
}

impl Default for Camera2d {
    fn default() -> Self {
        Camera2d {
            center: [0.0, 0.0],
            points_per_unit: 100.0,
        }
    }
}

impl Camera2d {
    /// The screen position of world point `p` in a view occupying `rect`.
    pub fn to_screen(&self, rect: Rect, p: [f64; 2]) -> Pos2 {
        let c = rect.center();
        Pos2::new(
            c.x + ((p[0] - self.center[0]) * self.points_per_unit) as f32,
            c.y - ((p[1] - self.center[1]) * self.points_per_unit) as f32,
        )
    }

    /// The world point under screen position `pos`.
    pub fn to_world(&self, rect: Rect, pos: Pos2) -> [f64; 2] {
        let c = rect.center();
        [
            self.center[0] + f64::from(pos.x - c.x) / self.points_per_unit,
            self.center[1] - f64::from(pos.y - c.y) / self.points_per_unit,
        ]
    }

    /// Zooms by `factor` keeping the world point under `pos` in place.
    pub fn zoom_about(&mut self, rect: Rect, pos: Pos2, factor: f64) {
        if !(factor.is_finite() && factor > 0.0) {
            return;
        }
        let before = self.to_world(rect, pos);
        self.points_per_unit = (self.points_per_unit * factor).clamp(ZOOM_RANGE.0, ZOOM_RANGE.1);
        let after = self.to_world(rect, pos);
        self.center = [
            self.center[0] + before[0] - after[0],
            self.center[1] + before[1] - after[1],
        ];
    }

    /// Moves the view by a screen offset.
    pub fn pan(&mut self, delta: Vec2) {
        self.center[0] -= f64::from(delta.x) / self.points_per_unit;
        self.center[1] += f64::from(delta.y) / self.points_per_unit;
    }

    /// Shows the box `min..max` in a view of size `size` with a margin.
    pub fn fit(&mut self, size: Vec2, min: [f64; 2], max: [f64; 2]) {
        let finite = min.iter().chain(&max).all(|v| v.is_finite());
        if !finite || min[0] > max[0] || min[1] > max[1] {
            *self = Camera2d::default();
            return;
        }
        let w = (max[0] - min[0]).max(1e-9);
        let h = (max[1] - min[1]).max(1e-9);
        let (w, h) = if w < 1e-6 && h < 1e-6 {
            (2.0, 2.0)
        } else {
            (w, h)
        };
        let usable = [
            f64::from(size.x.max(50.0)) * 0.86,
            f64::from(size.y.max(50.0)) * 0.86,
        ];
        self.points_per_unit = (usable[0] / w)
            .min(usable[1] / h)
            .clamp(ZOOM_RANGE.0, ZOOM_RANGE.1);
        self.center = [0.5 * (min[0] + max[0]), 0.5 * (min[1] + max[1])];
    }

    /// The renderer's view for a view occupying `rect` at `pixels_per_point`.
    pub fn view2d(&self, rect: Rect, pixels_per_point: f32) -> View2d {
        View2d {
            center: self.center,
            pixels_per_unit: self.points_per_unit * f64::from(pixels_per_point),
            size_px: [
                (rect.width() * pixels_per_point).round(),
                (rect.height() * pixels_per_point).round(),
            ],
        }
    }
}

/// The part of the world plane a view shows and how many points of a curve it draws.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Frame {
    /// The lower-left corner in world coordinates.
    pub min: [f64; 2],
    /// The upper-right corner in world coordinates.
    pub max: [f64; 2],
    /// The most points of one curve worth drawing ([`crate::curves::cache::draw_budget`]).
    pub budget: usize,
}

impl Frame {
    /// What `camera` shows in `rect` (logical points, `ppp` physical pixels per point), drawing
    /// `curves` refined curves.
    pub fn of(camera: &Camera2d, rect: Rect, ppp: f32, curves: usize) -> Self {
        let a = camera.to_world(rect, rect.left_bottom());
        let b = camera.to_world(rect, rect.right_top());
        Frame {
            min: [a[0].min(b[0]), a[1].min(b[1])],
            max: [a[0].max(b[0]), a[1].max(b[1])],
            budget: crate::curves::cache::draw_budget(rect.width() * ppp, curves),
        }
    }

    /// Whether world point `p` is inside.
    pub fn contains(&self, p: [f64; 2]) -> bool {
        (self.min[0]..=self.max[0]).contains(&p[0]) && (self.min[1]..=self.max[1]).contains(&p[1])
    }
}
