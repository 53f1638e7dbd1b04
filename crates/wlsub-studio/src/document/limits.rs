//! Limits of what a document may hold, the format version, and the scheme colours.

/// The format version written into project files (versions 1 and 2 are read too; version 3
/// added the surface workspace's control mesh).
pub const FORMAT_VERSION: u32 = 3;

/// The most refinement levels the editor allows for one scheme.
pub const MAX_LEVELS: u32 = 12;

/// The highest start level `k0` the editor allows.
pub const MAX_START_LEVEL: u32 = 12;

/// The most control points one curve may have.
pub const MAX_CONTROL_POINTS: usize = 100_000;

/// The most schemes compared at once.
pub const MAX_SCHEMES: usize = 6;

/// The zoom of a 2D view (points per unit), at least and at most: at the least, a view 40
/// points wide shows the whole of ±[`MAX_COORDINATE`]; at the most, a point of unit size is
/// drawn within a pixel (the GPU holds positions in `f32`, whose step there is 6e-8: at 1e9
/// points per unit a dot and its selection ring were 14 pixels apart).
pub const ZOOM_RANGE: (f64, f64) = (1e-14, 1e7);

/// The longest name (in characters) a scheme can be given in the editor.
pub const MAX_NAME_CHARS: usize = 80;

/// An sRGB colour with alpha, as egui's `Color32` stores it (unmultiplied).
pub type Rgba = [u8; 4];

/// The colours given to new schemes, in order.
pub const SCHEME_PALETTE: [Rgba; 6] = [
    [31, 119, 180, 255],
    [214, 39, 40, 255],
    [44, 160, 44, 255],
    [148, 103, 189, 255],
    [255, 127, 14, 255],
    [23, 190, 207, 255],
];

/// The most refinement levels of a surface scheme.
pub const MAX_SURFACE_LEVELS: u32 = 6;

/// The widest surface window, `ν`: a fit over up to 17 × 17 points per new vertex. Wider fits
/// took the editor seconds to minutes per change (ν = 32 on the cube: 38 s), on the thread
/// that draws it.
pub const MAX_SURFACE_NU: usize = 8;

/// The most rows or columns of a control net.
pub const MAX_NET_SIDE: usize = 1024;

/// The most vertices of a control mesh.
pub const MAX_MESH_VERTICES: usize = 1 << 20;

/// The most curves a document may hold.
pub const MAX_CURVES: usize = 256;

/// The most points all refinements of a document may make together (curves × schemes, every
/// level); a project past it would exhaust the memory of the editor.
pub const MAX_DOCUMENT_POINTS: u128 = 12_000_000;

/// The most points one refinement of a curve may make in the editor (more would stall the UI).
pub const MAX_REFINED_POINTS: u64 = 4_000_000;

/// The largest coordinate magnitude a document accepts: far beyond any drawing, and small
/// enough that refinement, the views and `f32` GPU buffers stay finite.
pub const MAX_COORDINATE: f64 = 1e15;

/// Whether `c` is a usable coordinate (finite, at most [`MAX_COORDINATE`] in magnitude).
pub fn coordinate_ok(c: f64) -> bool {
    c.is_finite() && c.abs() <= MAX_COORDINATE
}

/// Why a coordinate is refused, for messages.
pub fn coordinate_message() -> String {
    format!("coordinates must be finite numbers within ±{MAX_COORDINATE:e}")
}
