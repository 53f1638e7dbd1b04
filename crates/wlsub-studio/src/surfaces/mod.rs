//! The surface workspace: its refinement cache, 3D views and side panel.

pub mod cache;
pub mod occlusion;
pub mod panel;
pub mod view;

use std::path::Path;

use egui::{Rect, Vec2};
use glam::Vec3;
use wlsub_render::OrbitCamera;

use crate::action::Action;
use crate::document::{Command, ControlNet, Document, SavedOrbit};
use crate::editor::Editor;
use crate::widgets::ERROR_COLOR;
use cache::SurfaceCache;
use panel::SurfacePanelState;
use view::View3dState;

/// The state of the surface workspace that is not part of the document: the refined surfaces,
/// the panel, the cameras and the views.
pub struct SurfacesWorkspace {
    /// The refined surfaces of the document.
    pub cache: SurfaceCache,
    /// The side panel's state.
    pub panel: SurfacePanelState,
    cameras: Vec<OrbitCamera>,
    views: Vec<View3dState>,
    /// Fit the views to the net at the next frame.
    pub fit_pending: bool,
    /// The rectangle the views took in the last frame.
    pub rect: Option<Rect>,
    /// A CSV net waiting for its number of rows.
    pending_net_csv: Option<(Vec<[f64; 3]>, usize)>,
    /// Why the rows last typed into its question were not taken.
    net_csv_refused: Option<String>,
    /// Draw the pictures only (no hover marks or hint lines), for a PNG export.
    pub picture: bool,
    /// The origin the cameras' coordinates are offsets from: the cache's, as last followed.
    camera_origin: [f64; 3],
}

impl Default for SurfacesWorkspace {
    fn default() -> Self {
        SurfacesWorkspace {
            cache: SurfaceCache::default(),
            panel: SurfacePanelState::default(),
            cameras: vec![OrbitCamera::default()],
            views: Vec::new(),
            fit_pending: true,
            rect: None,
            pending_net_csv: None,
            net_csv_refused: None,
            picture: false,
            camera_origin: [0.0; 3],
        }
    }
}

impl SurfacesWorkspace {
    /// Whether a view is dragging a control vertex.
    pub fn is_moving_points(&self) -> bool {
        self.views.iter().any(View3dState::is_moving_points)
    }

    /// Forgets the selected control vertex (its number names another vertex, or none, of a
    /// control that replaced the one it was picked on).
    pub fn forget_vertex(&mut self) {
        self.panel.vertex = None;
        self.panel.coordinates.clear();
        for v in &mut self.views {
            v.selected = None;
        }
    }

    /// Forgets the panel's drafts after the document was replaced, and places the camera as
    /// saved (or fits it).
    pub fn reset(&mut self, camera: Option<SavedOrbit>) {
        let flip_normals = self.panel.flip_normals;
        self.panel = SurfacePanelState::default();
        self.panel.flip_normals = flip_normals;
        self.pending_net_csv = None;
        match camera {
            Some(c) => {
                let o = self.camera_origin;
                self.cameras = vec![OrbitCamera {
                    target: Vec3::from_array(std::array::from_fn(|d| {
                        (f64::from(c.target[d]) - o[d]) as f32
                    })),
                    distance: c.distance,
                    yaw: c.yaw,
                    pitch: c.pitch,
                    ..OrbitCamera::default()
                }];
                self.fit_pending = false;
            }
            None => self.fit_pending = true,
        }
    }

    /// The first view's camera, as saved with a project.
    pub fn saved_camera(&self) -> Option<SavedOrbit> {
        let o = self.camera_origin;
        self.cameras.first().map(|c| SavedOrbit {
            target: std::array::from_fn(|d| (f64::from(c.target[d]) + o[d]) as f32),
            distance: c.distance,
            yaw: c.yaw,
            pitch: c.pitch,
        })
    }

