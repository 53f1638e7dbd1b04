//! An orbit camera for the 3D view (world +z is up).

use std::f32::consts::{FRAC_PI_2, FRAC_PI_4, PI, TAU};

use glam::{Mat4, Vec2, Vec3, Vec4Swizzles};

/// Largest |pitch| in radians (89°): the camera never looks straight up or down.
const MAX_PITCH: f32 = FRAC_PI_2 - PI / 180.0;
/// Smallest orbit distance.
const MIN_DISTANCE: f32 = 1e-20;
/// Largest orbit distance.
const MAX_DISTANCE: f32 = 1e20;
/// Near plane distance as a fraction of the orbit distance.
const NEAR_FRACTION: f32 = 1e-2;
/// Orbit speed in radians per dragged pixel.
const ORBIT_RAD_PER_PX: f32 = 0.008;
/// Extra room left around a box by [`OrbitCamera::fit`].
const FIT_MARGIN: f32 = 1.05;

/// A camera orbiting `target` at `distance`, with world +z up.
///
/// The eye sits at `target + distance * (cos pitch cos yaw, cos pitch sin yaw, sin pitch)`;
/// so `yaw = -π/2, pitch = 0` looks along +y with +x to the right.
/// The projection is a perspective with an infinite far plane and reversed
/// depth (1 at the near plane, 0 at infinity). Out-of-range or non-finite
/// fields (which are public) are clamped or replaced by defaults wherever they
/// are used, so no method returns NaN for finite inputs.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct OrbitCamera {
    /// The point orbited around and looked at.
    pub target: Vec3,
    /// Distance from the eye to `target` (clamped to `1e-20..=1e20`: the near plane is a share of it, so a
    /// cage of any size that `f32` holds can be framed).
    pub distance: f32,
    /// Rotation about world +z, radians.
    pub yaw: f32,
    /// Elevation above the xy plane, radians (clamped to ±89°).
    pub pitch: f32,
    /// Vertical field of view, radians (clamped to 1°..=170°).
    pub fov_y: f32,
}

impl Default for OrbitCamera {
    fn default() -> Self {
        Self {
            target: Vec3::ZERO,
            distance: 5.0,
            yaw: -FRAC_PI_2 + 0.5,
            pitch: 0.5,
            fov_y: FRAC_PI_4,
        }
    }
}

/// Camera frame: eye and unit axes.
struct Frame {
    eye: Vec3,
    forward: Vec3,
    right: Vec3,
    up: Vec3,
}

fn finite_or(v: f32, default: f32) -> f32 {
    if v.is_finite() { v } else { default }
}

fn sane_aspect(aspect: f32) -> f32 {
    if aspect.is_finite() && aspect > 0.0 {
        aspect.clamp(1e-4, 1e4)
    } else {
        1.0
    }
}

fn sane_size(size_px: [f32; 2]) -> Option<[f32; 2]> {
    size_px
        .iter()
        .all(|s| s.is_finite() && *s > 0.0)
        .then_some(size_px)
}

impl OrbitCamera {
    fn target_(&self) -> Vec3 {
        if self.target.is_finite() {
            self.target
        } else {
            Vec3::ZERO
        }
    }

    fn distance_(&self) -> f32 {
        finite_or(self.distance, 5.0).clamp(MIN_DISTANCE, MAX_DISTANCE)
    }

    fn pitch_(&self) -> f32 {
        finite_or(self.pitch, 0.0).clamp(-MAX_PITCH, MAX_PITCH)
    }

    fn yaw_(&self) -> f32 {
        finite_or(self.yaw, 0.0)
    }

    fn fov_y_(&self) -> f32 {
        finite_or(self.fov_y, FRAC_PI_4).clamp(PI / 180.0, 170.0 * PI / 180.0)
    }

    fn frame(&self) -> Frame {
        let (sy, cy) = self.yaw_().sin_cos();
        let (sp, cp) = self.pitch_().sin_cos();
        let back = Vec3::new(cp * cy, cp * sy, sp);
        let forward = -back;
        let right = Vec3::new(-sy, cy, 0.0);
        let up = right.cross(forward);
        Frame {
            eye: self.target_() + self.distance_() * back,
            forward,
            right,
            up,
        }
    }

