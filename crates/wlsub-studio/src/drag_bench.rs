//! What one drag event costs the studio, run headless: the command, the caches, and the
//! buffers a renderer would upload for a view of a given size (`wlsub bench`'s `studio_drag`).
//!
//! A drag event is what a frame of a drag does before drawing: the editor applies a
//! `MovePoints` (curves) or `MoveNetPoints` (surfaces) command inside a gesture, the cache
//! brings the refinements up to date in live mode (the local path, and for curves only the
//! levels the view draws), and the view builds its layers; the vertices uploaded are counted
//! with the renderer's own rule (the range a layer's change log reports since the revision the
//! renderer holds, or the whole layer). A full refinement is the same scene after a change the
//! local path cannot follow (every control point moved), refined by the same cache.

use std::collections::HashMap;
use std::time::Instant;

use wlsub_render::CurveScene;

use crate::buffers::ChangeLog;
use crate::curves::cache::{RefineCache, draw_budget};
use crate::curves::view::{Frame, ViewInput, build_scene, palette};
use wlsub_core::{Combine, SchemeParams, SurfaceFit, SurfaceParams, Weight, WindowKind};

use crate::document::{Command, Document, height_field, noisy_sphere};
use crate::editor::Editor;
use crate::surfaces::cache::SurfaceCache;
use crate::surfaces::view::{View3dState, build_scene as build_surface_scene};

/// The figures of one scene.
#[derive(Clone, Debug, PartialEq)]
pub struct DragFigures {
    /// Refined points in the scene (every compared scheme's finest level).
    pub points: usize,
    /// Median seconds of one drag event.
    pub drag_seconds: f64,
    /// Median seconds of refining the scene in full.
    pub full_seconds: f64,
    /// The most vertices one drag event uploads.
    pub uploaded_vertices: usize,
    /// The view's size in physical pixels.
    pub view_pixels: [u32; 2],
}

/// The size of the view the scenes are measured in (a 1600×900-pixel pane).
pub const VIEW_PIXELS: [u32; 2] = [1600, 900];

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v.get(v.len() / 2).copied().unwrap_or(0.0)
}

/// Which revision a renderer holds for each layer, and how many vertices it uploads to catch up
/// (the rule of `crate::gpu`).
#[derive(Default)]
struct Renderer(HashMap<usize, u64>);

impl Renderer {
    /// The vertices layer `layer` uploads to get from the revision held to `revision`: none,
    /// what `changed` counts in its change log since then, or all `len` of them.
    fn catch_up(
        &mut self,
        layer: usize,
        revision: u64,
        len: usize,
        changed: impl FnOnce(u64) -> Option<usize>,
    ) -> usize {
        let uploaded = match self.0.get(&layer) {
            Some(&held) if held == revision => 0,
            Some(&held) => changed(held).unwrap_or(len),
            None => len,
        };
        self.0.insert(layer, revision);
        uploaded
    }

    /// A layer uploaded as one range (curves).
    fn upload(
        &mut self,
        layer: usize,
        revision: u64,
        len: usize,
        changes: Option<&ChangeLog>,
    ) -> usize {
        self.catch_up(layer, revision, len, |held| {
            changes?.dirty_since(held).map(|r| r.len())
        })
    }

    /// A layer uploaded range by range (meshes, wireframes).
    fn upload_ranges(
        &mut self,
        layer: usize,
        revision: u64,
        len: usize,
        changes: Option<&ChangeLog>,
    ) -> usize {
        self.catch_up(layer, revision, len, |held| {
            let ranges = changes?.dirty_ranges_since(held)?;
            Some(ranges.iter().map(|r| r.len()).sum())
        })
    }

    fn curves(&mut self, scene: &CurveScene, changes: &[ChangeLog]) -> usize {
        let mut total = 0;
        for (i, layer) in scene.layers.iter().enumerate() {
            total += self.upload(i, layer.revision, layer.points.len(), changes.get(i));
        }
        total
    }
}

/// The heavy curve scene: a closed 21-gon refined 9 levels with `b = 3` (413,343 points) by
/// LS and WLS side by side.
pub fn curve_scene() -> Result<Editor, String> {
    let mut editor = Editor::new(Document::example());
    let points: Vec<[f64; 2]> = (0..21)
        .map(|i| {
            let t = std::f64::consts::TAU * f64::from(i) / 21.0;
            let r = 1.0 + 0.3 * (3.0 * t).cos();
            [r * t.cos(), r * t.sin()]
        })
        .collect();
    let apply = |editor: &mut Editor, c: Command| editor.apply(c).map_err(|e| e.to_string());
    apply(
        &mut editor,
        Command::SetCurvePoints {
            curve: 0,
            points,
            closed: true,
            truth: None,
        },
    )?;
    for scheme in 0..editor.document().schemes.len() {
        let mut params = editor.document().schemes[scheme].params.clone();
        params.arity = 3;
        apply(&mut editor, Command::SetSchemeParams { scheme, params })?;
        apply(&mut editor, Command::SetLevels { scheme, levels: 9 })?;
    }
    Ok(editor)
}