    /// The screen position of world point `p` in 3D view `view`, as last drawn.
    pub fn world3_to_screen(
        &self,
        document: &Document,
        view: usize,
        p: [f64; 3],
    ) -> Option<egui::Pos2> {
        let rect = self.views.get(view)?.rect?;
        let linked = document.surfaces.view.link_cameras;
        let cam = self.cameras.get(if linked { 0 } else { view })?;
        let s = cam.project(
            Vec3::from_array(cache::displayed(p, self.camera_origin)),
            [rect.width(), rect.height()],
        )?;
        Some(egui::Pos2::new(rect.min.x + s.x, rect.min.y + s.y))
    }

    /// Which control vertices the shaded surface hid in 3D view `view` when last drawn.
    pub fn hidden_vertices(&self, view: usize) -> &[bool] {
        self.views
            .get(view)
            .map_or(&[], View3dState::hidden_vertices)
    }

    /// The screen rectangle of 3D view `view`, as last drawn.
    pub fn view_rect(&self, view: usize) -> Option<Rect> {
        self.views.get(view)?.rect
    }

    /// Moves the cache's origin to the document's control if it went far from it, and the
    /// cameras with it (they look at the same points of the world).
    fn follow_origin(&mut self, document: &Document) {
        self.cache.follow_origin(document);
        let (old, new) = (self.camera_origin, self.cache.origin());
        if old != new {
            let shift = Vec3::from_array(std::array::from_fn(|d| (old[d] - new[d]) as f32));
            for c in &mut self.cameras {
                c.target += shift;
            }
            self.camera_origin = new;
        }
    }

    /// The box the views frame: the control vertices and the refined surfaces shown (a
    /// surface can reach past its control mesh).
    fn framed_bounds(&self, document: &Document) -> (Vec3, Vec3) {
        let (mut min, mut max) =
            view::point_bounds(document.surfaces.control_points(), self.cache.origin());
        for (i, s) in document.surfaces.schemes.iter().enumerate() {
            let Some(r) = self.cache.result(i).filter(|_| s.visible) else {
                continue;
            };
            for &p in r.gpu_positions() {
                let p = Vec3::from_array(p);
                if p.is_finite() {
                    (min, max) = (min.min(p), max.max(p));
                }
            }
        }
        (min, max)
    }

    /// The side panel of the workspace.
    pub fn panel_ui(&mut self, ui: &mut egui::Ui, document: &Document, actions: &mut Vec<Action>) {
        panel::surface_panel_ui(ui, document, &self.cache, &mut self.panel, actions);
    }

    /// The 3D views, one per visible scheme.
    pub fn views_ui(
        &mut self,
        ui: &mut egui::Ui,
        document: &Document,
        gpu: bool,
        actions: &mut Vec<Action>,
    ) {
        let rect = ui.available_rect_before_wrap();
        ui.allocate_rect(rect, egui::Sense::hover());
        self.rect = Some(rect);
        self.follow_origin(document);
        let mut shown: Vec<Option<usize>> = document
            .surfaces
            .schemes
            .iter()
            .enumerate()
            .filter(|(_, s)| s.visible)
            .map(|(i, _)| Some(i))
            .collect();
        if shown.is_empty() {
            shown.push(None);
        }
        let n = shown.len();
        let gap = 4.0;
        let width = ((rect.width() - gap * (n as f32 - 1.0)) / n as f32).max(1.0);
        let ppp = ui.ctx().pixels_per_point();
        self.cache.set_view_size(width * ppp, rect.height() * ppp);
        self.views.resize_with(n, View3dState::default);
        while self.cameras.len() < n {
            let c = self.cameras[0];
            self.cameras.push(c);
        }
        let linked = document.surfaces.view.link_cameras;
        if self.fit_pending {
            self.fit_pending = false;
            let (min, max) = self.framed_bounds(document);
            let aspect = width / rect.height().max(1.0);
            for c in &mut self.cameras {
                c.fit_with_aspect(min, max, aspect);
            }
        }
        for (i, scheme) in shown.into_iter().enumerate() {
            let r = Rect::from_min_size(
                rect.min + Vec2::new(i as f32 * (width + gap), 0.0),
                Vec2::new(width, rect.height()),
            );
            let cam = if linked { 0 } else { i };
            self.views[i].picture = self.picture;
            self.views[i].selected = self.panel.vertex;
            view::surface_view_ui(
                ui,
                r,
                document,
                &self.cache,
                scheme,
                gpu,
                100 + i as u64,
                &mut self.cameras[cam],
                &mut self.views[i],
                actions,
            );
            self.panel.vertex = self.views[i].selected;
        }
        if linked {
            let c = self.cameras[0];
            self.cameras.iter_mut().for_each(|x| *x = c);
        }
    }