    /// The eye position in world space.
    pub fn eye(&self) -> Vec3 {
        self.frame().eye
    }

    /// World → view transform (right-handed; the camera looks down view −z).
    pub fn view_from_world(&self) -> Mat4 {
        let f = self.frame();
        Mat4::look_to_rh(f.eye, f.forward, f.up)
    }

    /// View → clip transform for a viewport of width/height `aspect`:
    /// infinite far plane, reversed depth, near plane at 1% of the distance.
    pub fn clip_from_view(&self, aspect: f32) -> Mat4 {
        Mat4::perspective_infinite_reverse_rh(self.fov_y_(), sane_aspect(aspect), self.near())
    }

    /// World → clip transform: `clip_from_view(aspect) * view_from_world()`.
    pub fn clip_from_world(&self, aspect: f32) -> Mat4 {
        self.clip_from_view(aspect) * self.view_from_world()
    }

    /// Distance of the near clipping plane from the eye.
    pub fn near(&self) -> f32 {
        self.distance_() * NEAR_FRACTION
    }

    /// Pixel coordinates (origin top-left, y down) of a world point in a
    /// viewport of `size_px`; `None` behind the camera or for an empty viewport.
    pub fn project(&self, p_world: Vec3, size_px: [f32; 2]) -> Option<Vec2> {
        let [w, h] = sane_size(size_px)?;
        let clip = self.clip_from_world(w / h) * p_world.extend(1.0);
        if clip.w.is_nan() || clip.w <= 0.0 {
            return None;
        }
        let ndc = clip.xy() / clip.w;
        let px = Vec2::new((ndc.x + 1.0) * 0.5 * w, (1.0 - ndc.y) * 0.5 * h);
        px.is_finite().then_some(px)
    }

    /// The picking ray through pixel `px`: (origin at the eye, unit direction).
    ///
    /// For an empty viewport the ray is the view direction.
    pub fn ray(&self, px: Vec2, size_px: [f32; 2]) -> (Vec3, Vec3) {
        let f = self.frame();
        let Some([w, h]) = sane_size(size_px) else {
            return (f.eye, f.forward);
        };
        if !px.is_finite() {
            return (f.eye, f.forward);
        }
        let ndc = Vec2::new(2.0 * px.x / w - 1.0, 1.0 - 2.0 * px.y / h);
        let t = (0.5 * self.fov_y_()).tan();
        let dir = f.right * (ndc.x * t * (w / h)) + f.up * (ndc.y * t) + f.forward;
        (f.eye, dir.normalize_or(f.forward))
    }

    /// Orbits around the target by a mouse drag of (`dx_px`, `dy_px`) pixels:
    /// the scene turns with the mouse; pitch stays within ±89°.
    pub fn orbit(&mut self, dx_px: f32, dy_px: f32) {
        if !(dx_px.is_finite() && dy_px.is_finite()) {
            return;
        }
        self.yaw = (self.yaw_() - dx_px * ORBIT_RAD_PER_PX).rem_euclid(TAU);
        self.pitch = (self.pitch_() + dy_px * ORBIT_RAD_PER_PX).clamp(-MAX_PITCH, MAX_PITCH);
    }

    /// Pans by a mouse drag: points at the target's depth follow the mouse.
    pub fn pan(&mut self, dx_px: f32, dy_px: f32, size_px: [f32; 2]) {
        let Some([_, h]) = sane_size(size_px) else {
            return;
        };
        if !(dx_px.is_finite() && dy_px.is_finite()) {
            return;
        }
        let f = self.frame();
        let world_per_px = 2.0 * self.distance_() * (0.5 * self.fov_y_()).tan() / h;
        let moved = self.target_() + (f.up * dy_px - f.right * dx_px) * world_per_px;
        if moved.is_finite() {
            self.target = moved;
        }
    }

    /// Zooms in by `factor` (> 1 moves closer, < 1 further away); the distance
    /// stays within `1e-20..=1e20`. Non-positive or non-finite factors are ignored.
    pub fn zoom(&mut self, factor: f32) {
        if factor.is_finite() && factor > 0.0 {
            self.distance = (self.distance_() / factor).clamp(MIN_DISTANCE, MAX_DISTANCE);
        }
    }

