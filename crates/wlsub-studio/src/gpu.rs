//! The bridge to wlsub-render: GPU objects made once and kept in egui_wgpu's callback
//! resources, and paint callbacks that carry each frame's scene.

use std::collections::HashMap;
use std::ops::Range;

use eframe::egui_wgpu::{self, wgpu};
use wlsub_render::{
    CurveLayer, CurveLayerKind, CurveRenderer, CurveScene, LineLayer3d, MeshLayer, SurfaceRenderer,
    SurfaceScene, View2d,
};

use crate::buffers::ChangeLog;
use crate::surfaces::view::SceneChanges;

/// How many 2D views get a renderer at start-up (more are made when first needed).
const INITIAL_VIEWS: u64 = 2;

/// The renderers of all views, stored in `egui_wgpu::Renderer::callback_resources`.
pub struct StudioGpu {
    format: wgpu::TextureFormat,
    curves: HashMap<u64, CurveRenderer>,
    surfaces: HashMap<u64, SurfaceRenderer>,
    /// The revision each renderer last uploaded for each layer: `(view, layer) → revision`.
    curve_uploads: Uploads,
    mesh_uploads: Uploads,
    line_uploads: Uploads,
}

/// The revision a renderer holds for each of its layers (layers are matched by index).
#[derive(Default)]
struct Uploads(HashMap<(u64, usize), u64>);

impl Uploads {
    /// The range to upload for layer `index` of view `view` at `revision`: what changed since
    /// the revision the renderer holds, or None (everything) when that is not known.
    fn dirty(&self, view: u64, index: usize, changes: Option<&ChangeLog>) -> Option<Range<usize>> {
        let held = self.0.get(&(view, index))?;
        changes?.dirty_since(*held)
    }

    /// [`Uploads::dirty`] as the changed ranges themselves.
    fn dirty_ranges(
        &self,
        view: u64,
        index: usize,
        changes: Option<&ChangeLog>,
    ) -> Option<Vec<Range<usize>>> {
        let held = self.0.get(&(view, index))?;
        changes?.dirty_ranges_since(*held)
    }

    /// Records what the renderer holds after `prepare`: `Some(revision)` when it uploaded the
    /// layer, None when it skipped it (then the next upload is a full one).
    fn record(&mut self, view: u64, index: usize, revision: Option<u64>) {
        match revision {
            Some(r) => {
                self.0.insert((view, index), r);
            }
            None => {
                self.0.remove(&(view, index));
            }
        }
    }

    fn truncate(&mut self, view: u64, len: usize) {
        self.0.retain(|&(v, i), _| v != view || i < len);
    }
}

impl StudioGpu {
    fn new(device: &wgpu::Device, format: wgpu::TextureFormat) -> Self {
        let curves = (0..INITIAL_VIEWS)
            .map(|id| (id, CurveRenderer::new(device, format)))
            .collect();
        StudioGpu {
            format,
            curves,
            surfaces: HashMap::new(),
            curve_uploads: Uploads::default(),
            mesh_uploads: Uploads::default(),
            line_uploads: Uploads::default(),
        }
    }

    /// For each 3D view, by view id, how many offscreen images its renderer has drawn.
    pub fn surface_images_drawn(&self) -> Vec<(u64, u64)> {
        let mut drawn: Vec<(u64, u64)> = self
            .surfaces
            .iter()
            .map(|(&view, renderer)| (view, renderer.images_drawn()))
            .collect();
        drawn.sort_unstable();
        drawn
    }
}

/// Makes the GPU objects once and registers them with egui's renderer. Returns a description
/// of the adapter for the status bar.
pub fn register(render_state: &egui_wgpu::RenderState) -> String {
    let gpu = StudioGpu::new(&render_state.device, render_state.target_format);
    render_state.renderer.write().callback_resources.insert(gpu);
    let info = render_state.adapter.get_info();
    format!("{} ({:?})", info.name, info.backend)
}

/// One frame of one 2D view.
pub struct CurveCallback {
    /// Which view (each has its own GPU buffers).
    pub view_id: u64,
    /// What to draw (the layers' `dirty` ranges are filled in here, per renderer).
    pub scene: CurveScene,
    /// What changed between recent revisions of each layer, parallel to `scene.layers`.
    pub changes: Vec<ChangeLog>,
    /// Where the view looks.
    pub view: View2d,
}

/// Whether the renderer uploads `layer` when preparing it in `view` (as `CurveRenderer::prepare`
/// decides: visible, a drawable view, a positive size, not transparent, some points).
fn curve_layer_uploaded(layer: &CurveLayer, view: &View2d) -> bool {
    let view_ok = view.center.iter().all(|c| c.is_finite())
        && view.pixels_per_unit.is_finite()
        && view.pixels_per_unit > 0.0
        && view.size_px.iter().all(|s| s.is_finite() && *s >= 0.5);
    let size = match layer.kind {
        CurveLayerKind::Polyline { width_px, .. } => width_px,
        CurveLayerKind::Points { radius_px, .. } => radius_px,
    };
    layer.visible
        && view_ok
        && size.is_finite()
        && size > 0.0
        && layer.color[3] > 0
        && !layer.points.is_empty()
}