    /// Why the refined surface of scheme `scheme` cannot be exported now (its refinement was
    /// refused: over the budget, a singular fit), asked before a file name is.
    pub fn export_refusal(&mut self, document: &Document, scheme: usize) -> Option<String> {
        self.cache.update(document, false);
        let r = self.cache.result(scheme)?;
        r.error.as_ref().map(|e| format!("Could not export: {e}"))
    }

    /// Exports the refined surface of scheme `scheme` and the control net as OBJ, oriented
    /// (closed surfaces outward, open sheets up) and turned over when the panel's "flip
    /// normals" is set. The cached refinement is the one `wlsub export` makes, bit for bit.
    pub fn export_surface(
        &mut self,
        document: &Document,
        path: &Path,
        scheme: usize,
    ) -> Result<String, String> {
        self.cache.update(document, false);
        let Some(r) = self.cache.result(scheme) else {
            return Err("Nothing to export".to_owned());
        };
        if document.surfaces.mesh.is_some() {
            let (Some(m), None) = (r.mesh_surface(), &r.error) else {
                return Err(format!(
                    "Could not export: {}",
                    r.error.clone().unwrap_or_default()
                ));
            };
            let finest = m.refinement().finest().clone();
            return crate::files::write_mesh_export(
                document,
                scheme,
                finest,
                self.panel.flip_normals,
                path,
            )
            .map(|summary| summary.to_string())
            .map_err(|e| format!("Could not export: {e}"));
        }
        let (Some(mesh), None) = (r.mesh(), &r.error) else {
            return Err(format!(
                "Could not export: {}",
                r.error.clone().unwrap_or_default()
            ));
        };
        crate::files::write_surface_export(document, scheme, mesh, self.panel.flip_normals, path)
            .map(|summary| summary.to_string())
            .map_err(|e| format!("Could not export: {e}"))
    }

    /// Makes an OBJ polygon mesh (any topology) the control of the surface workspace.
    pub fn import_mesh_obj(&mut self, editor: &mut Editor, path: &Path) -> Result<String, String> {
        let cannot = |e: String| {
            format!(
                "Could not import {}: {}",
                crate::files::shown_path(path),
                wlsub_core::error::sanitize(&e, 300)
            )
        };
        let file = std::fs::File::open(path).map_err(|e| cannot(e.to_string()))?;
        wlsub_core::mesh::obj::check_readable_file(&file).map_err(|e| cannot(e.to_string()))?;
        let core = wlsub_core::mesh::obj::read_obj_within(
            std::io::BufReader::new(file),
            crate::document::MAX_COORDINATE,
        )
        .map_err(|e| cannot(e.to_string()))?;
        let name = path
            .file_stem()
            .map_or_else(|| "mesh".to_owned(), |s| s.to_string_lossy().into_owned());
        let cage = crate::document::MeshCage::from_core(&name, &core);
        let (v, f) = (cage.vertices.len(), cage.faces.len());
        editor
            .apply(Command::SetMesh(Box::new(cage)))
            .map_err(|e| cannot(e.to_string()))?;
        self.fit_pending = true;
        Ok(format!(
            "Imported a mesh of {} and {} from {}",
            crate::widgets::count(v, "vertex", "vertices"),
            crate::widgets::count(f, "face", "faces"),
            crate::files::shown_path(path)
        ))
    }

    /// Replaces the control net by an OBJ quad grid.
    pub fn import_net_obj(&mut self, editor: &mut Editor, path: &Path) -> Result<String, String> {
        let net = std::fs::read_to_string(path)
            .map_err(|e| e.to_string())
            .and_then(|t| crate::document::net_from_obj(&t))
            .map_err(|e| format!("Could not import {}: {e}", crate::files::shown_path(path)))?;
        let (r, c) = (net.rows, net.cols);
        editor
            .apply(Command::SetNet(net))
            .map_err(|e| e.to_string())?;
        self.fit_pending = true;
        Ok(format!(
            "Imported a {r}×{c} net from {}",
            crate::files::shown_path(path)
        ))
    }

