//! The document: everything that is saved in a project file and undone by Ctrl+Z.
//!
//! A [`Document`] holds the control polygons, the compared schemes with their colours and
//! visibility, the noise-generator settings and the view options. The UI never changes it
//! directly: it sends [`Command`]s to [`Document::apply`] (through [`crate::Editor`], which keeps
//! the undo history). Camera, hover and selection are UI state, not part of the document.

mod curves;
mod limits;
mod meshes;
mod nets;
mod surfaces;
mod view_state;

use thiserror::Error;
use wlsub_core::window::Window;
use wlsub_core::{Scheme, SchemeParams};

pub use curves::{
    ComparedScheme, Curve, DEFAULT_COMB_SCALE, Layout, NoiseSettings, TrueCurve, ViewOptions,
    auto_name, checked_samples, default_schemes, generate_samples,
};
pub use limits::*;
pub use meshes::*;
pub use nets::*;
pub use surfaces::*;
pub use view_state::*;

use curves::{check_finite, check_noise, check_points, check_scheme, check_view};

/// Everything the user made: saved in a project and undone by Ctrl+Z.
#[derive(Clone, Debug, PartialEq)]
pub struct Document {
    /// The control polygons (at least one).
    pub curves: Vec<Curve>,
    /// The compared schemes (at least one).
    pub schemes: Vec<ComparedScheme>,
    /// The noisy-data generator's settings.
    pub noise: NoiseSettings,
    /// What the views show.
    pub view: ViewOptions,
    /// The control net and the surface schemes.
    pub surfaces: SurfaceDocument,
}

impl Default for Document {
    fn default() -> Self {
        Document::example()
    }
}

impl Document {
    /// The built-in example: a closed polygon of 8 points, LS against WLS.
    pub fn example() -> Self {
        let points = vec![
            [0.0, 0.0],
            [1.0, -0.4],
            [2.2, 0.2],
            [2.6, 1.3],
            [1.9, 2.2],
            [0.9, 1.6],
            [0.1, 2.3],
            [-0.7, 1.2],
        ];
        Document {
            curves: vec![Curve {
                name: "polygon".to_owned(),
                points,
                closed: true,
                truth: None,
            }],
            schemes: default_schemes(),
            noise: NoiseSettings::default(),
            view: ViewOptions::default(),
            surfaces: SurfaceDocument::default(),
        }
    }

    /// An empty document (one curve without points, the default schemes), for File → New.
    pub fn empty() -> Self {
        Document {
            curves: vec![Curve::default()],
            ..Document::example()
        }
    }

    /// Checks what serde cannot: finite coordinates, valid schemes, sane sizes.
    pub fn validate(&self) -> Result<(), DocumentError> {
        if self.curves.is_empty() {
            return Err(DocumentError::Invalid(
                "the project has no curve".to_owned(),
            ));
        }
        if self.schemes.is_empty() {
            return Err(DocumentError::Invalid(
                "the project has no scheme".to_owned(),
            ));
        }
        if self.curves.len() > MAX_CURVES {
            return Err(DocumentError::Invalid(format!(
                "the project has {} curves; at most {MAX_CURVES} are supported",
                self.curves.len()
            )));
        }
        if self.schemes.len() > MAX_SCHEMES {
            return Err(DocumentError::Invalid(format!(
                "the project compares {} schemes; at most {MAX_SCHEMES} are supported",
                self.schemes.len()
            )));
        }
        for (ci, c) in self.curves.iter().enumerate() {
            check_points(&c.points)
                .map_err(|m| DocumentError::Invalid(format!("curves[{ci}] ('{}'): {m}", c.name)))?;
        }
        for (si, s) in self.schemes.iter().enumerate() {
            check_scheme(s).map_err(|m| {
                DocumentError::Invalid(format!("schemes[{si}] ('{}'): {m}", s.name))
            })?;
        }
        check_noise(&self.noise).map_err(DocumentError::Invalid)?;
        check_view(&self.view).map_err(DocumentError::Invalid)?;
        self.surfaces.validate().map_err(DocumentError::Invalid)?;
        let total = self.refined_points();
        if total > MAX_DOCUMENT_POINTS {
            return Err(DocumentError::Invalid(too_many_points(total)));
        }
        Ok(())
    }