/// Whether the renderer uploads mesh `layer` (visible and not transparent).
fn mesh_layer_uploaded(layer: &MeshLayer) -> bool {
    layer.visible && layer.color[3] > 0
}

/// Whether the renderer uploads line `layer` (as `SurfaceRenderer::prepare` decides).
fn line_layer_uploaded(layer: &LineLayer3d) -> bool {
    layer.visible && layer.color[3] > 0 && layer.width_px.is_finite() && layer.width_px > 0.0
}

impl egui_wgpu::CallbackTrait for CurveCallback {
    fn prepare(
        &self,
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        _screen_descriptor: &egui_wgpu::ScreenDescriptor,
        _egui_encoder: &mut wgpu::CommandEncoder,
        resources: &mut egui_wgpu::CallbackResources,
    ) -> Vec<wgpu::CommandBuffer> {
        if let Some(gpu) = resources.get_mut::<StudioGpu>() {
            let format = gpu.format;
            let view = self.view_id;
            let mut scene = self.scene.clone();
            for (i, layer) in scene.layers.iter_mut().enumerate() {
                layer.dirty = gpu.curve_uploads.dirty(view, i, self.changes.get(i));
            }
            gpu.curves
                .entry(view)
                .or_insert_with(|| CurveRenderer::new(device, format))
                .prepare(device, queue, &scene, &self.view);
            for (i, layer) in scene.layers.iter().enumerate() {
                let uploaded = curve_layer_uploaded(layer, &self.view);
                gpu.curve_uploads
                    .record(view, i, uploaded.then_some(layer.revision));
            }
            gpu.curve_uploads.truncate(view, scene.layers.len());
        }
        Vec::new()
    }

    fn paint(
        &self,
        _info: egui::PaintCallbackInfo,
        render_pass: &mut wgpu::RenderPass<'static>,
        resources: &egui_wgpu::CallbackResources,
    ) {
        if let Some(renderer) = resources
            .get::<StudioGpu>()
            .and_then(|gpu| gpu.curves.get(&self.view_id))
        {
            renderer.paint(render_pass);
        }
    }
}

/// One frame of one 3D view.
pub struct SurfaceCallback {
    /// Which view.
    pub view_id: u64,
    /// What to draw (the layers' `dirty` ranges are filled in here, per renderer).
    pub scene: SurfaceScene,
    /// What changed between recent revisions of the meshes and line layers.
    pub changes: SceneChanges,
    /// The camera.
    pub camera: wlsub_render::OrbitCamera,
    /// The view's size in physical pixels.
    pub size_px: [u32; 2],
}

impl egui_wgpu::CallbackTrait for SurfaceCallback {
    fn prepare(
        &self,
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        _screen_descriptor: &egui_wgpu::ScreenDescriptor,
        _egui_encoder: &mut wgpu::CommandEncoder,
        resources: &mut egui_wgpu::CallbackResources,
    ) -> Vec<wgpu::CommandBuffer> {
        let Some(gpu) = resources.get_mut::<StudioGpu>() else {
            return Vec::new();
        };
        let format = gpu.format;
        let view = self.view_id;
        let mut scene = self.scene.clone();
        for (i, mesh) in scene.meshes.iter_mut().enumerate() {
            mesh.dirty = gpu
                .mesh_uploads
                .dirty_ranges(view, i, self.changes.meshes.get(i));
        }
        for (i, lines) in scene.lines.iter_mut().enumerate() {
            lines.dirty = gpu
                .line_uploads
                .dirty_ranges(view, i, self.changes.lines.get(i));
        }
        let commands = gpu
            .surfaces
            .entry(view)
            .or_insert_with(|| SurfaceRenderer::new(device, format))
            .prepare(device, queue, &scene, &self.camera, self.size_px);
        // Without a command buffer the renderer did not look at the layers.
        let prepared = commands.is_some();
        for (i, mesh) in scene.meshes.iter().enumerate() {
            let uploaded = prepared && mesh_layer_uploaded(mesh);
            gpu.mesh_uploads
                .record(view, i, uploaded.then_some(mesh.revision));
        }
        gpu.mesh_uploads.truncate(view, scene.meshes.len());
        for (i, lines) in scene.lines.iter().enumerate() {
            let uploaded = prepared && line_layer_uploaded(lines);
            gpu.line_uploads
                .record(view, i, uploaded.then_some(lines.revision));
        }
        gpu.line_uploads.truncate(view, scene.lines.len());
        commands.into_iter().collect()
    }

    fn paint(
        &self,
        _info: egui::PaintCallbackInfo,
        render_pass: &mut wgpu::RenderPass<'static>,
        resources: &egui_wgpu::CallbackResources,
    ) {
        if let Some(renderer) = resources
            .get::<StudioGpu>()
            .and_then(|gpu| gpu.surfaces.get(&self.view_id))
        {
            renderer.paint(render_pass);
        }
    }
}