    /// Replaces the control net by CSV points (row-major) read as `rows` rows; without `rows`
    /// the rows are asked for, the dialog proposing the shape the points show
    /// ([`grid_rows_guess`]): a count that is a square need not be a square net (36 points
    /// may be 4 × 9). `Ok(None)`: asked.
    pub fn import_net_csv(
        &mut self,
        editor: &mut Editor,
        path: &Path,
        rows: Option<usize>,
    ) -> Result<Option<String>, String> {
        let table = std::fs::File::open(path)
            .map_err(|e| e.to_string())
            .and_then(|f| wlsub_core::io::read_points_csv(f).map_err(|e| e.to_string()))
            .map_err(|e| format!("Could not import {}: {e}", crate::files::shown_path(path)))?;
        match rows {
            Some(rows) => self.apply_net_points(editor, table.points, rows).map(Some),
            None => {
                let guess = grid_rows_guess(&table.points);
                self.pending_net_csv = Some((table.points, guess));
                Ok(None)
            }
        }
    }

    fn apply_net_points(
        &mut self,
        editor: &mut Editor,
        points: Vec<[f64; 3]>,
        rows: usize,
    ) -> Result<String, String> {
        let n = points.len();
        if rows == 0 || !n.is_multiple_of(rows) {
            return Err(format!("{n} points do not make {rows} equal rows"));
        }
        let net = ControlNet {
            name: "imported net".to_owned(),
            rows,
            cols: n / rows,
            points,
            wrap_u: false,
            wrap_v: false,
        };
        editor
            .apply(Command::SetNet(net))
            .map_err(|e| e.to_string())?;
        self.fit_pending = true;
        Ok(format!("Imported a {rows}×{} net", n / rows))
    }

    /// Whether the dialog that asks for the rows of a CSV net is open (a modal: the shortcuts
    /// of the views behind it wait).
    pub fn net_csv_dialog_open(&self) -> bool {
        self.pending_net_csv.is_some()
    }

    /// The dialog that asks for the rows of a CSV net; the message of the import, if it ran.
    pub fn net_csv_dialog_ui(
        &mut self,
        ctx: &egui::Context,
        editor: &mut Editor,
    ) -> Option<Result<String, String>> {
        let (points, rows) = self.pending_net_csv.as_mut()?;
        let n = points.len();
        let mut choice = None;
        egui::Modal::new(egui::Id::unique("net csv shape")).show(ctx, |ui| {
            ui.heading("Shape of the control net");
            ui.label(format!("The file has {n} points, read row by row."));
            let typed = crate::widgets::TypedCount::default();
            ui.horizontal(|ui| {
                let l = ui.label("rows");
                // A typed 0, 1.5 or NaN is refused with its reason, not clamped to a shape.
                if ui
                    .add(typed.field("the rows", rows, 1..=n.max(1)))
                    .labelled_by(l.id)
                    .changed()
                {
                    self.net_csv_refused = None;
                }
                if n % (*rows).max(1) == 0 {
                    ui.label(format!("× {} columns", n / (*rows).max(1)));
                } else {
                    ui.colored_label(ERROR_COLOR, format!("{n} is not a multiple of {rows}"));
                }
            });
            if let Some(m) = typed.message() {
                self.net_csv_refused = Some(m);
            }
            if let Some(m) = &self.net_csv_refused {
                ui.colored_label(ERROR_COLOR, format!("Not taken: {m}"));
            }
            let whole = n % (*rows).max(1) == 0;
            ui.horizontal(|ui| {
                if ui.add_enabled(whole, egui::Button::new("Import")).clicked() {
                    choice = Some(true);
                }
                if ui.button("Cancel").clicked() {
                    choice = Some(false);
                }
            });
            // From the keyboard: Return imports the shape shown (rows typed and entered with
            // it), Escape cancels.
            let (enter, escape) = ctx.input(|i| {
                (
                    i.key_pressed(egui::Key::Enter),
                    i.key_pressed(egui::Key::Escape),
                )
            });
            if choice.is_none() && escape {
                choice = Some(false);
            } else if choice.is_none()
                && enter
                && whole
                && self.net_csv_refused.is_none()
                && !ctx.egui_wants_keyboard_input()
            {
                choice = Some(true);
            }
        });
        let choice = choice?;
        self.net_csv_refused = None;
        match choice {
            true => {
                let (points, rows) = self.pending_net_csv.take()?;
                Some(self.apply_net_points(editor, points, rows))
            }
            false => {
                self.pending_net_csv = None;
                None
            }
        }
    }
}