    /// How many points all refinements of the curves make together (every curve by every
    /// scheme, every level kept), saturating.
    pub fn refined_points(&self) -> u128 {
        let mut total: u128 = 0;
        for (s, c, window) in self.refinements() {
            let mut n = c.points.len() as u128;
            // Every level is kept for the views, so count each.
            for level in 0..=s.levels {
                total = total.saturating_add(n);
                if level < s.levels {
                    let from = usize::try_from(n).unwrap_or(usize::MAX);
                    n = wlsub_core::curve::refined_len(window, s.params.arity, from, c.closed, 1);
                }
            }
        }
        total
    }

    /// Every curve with every scheme whose settings make a window, as the views refine them.
    fn refinements(&self) -> impl Iterator<Item = (&ComparedScheme, &Curve, Window)> {
        self.schemes
            .iter()
            .filter_map(|s| s.params.window().ok().map(|w| (s, w)))
            .flat_map(move |(s, w)| self.curves.iter().map(move |c| (s, c, w)))
    }

    /// Applies one edit. On error the document is unchanged and the message says why.
    pub fn apply(&mut self, command: Command) -> Result<(), CommandError> {
        let mut next = self.clone();
        next.apply_in_place(command)?;
        let total = next.refined_points();
        if total > MAX_DOCUMENT_POINTS && total > self.refined_points() {
            return Err(CommandError::Refused(too_many_points(total)));
        }
        // One refinement past the editor's limit would be refused by the views: refuse the
        // edit instead, so that a setting that cannot work is not applied.
        let largest = next.largest_refinement();
        if largest.0 > u128::from(MAX_REFINED_POINTS) && largest.0 > self.largest_refinement().0 {
            let (points, levels, arity) = largest;
            return Err(CommandError::Refused(format!(
                "L = {levels}, b = {arity} would make {points} points of one curve, more than \
                 the {MAX_REFINED_POINTS} the editor refines; use fewer levels, or `wlsub \
                 refine` for more"
            )));
        }
        *self = next;
        Ok(())
    }

    /// The finest level of the largest refinement of a curve (its points), and the levels and
    /// arity of its scheme.
    fn largest_refinement(&self) -> (u128, u32, usize) {
        self.refinements()
            .map(|(s, c, w)| {
                let n = wlsub_core::curve::refined_len(
                    w,
                    s.params.arity,
                    c.points.len(),
                    c.closed,
                    s.levels,
                );
                (n, s.levels, s.params.arity)
            })
            .max_by_key(|r| r.0)
            .unwrap_or((0, 0, 0))
    }

    fn curve_mut(&mut self, curve: usize) -> Result<&mut Curve, CommandError> {
        let n = self.curves.len();
        self.curves
            .get_mut(curve)
            .ok_or(CommandError::NoSuchCurve { curve, count: n })
    }

    fn scheme_mut(&mut self, scheme: usize) -> Result<&mut ComparedScheme, CommandError> {
        let n = self.schemes.len();
        self.schemes
            .get_mut(scheme)
            .ok_or(CommandError::NoSuchScheme { scheme, count: n })
    }