    /// Aims at the box `min..max` and moves back until it is fully in view of
    /// a viewport at least as wide as it is tall (see [`OrbitCamera::fit_with_aspect`]).
    pub fn fit(&mut self, min: Vec3, max: Vec3) {
        self.fit_with_aspect(min, max, 1.0);
    }

    /// Aims at the box `min..max` and moves back until its bounding sphere is
    /// in view of a viewport of width/height `aspect`, keeping yaw and pitch.
    /// An empty (`min > max`) or non-finite box is ignored; a single point is
    /// only aimed at.
    pub fn fit_with_aspect(&mut self, min: Vec3, max: Vec3, aspect: f32) {
        if !(min.is_finite() && max.is_finite()) || min.cmpgt(max).any() {
            return;
        }
        self.target = 0.5 * (min + max);
        let radius = 0.5 * (max - min).length();
        if radius.is_nan() || radius <= 0.0 {
            return;
        }
        let half_y = 0.5 * self.fov_y_();
        let half_x = (half_y.tan() * sane_aspect(aspect)).atan();
        let half = half_y.min(half_x);
        self.distance = (FIT_MARGIN * radius / half.sin()).clamp(MIN_DISTANCE, MAX_DISTANCE);
    }

    /// Moves `p_world` parallel to the image plane so that the point under
    /// `from_px` ends under `to_px`; its view depth is unchanged.
    ///
    /// Returns `p_world` itself when it is behind the camera or the viewport is empty.
    pub fn drag_in_view_plane(
        &self,
        p_world: Vec3,
        from_px: Vec2,
        to_px: Vec2,
        size_px: [f32; 2],
    ) -> Vec3 {
        let moved = p_world + self.drag_delta_in_view_plane(p_world, from_px, to_px, size_px);
        if moved.is_finite() { moved } else { p_world }
    }

