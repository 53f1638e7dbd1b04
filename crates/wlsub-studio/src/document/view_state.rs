//! View state: which workspace is shown and where the cameras look. It is saved with a project
//! so it reopens as it was, but it is not an edit: changing it adds no undo step and does not
//! mark the project unsaved.

use serde::{Deserialize, Serialize};

use super::surfaces::Workspace;

/// A 2D camera as saved: the world point at the centre and the zoom.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SavedCamera2d {
    /// The world point at the centre of the view.
    pub center: [f64; 2],
    /// Logical points per world unit.
    pub points_per_unit: f64,
}

/// A 3D orbit camera as saved.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SavedOrbit {
    /// The point orbited around.
    pub target: [f32; 3],
    /// Distance from the eye to the target.
    pub distance: f32,
    /// Rotation about +z, radians.
    pub yaw: f32,
    /// Elevation, radians.
    pub pitch: f32,
}

/// What the views show, saved with the project but not undone.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ViewState {
    /// Curves or surfaces.
    pub workspace: Workspace,
    /// The first 2D view's camera.
    pub camera_2d: Option<SavedCamera2d>,
    /// The first 3D view's camera.
    pub camera_3d: Option<SavedOrbit>,
}

impl SavedCamera2d {
    /// Whether the numbers can be used: a centre within the editor's coordinates and a zoom
    /// the view can reach (a file's other cameras are dropped for the one that fits the data).
    pub fn is_usable(&self) -> bool {
        self.center.iter().all(|&c| super::coordinate_ok(c))
            && (super::ZOOM_RANGE.0..=super::ZOOM_RANGE.1).contains(&self.points_per_unit)
    }
}

impl SavedOrbit {
    /// Whether the numbers can be used (finite, a positive distance).
    pub fn is_usable(&self) -> bool {
        self.target.iter().all(|c| c.is_finite())
            && self.distance.is_finite()
            && self.distance > 0.0
            && self.yaw.is_finite()
            && self.pitch.is_finite()
    }
}