    fn apply_in_place(&mut self, command: Command) -> Result<(), CommandError> {
        match command {
            Command::InsertPoint {
                curve,
                index,
                position,
            } => {
                check_finite(position).map_err(CommandError::Refused)?;
                let c = self.curve_mut(curve)?;
                if c.points.len() >= MAX_CONTROL_POINTS {
                    return Err(CommandError::Refused(format!(
                        "a curve may have at most {MAX_CONTROL_POINTS} control points"
                    )));
                }
                let index = index.min(c.points.len());
                c.points.insert(index, position);
            }
            Command::MovePoints { points, delta } => {
                check_finite(delta).map_err(CommandError::Refused)?;
                for &(curve, index) in &points {
                    let c = self.curve_mut(curve)?;
                    let n = c.points.len();
                    let p = c.points.get_mut(index).ok_or(CommandError::NoSuchPoint {
                        curve,
                        index,
                        count: n,
                    })?;
                    let moved = [p[0] + delta[0], p[1] + delta[1]];
                    check_finite(moved).map_err(CommandError::Refused)?;
                    *p = moved;
                }
            }
            Command::SetPoint {
                curve,
                index,
                position,
            } => {
                check_finite(position).map_err(CommandError::Refused)?;
                let c = self.curve_mut(curve)?;
                let n = c.points.len();
                let p = c.points.get_mut(index).ok_or(CommandError::NoSuchPoint {
                    curve,
                    index,
                    count: n,
                })?;
                *p = position;
            }
            Command::DeletePoints { mut points } => {
                points.sort_unstable();
                points.dedup();
                for &(curve, index) in points.iter().rev() {
                    let c = self.curve_mut(curve)?;
                    let n = c.points.len();
                    if index >= n {
                        return Err(CommandError::NoSuchPoint {
                            curve,
                            index,
                            count: n,
                        });
                    }
                    c.points.remove(index);
                }
            }
            Command::SetClosed { curve, closed } => {
                self.curve_mut(curve)?.closed = closed;
            }
            Command::SetCurvePoints {
                curve,
                points,
                closed,
                truth,
            } => {
                check_points(&points).map_err(CommandError::Refused)?;
                let c = self.curve_mut(curve)?;
                c.points = points;
                c.closed = closed;
                c.truth = truth;
            }
            Command::AddCurve(c) => {
                if self.curves.len() >= MAX_CURVES {
                    return Err(CommandError::Refused(format!(
                        "at most {MAX_CURVES} curves"
                    )));
                }
                check_points(&c.points).map_err(CommandError::Refused)?;
                self.curves.push(c);
            }
            Command::RemoveCurve { curve } => {
                self.curve_mut(curve)?;
                if self.curves.len() == 1 {
                    return Err(CommandError::Refused(
                        "the last curve cannot be removed; delete its points instead".to_owned(),
                    ));
                }
                self.curves.remove(curve);
            }
            Command::RenameCurve { curve, name } => {
                self.curve_mut(curve)?.name = name;
            }
            Command::SetSchemeParams { scheme, params } => {
                Scheme::new(params.clone())
                    .map_err(|e| CommandError::InvalidScheme(e.to_string()))?;
                let s = self.scheme_mut(scheme)?;
                if !s.renamed {
                    s.name = auto_name(&params);
                }
                s.params = params;
            }
            Command::SetLevels { scheme, levels } => {
                if levels > MAX_LEVELS {
                    return Err(CommandError::Refused(format!(
                        "at most {MAX_LEVELS} levels, got {levels}"
                    )));
                }
                self.scheme_mut(scheme)?.levels = levels;
            }
            Command::SetStartLevel {
                scheme,
                start_level,
            } => {
                if start_level > MAX_START_LEVEL {
                    return Err(CommandError::Refused(format!(
                        "the start level k₀ must be at most {MAX_START_LEVEL}, got {start_level}"
                    )));
                }
                self.scheme_mut(scheme)?.start_level = start_level;
            }
            Command::SetSchemeColor { scheme, color } => {
                self.scheme_mut(scheme)?.color = color;
            }
            Command::SetSchemeVisible { scheme, visible } => {
                self.scheme_mut(scheme)?.visible = visible;
            }
            Command::RenameScheme { scheme, name } => {
                let name = checked_name(&name)?;
                let s = self.scheme_mut(scheme)?;
                s.renamed = name != auto_name(&s.params);
                s.name = name;
            }
            Command::AddScheme(s) => {
                if self.schemes.len() >= MAX_SCHEMES {
                    return Err(CommandError::Refused(format!(
                        "at most {MAX_SCHEMES} schemes can be compared"
                    )));
                }
                check_scheme(&s).map_err(CommandError::InvalidScheme)?;
                self.schemes.push(s);
            }
            Command::RemoveScheme { scheme } => {
                self.scheme_mut(scheme)?;
                if self.schemes.len() == 1 {
                    return Err(CommandError::Refused(
                        "the last scheme cannot be removed".to_owned(),
                    ));
                }
                self.schemes.remove(scheme);
            }
            Command::SetNoise(noise) => {
                check_noise(&noise).map_err(CommandError::Refused)?;
                self.noise = noise;
            }
            Command::SetView(view) => {
                check_view(&view).map_err(CommandError::Refused)?;
                self.view = view;
            }
            Command::MoveNetPoints { indices, delta } => {
                if !delta.iter().all(|&c| coordinate_ok(c)) {
                    return Err(CommandError::Refused(coordinate_message()));
                }
                let n = self.surfaces.net.points.len();
                for &i in &indices {
                    let p = self
                        .surfaces
                        .net
                        .points
                        .get_mut(i)
                        .ok_or(CommandError::Refused(format!(
                            "the net has no vertex {i} (it has {n})"
                        )))?;
                    *p = [p[0] + delta[0], p[1] + delta[1], p[2] + delta[2]];
                    if !p.iter().all(|&c| coordinate_ok(c)) {
                        return Err(CommandError::Refused(coordinate_message()));
                    }
                }
            }
            Command::SetNet(net) => {
                net.validate().map_err(CommandError::Refused)?;
                self.surfaces.net = net;
                self.surfaces.mesh = None;
                // Nets have no robust fits: schemes that had them (for a mesh) fit without,
                // their names following if they were the automatic ones.
                for s in &mut self.surfaces.schemes {
                    if s.params.curve.robust != wlsub_core::Robust::None {
                        let auto = s.name == surface_auto_name(&s.params);
                        s.params.curve.robust = wlsub_core::Robust::None;
                        if auto {
                            s.name = surface_auto_name(&s.params);
                        }
                    }
                }
                self.surfaces
                    .validate()
                    .map_err(|e| CommandError::Refused(format!("not with this net: {e}")))?;
            }
            Command::SetMesh(mesh) => {
                mesh.validate().map_err(CommandError::Refused)?;
                self.surfaces.mesh = Some(*mesh);
                self.surfaces
                    .validate()
                    .map_err(|e| CommandError::Refused(format!("not with a mesh: {e}")))?;
            }
            Command::MoveMeshPoints { indices, delta } => {
                if !delta.iter().all(|&c| coordinate_ok(c)) {
                    return Err(CommandError::Refused(coordinate_message()));
                }
                let mesh = self.surfaces.mesh.as_mut().ok_or(CommandError::Refused(
                    "there is no control mesh to move vertices of".to_owned(),
                ))?;
                let n = mesh.vertices.len();
                for &i in &indices {
                    let p = mesh
                        .vertices
                        .get_mut(i)
                        .ok_or(CommandError::Refused(format!(
                            "the mesh has no vertex {i} (it has {n})"
                        )))?;
                    *p = [p[0] + delta[0], p[1] + delta[1], p[2] + delta[2]];
                    if !p.iter().all(|&c| coordinate_ok(c)) {
                        return Err(CommandError::Refused(coordinate_message()));
                    }
                }
            }
            Command::SetSurfacePoint {
                index,
                position,
                mesh,
            } => {
                if !position.iter().all(|&c| coordinate_ok(c)) {
                    return Err(CommandError::Refused(coordinate_message()));
                }
                if mesh != self.surfaces.mesh.is_some() {
                    return Err(CommandError::Refused(format!(
                        "vertex {index} was the {}'s, which is no longer the control",
                        if mesh { "mesh" } else { "net" }
                    )));
                }
                let points = match self.surfaces.mesh.as_mut() {
                    Some(mesh) => &mut mesh.vertices,
                    None => &mut self.surfaces.net.points,
                };
                let n = points.len();
                let p = points.get_mut(index).ok_or(CommandError::Refused(format!(
                    "there is no control vertex {index} (there are {n})"
                )))?;
                *p = position;
            }
            Command::SetSurfaceScheme { scheme, value } => {
                check_surface_scheme(&value, self.surfaces.mesh.is_some())
                    .map_err(CommandError::InvalidScheme)?;
                let mut value = value;
                let count = self.surfaces.schemes.len();
                let s = self
                    .surfaces
                    .schemes
                    .get_mut(scheme)
                    .ok_or(CommandError::NoSuchScheme { scheme, count })?;
                // The automatic name is always allowed (it can be longer than a typed one).
                if value.name != s.name && value.name != surface_auto_name(&value.params) {
                    value.name = checked_name(&value.name)?;
                }
                // A name that says what the parameters are follows them.
                if value.name == s.name
                    && value.params != s.params
                    && s.name == surface_auto_name(&s.params)
                {
                    value.name = surface_auto_name(&value.params);
                }
                *s = value;
            }
            Command::SetSurfaceView(view) => self.surfaces.view = view,
            Command::Replace(doc) => {
                doc.validate()
                    .map_err(|e| CommandError::Refused(e.to_string()))?;
                *self = *doc;
            }
        }
        Ok(())
    }
}