/// Drags control point 0 of the curve scene through `events` events.
pub fn curve_drag(events: usize) -> Result<DragFigures, String> {
    let mut editor = curve_scene()?;
    let mut cache = RefineCache::new();
    let drawn = crate::curves::view::drawn_curves(
        editor.document(),
        &(0..editor.document().schemes.len()).collect::<Vec<_>>(),
    );
    cache.set_view_width(VIEW_PIXELS[0] as f32, drawn);
    cache.update(editor.document(), false);
    let points = (0..editor.document().schemes.len())
        .filter_map(|s| cache.refined(0, s).and_then(|r| r.finest()).map(<[_]>::len))
        .sum();
    let schemes: Vec<usize> = (0..editor.document().schemes.len()).collect();
    let frame = {
        let (min, max) = crate::curves::view::data_bounds(editor.document(), &cache, &schemes);
        let pad = [0.1 * (max[0] - min[0]), 0.1 * (max[1] - min[1])];
        Frame {
            min: [min[0] - pad[0], min[1] - pad[1]],
            max: [max[0] + pad[0], max[1] + pad[1]],
            budget: draw_budget(VIEW_PIXELS[0] as f32, drawn),
        }
    };
    let pal = palette(true);
    let scene = |doc: &Document, cache: &RefineCache| {
        let input = ViewInput {
            doc,
            cache,
            schemes: schemes.clone(),
            gpu: true,
            view_id: 0,
            caption: None,
            picture: false,
        };
        build_scene(&input, &pal, 1.0, &frame)
    };
    let mut renderer = Renderer::default();
    let (s, c) = scene(editor.document(), &cache);
    renderer.curves(&s, &c);

    editor.begin_gesture();
    let mut drag = Vec::with_capacity(events);
    let mut uploaded_vertices = 0;
    for e in 0..events {
        let sign = if e % 2 == 0 { 1.0 } else { -1.0 };
        let start = Instant::now();
        editor
            .apply(Command::MovePoints {
                points: vec![(0, 0)],
                delta: [0.01 * sign, 0.005],
            })
            .map_err(|e| e.to_string())?;
        cache.update(editor.document(), true);
        let (s, c) = scene(editor.document(), &cache);
        let uploaded = renderer.curves(&s, &c);
        drag.push(start.elapsed().as_secs_f64());
        uploaded_vertices = uploaded_vertices.max(uploaded);
    }
    editor.end_gesture();
    cache.update(editor.document(), false);

    // Full refinements: every control point moves, so no local path applies.
    let mut full = Vec::new();
    for e in 0..5 {
        let doc = editor.document();
        let mut points = doc.curves[0].points.clone();
        for p in &mut points {
            p[0] += if e % 2 == 0 { 1e-3 } else { -1e-3 };
        }
        let start = Instant::now();
        editor
            .apply(Command::SetCurvePoints {
                curve: 0,
                points,
                closed: true,
                truth: None,
            })
            .map_err(|e| e.to_string())?;
        cache.update(editor.document(), true);
        full.push(start.elapsed().as_secs_f64());
    }
    Ok(DragFigures {
        points,
        drag_seconds: median(drag),
        full_seconds: median(full),
        uploaded_vertices,
        view_pixels: VIEW_PIXELS,
    })
}

/// The heavy surface scene: a 28×28 height field refined 4 levels (448×448 points) by the two
/// default schemes, one view each.
pub fn surface_scene() -> Result<Editor, String> {
    let mut editor = Editor::new(Document::example());
    editor
        .apply(Command::SetNet(height_field(28, 28, 0.0, 1)))
        .map_err(|e| e.to_string())?;
    for scheme in 0..editor.document().surfaces.schemes.len() {
        let mut value = editor.document().surfaces.schemes[scheme].clone();
        value.levels = 4;
        editor
            .apply(Command::SetSurfaceScheme { scheme, value })
            .map_err(|e| e.to_string())?;
    }
    Ok(editor)
}

/// Drags an inner vertex of the surface scene through `events` events.
pub fn surface_drag(events: usize) -> Result<DragFigures, String> {
    let mut editor = surface_scene()?;
    let net = &editor.document().surfaces.net;
    let vertex = (net.rows / 2) * net.cols + net.cols / 2;
    drag_control_vertex(&mut editor, vertex, events)
}