/// The rows a net's points (row-major) show: the first row length `c` (a divisor of their
/// count) such that one coordinate is the same along each run of `c` points and changes from
/// run to run (a grid sampled row by row, `(x_j, y_i, z)`), else the side of a square count,
/// else the divisor nearest it. At least 1.
pub fn grid_rows_guess(points: &[[f64; 3]]) -> usize {
    let n = points.len();
    if n == 0 {
        return 1;
    }
    let same = |a: f64, b: f64| a == b || (a - b).abs() <= 1e-12 * a.abs().max(b.abs());
    for c in 2..=n / 2 {
        if !n.is_multiple_of(c) {
            continue;
        }
        let rows: Vec<&[[f64; 3]]> = points.chunks(c).collect();
        let shows = (0..3).any(|k| {
            rows.iter()
                .all(|row| row.iter().all(|p| same(p[k], row[0][k])))
                && rows.windows(2).all(|w| !same(w[0][0][k], w[1][0][k]))
        });
        if shows {
            return n / c;
        }
    }
    let side = (n as f64).sqrt().round() as usize;
    if side * side == n {
        return side;
    }
    (1..=n)
        .filter(|r| n.is_multiple_of(*r))
        .min_by_key(|&r| r.abs_diff(side))
        .unwrap_or(1)
}

#[cfg(test)]
mod grid_guess_tests {
    use super::grid_rows_guess;

    /// The rows of points sampled row by row are read off their coordinates, whether the count
    /// is a square or not; points without such a pattern get the square (or the nearest
    /// divisor).
    #[test]
    fn grid_rows_are_read_off_the_points() {
        let grid = |rows: usize, cols: usize, swap: bool| -> Vec<[f64; 3]> {
            (0..rows * cols)
                .map(|i| {
                    let (r, c) = ((i / cols) as f64, (i % cols) as f64);
                    if swap {
                        [r, c, (r * c).sin()]
                    } else {
                        [c, r, (r + c).cos()]
                    }
                })
                .collect()
        };
        for (rows, cols) in [(4, 9), (9, 4), (6, 6), (2, 8), (5, 7)] {
            for swap in [false, true] {
                assert_eq!(
                    grid_rows_guess(&grid(rows, cols, swap)),
                    rows,
                    "{rows}×{cols}"
                );
            }
        }
        let scattered: Vec<[f64; 3]> = (0..36)
            .map(|i| [f64::from(i).sin(), f64::from(i).cos(), 0.0])
            .collect();
        assert_eq!(grid_rows_guess(&scattered), 6);
        let thirty: Vec<[f64; 3]> = (0..30)
            .map(|i| [f64::from(i).sin(), f64::from(i).cos(), 0.0])
            .collect();
        assert_eq!(grid_rows_guess(&thirty), 5);
        assert_eq!(grid_rows_guess(&[]), 1);
    }

    proptest::proptest! {
        /// Any points, of any values (NaN and infinities too), get rows that divide their
        /// count: a shape the dialog can import as it stands.
        #[test]
        fn any_points_get_rows_that_divide_their_count(
            points in proptest::collection::vec(
                proptest::array::uniform3(proptest::num::f64::ANY),
                0..200,
            ),
        ) {
            let rows = grid_rows_guess(&points);
            proptest::prop_assert!(rows >= 1);
            proptest::prop_assert!(points.is_empty() || points.len() % rows == 0);
        }
    }
}