/// A name given to a scheme: without surrounding spaces, not empty, at most
/// [`MAX_NAME_CHARS`] characters.
fn checked_name(name: &str) -> Result<String, CommandError> {
    let name = name.trim();
    if name.is_empty() {
        return Err(CommandError::Refused("a scheme needs a name".to_owned()));
    }
    let chars = name.chars().count();
    if chars > MAX_NAME_CHARS {
        return Err(CommandError::Refused(format!(
            "a scheme's name can have at most {MAX_NAME_CHARS} characters, this one has {chars}"
        )));
    }
    Ok(name.to_owned())
}

fn too_many_points(total: u128) -> String {
    format!(
        "the refinements would make {total} points in all, more than the editor's limit of \
         {MAX_DOCUMENT_POINTS}: use fewer levels, schemes or curves"
    )
}

/// An edit of the document. Every change the UI makes is one of these.
#[derive(Clone, Debug, PartialEq)]
pub enum Command {
    /// Inserts a control point before `index` (at the end if `index` is past it).
    InsertPoint {
        /// The curve.
        curve: usize,
        /// Where the point goes.
        index: usize,
        /// Its position.
        position: [f64; 2],
    },
    /// Moves several control points by the same offset.
    MovePoints {
        /// The (curve, index) pairs.
        points: Vec<(usize, usize)>,
        /// The offset.
        delta: [f64; 2],
    },
    /// Puts one control point at a position.
    SetPoint {
        /// The curve.
        curve: usize,
        /// The point.
        index: usize,
        /// The new position.
        position: [f64; 2],
    },
    /// Deletes control points.
    DeletePoints {
        /// The (curve, index) pairs.
        points: Vec<(usize, usize)>,
    },
    /// Opens or closes a polygon.
    SetClosed {
        /// The curve.
        curve: usize,
        /// Closed or open.
        closed: bool,
    },
    /// Replaces all points of a curve (import, generated data).
    SetCurvePoints {
        /// The curve.
        curve: usize,
        /// The new points.
        points: Vec<[f64; 2]>,
        /// Closed or open.
        closed: bool,
        /// The function they were sampled from, if any.
        truth: Option<TrueCurve>,
    },
    /// Adds a curve.
    AddCurve(Curve),
    /// Removes a curve (not the last one).
    RemoveCurve {
        /// The curve.
        curve: usize,
    },
    /// Renames a curve.
    RenameCurve {
        /// The curve.
        curve: usize,
        /// The new name.
        name: String,
    },
    /// Sets a scheme's parameters; refused with the reason if they make no scheme.
    SetSchemeParams {
        /// The scheme.
        scheme: usize,
        /// The parameters.
        params: SchemeParams,
    },
    /// Sets the number of refinement levels of a scheme.
    SetLevels {
        /// The scheme.
        scheme: usize,
        /// Levels (0 to [`MAX_LEVELS`]).
        levels: u32,
    },
    /// Sets the start level `k0` of a scheme.
    SetStartLevel {
        /// The scheme.
        scheme: usize,
        /// `k0` (0 to [`MAX_START_LEVEL`]).
        start_level: u32,
    },
    /// Sets a scheme's colour.
    SetSchemeColor {
        /// The scheme.
        scheme: usize,
        /// The colour.
        color: Rgba,
    },
    /// Shows or hides a scheme.
    SetSchemeVisible {
        /// The scheme.
        scheme: usize,
        /// Shown or hidden.
        visible: bool,
    },
    /// Renames a scheme.
    RenameScheme {
        /// The scheme.
        scheme: usize,
        /// The new name.
        name: String,
    },
    /// Adds a scheme to the comparison.
    AddScheme(ComparedScheme),
    /// Removes a scheme (not the last one).
    RemoveScheme {
        /// The scheme.
        scheme: usize,
    },
    /// Sets the noise generator's settings.
    SetNoise(NoiseSettings),
    /// Sets the view options.
    SetView(ViewOptions),
    /// Moves control-net vertices by the same offset.
    MoveNetPoints {
        /// The vertices (row-major indices).
        indices: Vec<usize>,
        /// The offset.
        delta: [f64; 3],
    },
    /// Replaces the control net (and drops the control mesh: the net is refined again).
    SetNet(ControlNet),
    /// Sets the control mesh, which the surface schemes then refine.
    SetMesh(Box<MeshCage>),
    /// Moves control-mesh vertices by the same offset.
    MoveMeshPoints {
        /// The vertices.
        indices: Vec<usize>,
        /// The offset.
        delta: [f64; 3],
    },
    /// Puts control vertex `index` of the surface workspace at `position` (a vertex of the
    /// control mesh when there is one, of the net otherwise).
    SetSurfacePoint {
        /// The vertex (of the mesh, or row-major of the net).
        index: usize,
        /// Where it goes.
        position: [f64; 3],
        /// Whether it is a vertex of the mesh (else of the net): refused if the control is no
        /// longer what it was typed for.
        mesh: bool,
    },
    /// Replaces a surface scheme (parameters, levels, colour, visibility); refused with the
    /// reason if the parameters make no scheme.
    SetSurfaceScheme {
        /// The scheme.
        scheme: usize,
        /// Its new settings.
        value: ComparedSurfaceScheme,
    },
    /// Sets the 3D view options.
    SetSurfaceView(SurfaceViewOptions),
    /// Replaces the whole document (checked first).
    Replace(Box<Document>),
}