/// The heavy mesh scene: a quad sphere of 3 456 faces (eight valence-3 vertices) refined 3
/// levels (221 184 vertices each) by the even `ν = 2`, degree 2 mesh scheme with uniform and
/// with inverse-distance weights, one view each, shaded with its wireframe.
pub fn mesh_scene() -> Result<Editor, String> {
    let apply = |editor: &mut Editor, c: Command| editor.apply(c).map_err(|e| e.to_string());
    let mut editor = Editor::new(Document::example());
    let cage = noisy_sphere(24, 0.0, 0, 1.0, 1)?;
    apply(&mut editor, Command::SetMesh(Box::new(cage)))?;
    for (scheme, weight) in [Weight::Uniform, Weight::Inverse { power: 1.0 }]
        .into_iter()
        .enumerate()
    {
        let mut value = editor.document().surfaces.schemes[scheme].clone();
        value.params = SurfaceParams {
            curve: SchemeParams {
                weight,
                ..SchemeParams::default()
                    .with_window(WindowKind::Even)
                    .with_nu(2)
                    .with_degree(2)
            },
            fit: SurfaceFit::Total,
            combine: Combine::Product,
        };
        value.levels = 3;
        apply(&mut editor, Command::SetSurfaceScheme { scheme, value })?;
    }
    Ok(editor)
}

/// Drags a vertex of the mesh scene (one with four faces) through `events` events.
pub fn mesh_drag(events: usize) -> Result<DragFigures, String> {
    let mut editor = mesh_scene()?;
    drag_control_vertex(&mut editor, 300, events)
}

/// Drags control vertex `vertex` of the editor's surfaces workspace (net or mesh) up and down
/// through `events` events, each view drawing one scheme, and then refines the scene in full
/// (every control vertex moved) a few times.
fn drag_control_vertex(
    editor: &mut Editor,
    vertex: usize,
    events: usize,
) -> Result<DragFigures, String> {
    let mut cache = SurfaceCache::default();
    cache.set_view_size(VIEW_PIXELS[0] as f32, VIEW_PIXELS[1] as f32);
    cache.update(editor.document(), false);
    let schemes = editor.document().surfaces.schemes.len();
    let points = (0..schemes)
        .filter_map(|s| cache.result(s).and_then(|r| r.positions()).map(<[_]>::len))
        .sum();
    let camera = wlsub_render::OrbitCamera::default();
    let mut views = vec![View3dState::default(); schemes];
    let mut renderers: Vec<Renderer> = (0..schemes).map(|_| Renderer::default()).collect();
    let mut frame = |doc: &Document, cache: &SurfaceCache| -> usize {
        let mut uploaded = 0;
        for (s, (view, renderer)) in views.iter_mut().zip(&mut renderers).enumerate() {
            let (scene, changes) = build_surface_scene(doc, cache, Some(s), [0; 4], true);
            view.update_occlusion(
                &camera,
                cache,
                cache.result(s),
                doc.surfaces.view.shaded,
                true,
            );
            for (i, mesh) in scene.meshes.iter().enumerate() {
                if mesh.visible {
                    // Positions and normals share the dirty ranges.
                    let n = mesh.positions.len();
                    uploaded +=
                        2 * renderer.upload_ranges(i, mesh.revision, n, changes.meshes.get(i));
                }
            }
            for (i, lines) in scene.lines.iter().enumerate() {
                if lines.visible {
                    // Two vertices per segment.
                    let n = lines.segments.len();
                    let log = changes.lines.get(i);
                    uploaded += 2 * renderer.upload_ranges(1000 + i, lines.revision, n, log);
                }
            }
        }
        uploaded
    };
    frame(editor.document(), &cache);

    editor.begin_gesture();
    let mut drag = Vec::with_capacity(events);
    let mut uploaded_vertices = 0;
    for e in 0..events {
        let sign = if e % 2 == 0 { 1.0 } else { -1.0 };
        let start = Instant::now();
        let command = editor
            .document()
            .surfaces
            .move_command(vec![vertex], [0.0, 0.0, 0.01 * sign]);
        editor.apply(command).map_err(|e| e.to_string())?;
        cache.update(editor.document(), true);
        let uploaded = frame(editor.document(), &cache);
        drag.push(start.elapsed().as_secs_f64());
        uploaded_vertices = uploaded_vertices.max(uploaded);
    }
    editor.end_gesture();
    cache.update(editor.document(), false);

    let mut full = Vec::new();
    for e in 0..5 {
        let surfaces = &editor.document().surfaces;
        let every: Vec<usize> = (0..surfaces.control_points().len()).collect();
        let lift = if e % 2 == 0 { 1e-3 } else { -1e-3 };
        let command = surfaces.move_command(every, [0.0, 0.0, lift]);
        let start = Instant::now();
        editor.apply(command).map_err(|e| e.to_string())?;
        cache.update(editor.document(), true);
        full.push(start.elapsed().as_secs_f64());
    }
    Ok(DragFigures {
        points,
        drag_seconds: median(drag),
        full_seconds: median(full),
        uploaded_vertices,
        view_pixels: VIEW_PIXELS,
    })
}