    /// How far [`OrbitCamera::drag_in_view_plane`] moves `p_world`: the difference of the two
    /// rays' points at its depth, taken between their directions (both rays leave the eye), so
    /// that the move keeps its own digits where the point is far from the origin (a vertex at
    /// 1e6 moved by a pixel's worth, where the points themselves hold 1/16 there). Zero where
    /// the point is behind the eye or the input is not finite.
    pub fn drag_delta_in_view_plane(
        &self,
        p_world: Vec3,
        from_px: Vec2,
        to_px: Vec2,
        size_px: [f32; 2],
    ) -> Vec3 {
        let f = self.frame();
        let depth = f.forward.dot(p_world - f.eye);
        if sane_size(size_px).is_none()
            || depth.is_nan()
            || depth <= 0.0
            || !(from_px.is_finite() && to_px.is_finite())
        {
            return Vec3::ZERO;
        }
        let reach = |px: Vec2| {
            let (_, dir) = self.ray(px, size_px);
            dir * (depth / f.forward.dot(dir))
        };
        let delta = reach(to_px) - reach(from_px);
        if delta.is_finite() { delta } else { Vec3::ZERO }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const SIZE: [f32; 2] = [640.0, 480.0];

    fn camera() -> OrbitCamera {
        OrbitCamera {
            target: Vec3::new(1.0, -2.0, 0.5),
            distance: 7.0,
            yaw: 0.7,
            pitch: 0.4,
            fov_y: 0.9,
        }
    }

    #[test]
    fn project_then_ray_round_trips() {
        let cam = camera();
        for p in [
            Vec3::new(1.0, -2.0, 0.5),
            Vec3::new(2.0, -1.0, 1.5),
            Vec3::new(-0.5, -3.0, 0.0),
        ] {
            let px = cam.project(p, SIZE).expect("in front of the camera");
            let (origin, dir) = cam.ray(px, SIZE);
            assert!((dir.length() - 1.0).abs() < 1e-5);
            // The point lies on the ray: distance from the ray's line is ~0.
            let v = p - origin;
            let off_ray = (v - dir * v.dot(dir)).length();
            assert!(off_ray < 1e-4 * v.length(), "{off_ray}");
            assert!(v.dot(dir) > 0.0);
        }
    }

    #[test]
    fn target_projects_to_centre_and_behind_is_none() {
        let cam = camera();
        let c = cam.project(cam.target, SIZE).expect("target visible");
        assert!((c - Vec2::new(320.0, 240.0)).length() < 1e-3);
        let behind = cam.eye() + (cam.eye() - cam.target);
        assert_eq!(cam.project(behind, SIZE), None);
        assert_eq!(cam.project(cam.target, [0.0, 10.0]), None);
    }

    #[test]
    fn fit_puts_the_box_in_view() {
        for (aspect_size, fit_aspect) in [([640.0, 480.0], None), ([300.0, 600.0], Some(0.5))] {
            let mut cam = camera();
            cam.distance = 0.01;
            let min = Vec3::new(-3.0, 10.0, -1.0);
            let max = Vec3::new(5.0, 12.0, 4.0);
            match fit_aspect {
                None => cam.fit(min, max),
                Some(a) => cam.fit_with_aspect(min, max, a),
            }
            for i in 0..8 {
                let corner = Vec3::new(
                    if i & 1 == 0 { min.x } else { max.x },
                    if i & 2 == 0 { min.y } else { max.y },
                    if i & 4 == 0 { min.z } else { max.z },
                );
                let px = cam.project(corner, aspect_size).expect("corner in front");
                assert!(
                    px.x >= 0.0 && px.y >= 0.0 && px.x <= aspect_size[0] && px.y <= aspect_size[1],
                    "corner {corner} at {px}"
                );
                // And in front of the near plane.
                let depth = (cam.view_from_world() * corner.extend(1.0)).z;
                assert!(-depth > cam.near());
            }
        }
    }

    #[test]
    fn drag_in_view_plane_keeps_depth_and_follows_mouse() {
        let cam = camera();
        let p = Vec3::new(1.5, -2.5, 1.0);
        let from = cam.project(p, SIZE).expect("visible");
        let to = from + Vec2::new(37.0, -21.0);
        let q = cam.drag_in_view_plane(p, from, to, SIZE);
        let view = cam.view_from_world();
        let dz = (view * p.extend(1.0)).z - (view * q.extend(1.0)).z;
        assert!(dz.abs() < 1e-4, "{dz}");
        let q_px = cam.project(q, SIZE).expect("visible");
        assert!((q_px - to).length() < 1e-2, "{q_px} vs {to}");
    }

    #[test]
    fn degenerate_input_gives_no_nan() {
        let mut cam = OrbitCamera {
            target: Vec3::NAN,
            distance: 0.0,
            yaw: f32::INFINITY,
            pitch: 10.0,
            fov_y: 0.0,
        };
        cam.orbit(f32::NAN, 3.0);
        cam.pan(1.0, 1.0, [0.0, 0.0]);
        cam.zoom(0.0);
        cam.zoom(f32::INFINITY);
        cam.fit(Vec3::ONE, Vec3::ZERO);
        assert!(cam.clip_from_world(0.0).is_finite());
        assert!(cam.clip_from_world(f32::NAN).is_finite());
        let (o, d) = cam.ray(Vec2::new(1.0, 1.0), [0.0, 0.0]);
        assert!(o.is_finite() && d.is_finite());
        assert!(cam.eye().is_finite());
    }

    #[test]
    fn pitch_and_zoom_are_clamped() {
        let mut cam = camera();
        cam.orbit(0.0, 1e6);
        assert!(cam.pitch <= MAX_PITCH && cam.pitch > 1.5);
        cam.orbit(0.0, -1e7);
        assert!(cam.pitch >= -MAX_PITCH);
        assert!(cam.view_from_world().is_finite());
        cam.zoom(1e30);
        assert!(cam.distance >= MIN_DISTANCE);
        cam.zoom(1e-30);
        assert!(cam.distance <= MAX_DISTANCE);
    }

    #[test]
    fn pan_moves_target_points_with_the_mouse() {
        let mut cam = camera();
        let before = cam.project(cam.target, SIZE).expect("visible");
        let old_target = cam.target;
        cam.pan(10.0, 5.0, SIZE);
        // The old target moved on screen by the drag.
        let after = cam.project(old_target, SIZE).expect("visible");
        assert!(
            (after - before - Vec2::new(10.0, 5.0)).length() < 1e-2,
            "{after} {before}"
        );
    }
}