/// Why a command was refused. The document is unchanged.
#[derive(Clone, Debug, PartialEq, Error)]
pub enum CommandError {
    /// A curve index is out of range.
    #[error("there is no curve {curve} (the document has {count})")]
    NoSuchCurve {
        /// The index asked for.
        curve: usize,
        /// How many there are.
        count: usize,
    },
    /// A point index is out of range.
    #[error("curve {curve} has no point {index} (it has {count})")]
    NoSuchPoint {
        /// The curve.
        curve: usize,
        /// The index asked for.
        index: usize,
        /// How many there are.
        count: usize,
    },
    /// A scheme index is out of range.
    #[error("there is no scheme {scheme} (the document has {count})")]
    NoSuchScheme {
        /// The index asked for.
        scheme: usize,
        /// How many there are.
        count: usize,
    },
    /// The scheme parameters do not make a scheme.
    #[error("{0}")]
    InvalidScheme(String),
    /// Any other refusal, with its reason.
    #[error("{0}")]
    Refused(String),
}

/// Why a project file could not be used.
#[derive(Clone, Debug, PartialEq, Error)]
pub enum DocumentError {
    /// Not JSON of the expected shape.
    #[error("not a wlsub project: {0}")]
    Parse(String),
    /// JSON of the right shape with values that cannot be used.
    #[error("the project cannot be used: {0}")]
    Invalid(String),
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    proptest! {
        /// Any text as a scheme's name, curve or surface: refused with a reason (empty, too
        /// long) and the document unchanged, or given trimmed; never a panic.
        #[test]
        fn any_text_renames_a_scheme_or_is_refused(
            name in prop_oneof![any::<String>(), "[ a-zé\t]{0,200}", "\\s{0,5}"],
            surface in any::<bool>(),
        ) {
            let mut d = Document::example();
            let before = d.clone();
            let result = if surface {
                let value = ComparedSurfaceScheme { name: name.clone(), ..d.surfaces.schemes[0].clone() };
                d.apply(Command::SetSurfaceScheme { scheme: 0, value })
            } else {
                d.apply(Command::RenameScheme { scheme: 0, name: name.clone() })
            };
            let given = if surface { &d.surfaces.schemes[0].name } else { &d.schemes[0].name };
            let trimmed = name.trim();
            match result {
                Ok(()) => {
                    prop_assert_eq!(given.as_str(), trimmed);
                    prop_assert!(trimmed.chars().count() <= MAX_NAME_CHARS);
                }
                Err(e) => {
                    prop_assert!(trimmed.is_empty() || trimmed.chars().count() > MAX_NAME_CHARS, "{e}");
                    prop_assert_eq!(&d, &before);
                }
            }
        }
    }

    #[test]
    fn example_is_valid_and_round_trips() {
        let d = Document::example();
        d.validate().expect("valid");
        let project = crate::files::Project::new(d.clone(), Workspace::Curves);
        let back = crate::files::Project::from_json(&project.to_json()).expect("parse");
        assert_eq!(back.document, d);
    }

    #[test]
    fn invalid_scheme_is_refused_and_document_unchanged() {
        let mut d = Document::example();
        let before = d.clone();
        let e = d.apply(Command::SetSchemeParams {
            scheme: 0,
            params: SchemeParams::default().with_degree(4),
        });
        assert!(matches!(e, Err(CommandError::InvalidScheme(_))));
        assert_eq!(d, before);
    }

    #[test]
    fn malformed_json_is_a_message() {
        use crate::files::Project;
        assert!(matches!(
            Project::from_json("{\"version\": 2, \"curves\": 3}"),
            Err(DocumentError::Parse(_))
        ));
        let mut d = Document::example();
        d.schemes[0].params.nu = 0;
        assert!(matches!(
            Project::from_json(&Project::new(d, Workspace::Curves).to_json()),
            Err(DocumentError::Invalid(_))
        ));
    }

    #[test]
    fn delete_and_move_points() {
        let mut d = Document::example();
        d.apply(Command::MovePoints {
            points: vec![(0, 0), (0, 1)],
            delta: [1.0, 2.0],
        })
        .expect("move");
        assert_eq!(d.curves[0].points[0], [1.0, 2.0]);
        d.apply(Command::DeletePoints {
            points: vec![(0, 1), (0, 0), (0, 1)],
        })
        .expect("delete");
        assert_eq!(d.curves[0].points.len(), 6);
        assert!(
            d.apply(Command::MovePoints {
                points: vec![(0, 0)],
                delta: [f64::NAN, 0.0],
            })
            .is_err()
        );
    }
}
