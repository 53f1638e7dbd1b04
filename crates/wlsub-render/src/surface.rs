//! 3D rendering: lit meshes, wireframe / control-net lines and control vertices.

use std::ops::Range;
use std::sync::Arc;

use bytemuck::{Pod, Zeroable};
use glam::{Mat4, Vec3};

use crate::RenderError;
use crate::camera::OrbitCamera;
use crate::color::{clear_color, premultiplied_linear};
use crate::gpu::{
    GrowBuffer, OffscreenColor, TargetDesc, checked_size, read_back_rgba8, usable_size,
    with_error_scopes,
};

/// Format of the offscreen colour target (lighting and blending in linear light).
const COLOR_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Rgba8UnormSrgb;
/// Format of the offscreen depth target (reversed: 1 near, 0 far).
const DEPTH_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Depth32Float;
/// Fraction of their view depth by which lines are pulled towards the eye.
const LINE_DEPTH_BIAS: f32 = 3e-3;
/// Largest line width or marker radius honoured, in pixels.
const MAX_SIZE_PX: f32 = 4096.0;
/// Bytes per 3D position.
const VEC3_BYTES: u64 = std::mem::size_of::<[f32; 3]>() as u64;
/// Bytes per line instance (two positions).
const SEGMENT_BYTES: u64 = 2 * VEC3_BYTES;

/// A triangle mesh, drawn lit (two-sided Lambert + ambient + a little specular).
///
/// Quad or triangle edges to show as a wireframe are given separately, as a
/// [`LineLayer3d`] (that is also how control nets are drawn).
#[derive(Clone, Debug, PartialEq)]
pub struct MeshLayer {
    /// Vertex positions, world space.
    pub positions: Arc<Vec<[f32; 3]>>,
    /// Vertex normals (any length; need not be unit). When there are fewer
    /// normals than positions, or a normal is zero, the facet normal is used.
    pub normals: Arc<Vec<[f32; 3]>>,
    /// Vertex indices, three per triangle (a trailing partial triangle is ignored).
    /// A mesh with an index out of range is not drawn.
    pub triangles: Arc<Vec<u32>>,
    /// sRGB-encoded, unmultiplied base colour. Translucent meshes are blended
    /// but not sorted.
    pub color: [u8; 4],
    /// Change counter: buffers are uploaded again only when it changes.
    pub revision: u64,
    /// When `Some` and the vertex and index counts are unchanged, only the
    /// vertices (positions and normals) in these ranges changed since the
    /// previous revision; the triangles are kept.
    pub dirty: Option<Vec<Range<usize>>>,
    /// Draw the layer at all.
    pub visible: bool,
}

/// Thick anti-aliased 3D line segments (wireframes, control nets).
///
/// Depth-tested against meshes, pulled slightly towards the eye so lines
/// lying on a surface show; they do not hide each other.
#[derive(Clone, Debug, PartialEq)]
pub struct LineLayer3d {
    /// Vertex positions, world space.
    pub positions: Arc<Vec<[f32; 3]>>,
    /// Segments as pairs of indices into `positions` (pairs out of range are skipped).
    pub segments: Arc<Vec<[u32; 2]>>,
    /// sRGB-encoded, unmultiplied colour.
    pub color: [u8; 4],
    /// Line width in physical pixels.
    pub width_px: f32,
    /// Change counter: the segments are uploaded again only when it changes.
    pub revision: u64,
    /// When `Some` and the position and segment counts are unchanged, only the
    /// segments in these ranges (indices into `segments`) changed since the
    /// previous revision.
    pub dirty: Option<Vec<Range<usize>>>,
    /// Draw the layer at all.
    pub visible: bool,
}

/// Disc markers at 3D points (control vertices), with a dark outline ring.
///
/// Markers are always drawn on top of everything (no depth test), so every
/// control vertex stays visible and pickable.
#[derive(Clone, Debug, PartialEq)]
pub struct PointLayer3d {
    /// Marker positions, world space.
    pub positions: Arc<Vec<[f32; 3]>>,
    /// sRGB-encoded, unmultiplied colour.
    pub color: [u8; 4],
    /// Disc radius in physical pixels.
    pub radius_px: f32,
    /// Change counter: the positions are uploaded again only when it changes.
    pub revision: u64,
    /// Draw the layer at all.
    pub visible: bool,
    /// Index of a marker drawn 1.5× larger with a white ring (hover / selection).
    pub highlighted: Option<usize>,
}

/// A 3D scene: meshes, then lines, then points are drawn.
#[derive(Clone, Debug, PartialEq)]
pub struct SurfaceScene {
    /// Lit triangle meshes, matched to GPU buffers by index.
    pub meshes: Vec<MeshLayer>,
    /// Line layers, matched to GPU buffers by index.
    pub lines: Vec<LineLayer3d>,
    /// Point-marker layers, matched to GPU buffers by index.
    pub points: Vec<PointLayer3d>,
    /// sRGB-encoded, unmultiplied background colour.
    pub background: [u8; 4],
    /// Direction towards a directional light, in view space (+z points from
    /// the scene to the eye, +y up on screen): `[0, 0, 1]` is a headlight.
    /// A zero or non-finite vector means a headlight.
    pub light_dir_view: [f32; 3],
}

impl Default for SurfaceScene {
    fn default() -> Self {
        Self {
            meshes: Vec::new(),
            lines: Vec::new(),
            points: Vec::new(),
            background: [30, 30, 34, 255],
            light_dir_view: [0.3, 0.4, 1.0],
        }
    }
}

/// Per-frame uniform block (matches `Frame` in `surface.wgsl`).
#[repr(C)]
#[derive(Clone, Copy, Pod, Zeroable)]
struct FrameUniform {
    clip_from_world: [[f32; 4]; 4],
    view_from_world: [[f32; 4]; 4],
    clip_from_view: [[f32; 4]; 4],
    light_dir_view: [f32; 4],
    viewport: [f32; 4],
}

/// Per-layer uniform block (matches `Layer` in `surface.wgsl`).
#[repr(C)]
#[derive(Clone, Copy, Pod, Zeroable)]
struct LayerUniform {
    color: [f32; 4],
    size_px: f32,
    highlighted: u32,
    _pad: [f32; 2],
}

/// A small uniform buffer and its bind group.
struct LayerBinding {
    buffer: wgpu::Buffer,
    bind_group: wgpu::BindGroup,
}

impl LayerBinding {
    fn new(device: &wgpu::Device, layout: &wgpu::BindGroupLayout) -> Self {
        let buffer = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("wlsub surface layer uniform"),
            size: std::mem::size_of::<LayerUniform>() as u64,
            usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        let bind_group = device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("wlsub surface layer"),
            layout,
            entries: &[wgpu::BindGroupEntry {
                binding: 0,
                resource: buffer.as_entire_binding(),
            }],
        });
        Self { buffer, bind_group }
    }

    fn write(&self, queue: &wgpu::Queue, color: [u8; 4], size_px: f32, highlighted: Option<usize>) {
        let uniform = LayerUniform {
            color: premultiplied_linear(color),
            size_px,
            highlighted: highlighted
                .and_then(|i| u32::try_from(i).ok())
                .unwrap_or(u32::MAX),
            _pad: [0.0; 2],
        };
        queue.write_buffer(&self.buffer, 0, bytemuck::bytes_of(&uniform));
    }
}

/// What a mesh's GPU buffers hold.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
struct MeshUploaded {
    revision: u64,
    vertices: usize,
    indices: usize,
    /// The normals buffer was filled from `normals` (same count as positions).
    own_normals: bool,
    /// All indices were in range.
    valid: bool,
}

struct GpuMesh {
    positions: GrowBuffer,
    normals: GrowBuffer,
    indices: GrowBuffer,
    binding: LayerBinding,
    uploaded: Option<MeshUploaded>,
    /// Indices to draw this frame (0 = skip).
    draw: u32,
}

struct GpuLines {
    segments: GrowBuffer,
    binding: LayerBinding,
    /// (revision, positions, segments) of the upload, and the instances written.
    uploaded: Option<(u64, usize, usize, u32)>,
    draw: u32,
}

struct GpuPoints {
    positions: GrowBuffer,
    binding: LayerBinding,
    uploaded: Option<(u64, usize)>,
    draw: u32,
}

/// The offscreen targets for one image size.
struct Offscreen {
    size: [u32; 2],
    color: OffscreenColor,
    composite_bind_group: wgpu::BindGroup,
}

/// Draws [`SurfaceScene`]s into its own colour + depth target in `prepare`
/// and composites that image into someone else's pass (egui's) in `paint`.
///
/// The offscreen target is `Rgba8UnormSrgb` + `Depth32Float` (reversed
/// depth), 4× multisampled with a resolve texture when the device guarantees
/// 4× MSAA for both formats (it does on every WebGPU-conformant device), and
/// is recreated when the size changes. GPU buffers are kept per layer and
/// reused between frames.
pub struct SurfaceRenderer {
    target: TargetDesc,
    sample_count: u32,
    frame_buffer: wgpu::Buffer,
    frame_bind_group: wgpu::BindGroup,
    layer_layout: wgpu::BindGroupLayout,
    mesh_pipeline: wgpu::RenderPipeline,
    line_pipeline: wgpu::RenderPipeline,
    point_pipeline: wgpu::RenderPipeline,
    composite_layout: wgpu::BindGroupLayout,
    composite_pipeline: wgpu::RenderPipeline,
    offscreen: Option<Offscreen>,
    meshes: Vec<GpuMesh>,
    lines: Vec<GpuLines>,
    points: Vec<GpuPoints>,
    has_image: bool,
    /// What the offscreen image holds: a frame that would draw the same is not drawn again.
    drawn: Option<ImageKey>,
    images_drawn: u64,
}

/// Everything an offscreen image is drawn from: the frame uniform, the background, and per
/// layer what its buffers hold, how much of them is drawn and its uniform.
#[derive(Clone, Debug, PartialEq)]
struct ImageKey {
    frame: Vec<u8>,
    background: [u8; 4],
    layers: Vec<LayerKey>,
}

/// One layer's share of an [`ImageKey`].
#[derive(Clone, Copy, Debug, PartialEq)]
enum LayerKey {
    Mesh(Option<MeshUploaded>, u32, [u8; 4]),
    Lines(Option<(u64, usize, usize, u32)>, u32, [u8; 4], u32),
    Points(Option<(u64, usize)>, u32, [u8; 4], u32, Option<usize>),
}

fn uniform_layout_entry(size: usize) -> wgpu::BindGroupLayoutEntry {
    wgpu::BindGroupLayoutEntry {
        binding: 0,
        visibility: wgpu::ShaderStages::VERTEX_FRAGMENT,
        ty: wgpu::BindingType::Buffer {
            ty: wgpu::BufferBindingType::Uniform,
            has_dynamic_offset: false,
            min_binding_size: wgpu::BufferSize::new(size as u64),
        },
        count: None,
    }
}

/// 4 when the device guarantees 4× MSAA for the offscreen formats, else 1.
fn offscreen_sample_count(device: &wgpu::Device) -> u32 {
    let features = device.features();
    let msaa = |f: wgpu::TextureFormat| f.guaranteed_format_features(features).flags;
    if msaa(COLOR_FORMAT).sample_count_supported(4)
        && msaa(COLOR_FORMAT).contains(wgpu::TextureFormatFeatureFlags::MULTISAMPLE_RESOLVE)
        && msaa(DEPTH_FORMAT).sample_count_supported(4)
    {
        4
    } else {
        1
    }
}

impl SurfaceRenderer {
    /// Creates a renderer that composites into single-sampled passes without
    /// depth into `target_format`.
    pub fn new(device: &wgpu::Device, target_format: wgpu::TextureFormat) -> Self {
        Self::with_target(device, TargetDesc::new(target_format))
    }

    /// Creates a renderer that composites into passes described by `target`.
    pub fn with_target(device: &wgpu::Device, target: TargetDesc) -> Self {
        let sample_count = offscreen_sample_count(device);
        let shader = device.create_shader_module(wgpu::ShaderModuleDescriptor {
            label: Some("wlsub surface shader"),
            source: wgpu::ShaderSource::Wgsl(include_str!("surface.wgsl").into()),
        });
        let frame_layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("wlsub surface frame"),
            entries: &[uniform_layout_entry(std::mem::size_of::<FrameUniform>())],
        });
        let layer_layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("wlsub surface layer"),
            entries: &[uniform_layout_entry(std::mem::size_of::<LayerUniform>())],
        });
        let frame_buffer = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("wlsub surface frame uniform"),
            size: std::mem::size_of::<FrameUniform>() as u64,
            usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        let frame_bind_group = device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("wlsub surface frame"),
            layout: &frame_layout,
            entries: &[wgpu::BindGroupEntry {
                binding: 0,
                resource: frame_buffer.as_entire_binding(),
            }],
        });
        let layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("wlsub surface pipeline layout"),
            bind_group_layouts: &[Some(&frame_layout), Some(&layer_layout)],
            immediate_size: 0,
        });

        let vec3_attr = |location, offset| wgpu::VertexAttribute {
            format: wgpu::VertexFormat::Float32x3,
            offset,
            shader_location: location,
        };
        let position_attr = [vec3_attr(0, 0)];
        let normal_attr = [vec3_attr(1, 0)];
        let segment_attrs = [vec3_attr(0, 0), vec3_attr(1, VEC3_BYTES)];
        let pipeline = |label: &str,
                        vs: &str,
                        fs: &str,
                        buffers: &[Option<wgpu::VertexBufferLayout<'_>>],
                        depth_write: bool,
                        depth_compare: wgpu::CompareFunction| {
            device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
                label: Some(label),
                layout: Some(&layout),
                vertex: wgpu::VertexState {
                    module: &shader,
                    entry_point: Some(vs),
                    compilation_options: wgpu::PipelineCompilationOptions::default(),
                    buffers,
                },
                primitive: wgpu::PrimitiveState::default(),
                depth_stencil: Some(wgpu::DepthStencilState {
                    format: DEPTH_FORMAT,
                    depth_write_enabled: Some(depth_write),
                    depth_compare: Some(depth_compare),
                    stencil: wgpu::StencilState::default(),
                    bias: wgpu::DepthBiasState::default(),
                }),
                multisample: wgpu::MultisampleState {
                    count: sample_count,
                    ..wgpu::MultisampleState::default()
                },
                fragment: Some(wgpu::FragmentState {
                    module: &shader,
                    entry_point: Some(fs),
                    compilation_options: wgpu::PipelineCompilationOptions::default(),
                    targets: &[Some(wgpu::ColorTargetState {
                        format: COLOR_FORMAT,
                        blend: Some(wgpu::BlendState::PREMULTIPLIED_ALPHA_BLENDING),
                        write_mask: wgpu::ColorWrites::ALL,
                    })],
                }),
                multiview_mask: None,
                cache: None,
            })
        };
        let mesh_pipeline = pipeline(
            "wlsub surface meshes",
            "vs_mesh",
            "fs_mesh",
            &[
                Some(wgpu::VertexBufferLayout {
                    array_stride: VEC3_BYTES,
                    step_mode: wgpu::VertexStepMode::Vertex,
                    attributes: &position_attr,
                }),
                Some(wgpu::VertexBufferLayout {
                    array_stride: VEC3_BYTES,
                    step_mode: wgpu::VertexStepMode::Vertex,
                    attributes: &normal_attr,
                }),
            ],
            true,
            wgpu::CompareFunction::Greater,
        );
        let line_pipeline = pipeline(
            "wlsub surface lines",
            "vs_line",
            "fs_line",
            &[Some(wgpu::VertexBufferLayout {
                array_stride: SEGMENT_BYTES,
                step_mode: wgpu::VertexStepMode::Instance,
                attributes: &segment_attrs,
            })],
            false,
            wgpu::CompareFunction::GreaterEqual,
        );
        let point_pipeline = pipeline(
            "wlsub surface points",
            "vs_point",
            "fs_point",
            &[Some(wgpu::VertexBufferLayout {
                array_stride: VEC3_BYTES,
                step_mode: wgpu::VertexStepMode::Instance,
                attributes: &position_attr,
            })],
            false,
            wgpu::CompareFunction::Always,
        );

        let composite_shader = device.create_shader_module(wgpu::ShaderModuleDescriptor {
            label: Some("wlsub surface composite shader"),
            source: wgpu::ShaderSource::Wgsl(include_str!("composite.wgsl").into()),
        });
        let composite_layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("wlsub surface composite"),
            entries: &[wgpu::BindGroupLayoutEntry {
                binding: 0,
                visibility: wgpu::ShaderStages::FRAGMENT,
                ty: wgpu::BindingType::Texture {
                    sample_type: wgpu::TextureSampleType::Float { filterable: false },
                    view_dimension: wgpu::TextureViewDimension::D2,
                    multisampled: false,
                },
                count: None,
            }],
        });
        let composite_pipeline_layout =
            device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
                label: Some("wlsub surface composite"),
                bind_group_layouts: &[Some(&composite_layout)],
                immediate_size: 0,
            });
        let composite_pipeline = device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
            label: Some("wlsub surface composite"),
            layout: Some(&composite_pipeline_layout),
            vertex: wgpu::VertexState {
                module: &composite_shader,
                entry_point: Some("vs_composite"),
                compilation_options: wgpu::PipelineCompilationOptions::default(),
                buffers: &[],
            },
            primitive: wgpu::PrimitiveState::default(),
            depth_stencil: target.passive_depth_state(),
            multisample: wgpu::MultisampleState {
                count: target.samples(),
                ..wgpu::MultisampleState::default()
            },
            fragment: Some(wgpu::FragmentState {
                module: &composite_shader,
                entry_point: Some(if target.format.is_srgb() {
                    "fs_composite_srgb"
                } else {
                    "fs_composite_unorm"
                }),
                compilation_options: wgpu::PipelineCompilationOptions::default(),
                targets: &[Some(wgpu::ColorTargetState {
                    format: target.format,
                    blend: Some(wgpu::BlendState::PREMULTIPLIED_ALPHA_BLENDING),
                    write_mask: wgpu::ColorWrites::ALL,
                })],
            }),
            multiview_mask: None,
            cache: None,
        });

        Self {
            target,
            sample_count,
            frame_buffer,
            frame_bind_group,
            layer_layout,
            mesh_pipeline,
            line_pipeline,
            point_pipeline,
            composite_layout,
            composite_pipeline,
            offscreen: None,
            meshes: Vec::new(),
            lines: Vec::new(),
            points: Vec::new(),
            has_image: false,
            drawn: None,
            images_drawn: 0,
        }
    }

    /// The pass description the composite pipeline was made for.
    pub fn target(&self) -> TargetDesc {
        self.target
    }

    /// Sample count of the offscreen render (4, or 1 without MSAA).
    pub fn sample_count(&self) -> u32 {
        self.sample_count
    }

    /// How many offscreen images `prepare` has drawn: a frame that would draw
    /// what the last image shows (same camera, size, layers, revisions and
    /// styles) keeps that image instead, so a still scene costs nothing
    /// however large it is.
    pub fn images_drawn(&self) -> u64 {
        self.images_drawn
    }

    /// Uploads what changed and records the offscreen render of `scene` seen
    /// by `camera` at `size_px` physical pixels (or keeps the last image if
    /// the render would draw the same; see [`SurfaceRenderer::images_drawn`]).
    ///
    /// Returns the command buffer, which the caller must submit before the
    /// pass that `paint` records into (egui_wgpu does that with the buffers
    /// returned from `CallbackTrait::prepare`). Returns `None`, and `paint`
    /// draws nothing, when the size is zero or larger than the device allows.
    pub fn prepare(
        &mut self,
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        scene: &SurfaceScene,
        camera: &OrbitCamera,
        size_px: [u32; 2],
    ) -> Option<wgpu::CommandBuffer> {
        self.has_image = false;
        let size = usable_size(device, size_px)?;
        let frame = self.write_frame(queue, scene, camera, size);
        let layers = self.sync_layers(device, queue, scene);
        self.ensure_offscreen(device, size);
        let offscreen = self.offscreen.as_ref()?;
        let key = ImageKey {
            frame: bytemuck::bytes_of(&frame).to_vec(),
            background: scene.background,
            layers,
        };

        let mut encoder = device.create_command_encoder(&wgpu::CommandEncoderDescriptor {
            label: Some("wlsub surface render"),
        });
        if self.drawn.as_ref() == Some(&key) {
            self.has_image = true;
            return Some(encoder.finish());
        }
        {
            let mut pass = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
                label: Some("wlsub surface render"),
                color_attachments: &[Some(
                    offscreen
                        .color
                        .color_attachment(clear_color(scene.background, true)),
                )],
                depth_stencil_attachment: offscreen.color.depth_attachment(0.0),
                timestamp_writes: None,
                occlusion_query_set: None,
                multiview_mask: None,
            });
            pass.set_bind_group(0, &self.frame_bind_group, &[]);
            pass.set_pipeline(&self.mesh_pipeline);
            for mesh in &self.meshes {
                let (Some(p), Some(n), Some(i)) =
                    (mesh.positions.get(), mesh.normals.get(), mesh.indices.get())
                else {
                    continue;
                };
                if mesh.draw == 0 {
                    continue;
                }
                pass.set_bind_group(1, &mesh.binding.bind_group, &[]);
                pass.set_vertex_buffer(0, p.slice(..));
                pass.set_vertex_buffer(1, n.slice(..));
                pass.set_index_buffer(i.slice(..), wgpu::IndexFormat::Uint32);
                pass.draw_indexed(0..mesh.draw, 0, 0..1);
            }
            pass.set_pipeline(&self.line_pipeline);
            for lines in &self.lines {
                let Some(buffer) = lines.segments.get() else {
                    continue;
                };
                if lines.draw == 0 {
                    continue;
                }
                pass.set_bind_group(1, &lines.binding.bind_group, &[]);
                pass.set_vertex_buffer(0, buffer.slice(..u64::from(lines.draw) * SEGMENT_BYTES));
                pass.draw(0..6, 0..lines.draw);
            }
            pass.set_pipeline(&self.point_pipeline);
            for points in &self.points {
                let Some(buffer) = points.positions.get() else {
                    continue;
                };
                if points.draw == 0 {
                    continue;
                }
                pass.set_bind_group(1, &points.binding.bind_group, &[]);
                pass.set_vertex_buffer(0, buffer.slice(..u64::from(points.draw) * VEC3_BYTES));
                pass.draw(0..6, 0..points.draw);
            }
        }
        self.has_image = true;
        self.drawn = Some(key);
        self.images_drawn += 1;
        Some(encoder.finish())
    }

    /// Composites the image of the last `prepare` into `pass`, filling the
    /// pass's viewport (egui_wgpu sets it to the callback rect). Draws nothing
    /// when the last `prepare` drew nothing.
    pub fn paint(&self, pass: &mut wgpu::RenderPass<'static>) {
        let Some(offscreen) = self.offscreen.as_ref().filter(|_| self.has_image) else {
            return;
        };
        pass.set_pipeline(&self.composite_pipeline);
        pass.set_bind_group(0, &offscreen.composite_bind_group, &[]);
        pass.draw(0..3, 0..1);
    }

    /// Renders `scene` offscreen and reads the image back: `size_px`, tightly
    /// packed RGBA8 rows, top row first, sRGB-encoded, unmultiplied alpha.
    ///
    /// This is the image `paint` composites. Submits and waits for the GPU.
    ///
    /// It goes through `prepare`, so it shares the per-layer upload cache:
    /// export a *different* scene with its own renderer, or the cache may
    /// keep stale points for layers whose revisions happen to match.
    pub fn render_to_rgba(
        &mut self,
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        scene: &SurfaceScene,
        camera: &OrbitCamera,
        size_px: [u32; 2],
    ) -> Result<Vec<u8>, RenderError> {
        let size = checked_size(device, [f64::from(size_px[0]), f64::from(size_px[1])])?;
        with_error_scopes(device, || {
            let commands = self.prepare(device, queue, scene, camera, size).ok_or(
                RenderError::InvalidSize {
                    width: f64::from(size[0]),
                    height: f64::from(size[1]),
                    max: device.limits().max_texture_dimension_2d,
                },
            )?;
            queue.submit([commands]);
            let Some(offscreen) = &self.offscreen else {
                return Err(RenderError::Gpu(
                    "offscreen target missing after prepare".into(),
                ));
            };
            let encoder = device.create_command_encoder(&wgpu::CommandEncoderDescriptor {
                label: Some("wlsub surface export"),
            });
            read_back_rgba8(device, queue, encoder, &offscreen.color.resolved, size)
        })
    }

    fn write_frame(
        &self,
        queue: &wgpu::Queue,
        scene: &SurfaceScene,
        camera: &OrbitCamera,
        size: [u32; 2],
    ) -> FrameUniform {
        let aspect = size[0] as f32 / size[1] as f32;
        let view_from_world = camera.view_from_world();
        let clip_from_view = camera.clip_from_view(aspect);
        let light = Vec3::from(scene.light_dir_view);
        let light = if light.is_finite() {
            light.normalize_or(Vec3::Z)
        } else {
            Vec3::Z
        };
        let frame = FrameUniform {
            clip_from_world: (clip_from_view * view_from_world).to_cols_array_2d(),
            view_from_world: view_from_world.to_cols_array_2d(),
            clip_from_view: clip_from_view.to_cols_array_2d(),
            light_dir_view: light.extend(0.0).to_array(),
            viewport: [
                size[0] as f32,
                size[1] as f32,
                camera.near(),
                LINE_DEPTH_BIAS,
            ],
        };
        debug_assert!(Mat4::from_cols_array_2d(&frame.clip_from_world).is_finite());
        queue.write_buffer(&self.frame_buffer, 0, bytemuck::bytes_of(&frame));
        frame
    }

    fn ensure_offscreen(&mut self, device: &wgpu::Device, size: [u32; 2]) {
        if self.offscreen.as_ref().is_some_and(|o| o.size == size) {
            return;
        }
        let desc = TargetDesc {
            format: COLOR_FORMAT,
            sample_count: self.sample_count,
            depth_format: Some(DEPTH_FORMAT),
        };
        let color = OffscreenColor::new(device, &desc, size, wgpu::TextureUsages::TEXTURE_BINDING);
        self.drawn = None;
        let composite_bind_group = device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("wlsub surface composite"),
            layout: &self.composite_layout,
            entries: &[wgpu::BindGroupEntry {
                binding: 0,
                resource: wgpu::BindingResource::TextureView(&color.resolved_view),
            }],
        });
        self.offscreen = Some(Offscreen {
            size,
            color,
            composite_bind_group,
        });
    }

    /// Brings every layer's buffers and uniform up to date; returns what each will draw.
    fn sync_layers(
        &mut self,
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        scene: &SurfaceScene,
    ) -> Vec<LayerKey> {
        let layout = &self.layer_layout;
        resize_with(&mut self.meshes, scene.meshes.len(), || GpuMesh {
            positions: GrowBuffer::new("wlsub mesh positions", wgpu::BufferUsages::VERTEX),
            normals: GrowBuffer::new("wlsub mesh normals", wgpu::BufferUsages::VERTEX),
            indices: GrowBuffer::new("wlsub mesh indices", wgpu::BufferUsages::INDEX),
            binding: LayerBinding::new(device, layout),
            uploaded: None,
            draw: 0,
        });
        resize_with(&mut self.lines, scene.lines.len(), || GpuLines {
            segments: GrowBuffer::new("wlsub line segments", wgpu::BufferUsages::VERTEX),
            binding: LayerBinding::new(device, layout),
            uploaded: None,
            draw: 0,
        });
        resize_with(&mut self.points, scene.points.len(), || GpuPoints {
            positions: GrowBuffer::new("wlsub point positions", wgpu::BufferUsages::VERTEX),
            binding: LayerBinding::new(device, layout),
            uploaded: None,
            draw: 0,
        });

        let mut keys = Vec::with_capacity(self.meshes.len() + self.lines.len() + self.points.len());
        for (gpu, layer) in self.meshes.iter_mut().zip(&scene.meshes) {
            gpu.draw = 0;
            if layer.visible && layer.color[3] > 0 {
                gpu.draw = upload_mesh(device, queue, gpu, layer);
                gpu.binding.write(queue, layer.color, 0.0, None);
            }
            keys.push(LayerKey::Mesh(gpu.uploaded, gpu.draw, layer.color));
        }
        for (gpu, layer) in self.lines.iter_mut().zip(&scene.lines) {
            gpu.draw = 0;
            let width = sane_size_px(layer.width_px);
            if layer.visible && layer.color[3] > 0 && width > 0.0 {
                gpu.draw = upload_lines(device, queue, gpu, layer);
                gpu.binding.write(queue, layer.color, width, None);
            }
            keys.push(LayerKey::Lines(
                gpu.uploaded,
                gpu.draw,
                layer.color,
                width.to_bits(),
            ));
        }
        for (gpu, layer) in self.points.iter_mut().zip(&scene.points) {
            gpu.draw = 0;
            let radius = sane_size_px(layer.radius_px);
            if layer.visible && layer.color[3] > 0 && radius > 0.0 {
                gpu.draw = upload_points(device, queue, gpu, layer);
                gpu.binding
                    .write(queue, layer.color, radius, layer.highlighted);
            }
            keys.push(LayerKey::Points(
                gpu.uploaded,
                gpu.draw,
                layer.color,
                radius.to_bits(),
                layer.highlighted,
            ));
        }
        keys
    }
}

fn sane_size_px(v: f32) -> f32 {
    if v.is_finite() {
        v.clamp(0.0, MAX_SIZE_PX)
    } else {
        0.0
    }
}

fn resize_with<T>(v: &mut Vec<T>, len: usize, mut make: impl FnMut() -> T) {
    v.truncate(len);
    while v.len() < len {
        v.push(make());
    }
}

/// Brings a mesh's buffers up to date; returns the index count to draw.
fn upload_mesh(
    device: &wgpu::Device,
    queue: &wgpu::Queue,
    gpu: &mut GpuMesh,
    layer: &MeshLayer,
) -> u32 {
    let positions: &[[f32; 3]] = &layer.positions;
    let normals: &[[f32; 3]] = &layer.normals;
    let n = positions.len();
    let index_count = layer.triangles.len() / 3 * 3;
    let triangles = &layer.triangles[..index_count];
    let own_normals = normals.len() == n;
    let shape = |u: &MeshUploaded| {
        u.vertices == n && u.indices == index_count && u.own_normals == own_normals
    };
    let draw = |u: &MeshUploaded| {
        if u.valid {
            u32::try_from(u.indices).unwrap_or(0)
        } else {
            0
        }
    };
    match gpu.uploaded {
        Some(u) if shape(&u) && u.revision == layer.revision => return draw(&u),
        Some(u)
            if shape(&u)
                && let Some(ranges) = &layer.dirty =>
        {
            for range in ranges {
                let start = range.start.min(n);
                let end = range.end.min(n);
                if start < end {
                    let offset = start as u64 * VEC3_BYTES;
                    gpu.positions.write(
                        queue,
                        offset,
                        bytemuck::cast_slice(&positions[start..end]),
                    );
                    if own_normals {
                        gpu.normals.write(
                            queue,
                            offset,
                            bytemuck::cast_slice(&normals[start..end]),
                        );
                    }
                }
            }
            let u = MeshUploaded {
                revision: layer.revision,
                ..u
            };
            gpu.uploaded = Some(u);
            return draw(&u);
        }
        _ => {}
    }
    let valid = n > 0 && index_count > 0 && triangles.iter().all(|&i| (i as usize) < n);
    let vertex_bytes = n as u64 * VEC3_BYTES;
    let index_bytes = index_count as u64 * 4;
    if !(gpu.positions.reserve(device, vertex_bytes)
        && gpu.normals.reserve(device, vertex_bytes)
        && gpu.indices.reserve(device, index_bytes))
    {
        gpu.uploaded = None;
        return 0;
    }
    if valid {
        gpu.positions
            .write(queue, 0, bytemuck::cast_slice(positions));
        if own_normals {
            gpu.normals.write(queue, 0, bytemuck::cast_slice(normals));
        } else {
            // Pad (or cut) to one normal per vertex; zero means "use the facet normal".
            let mut padded = vec![[0.0f32; 3]; n];
            let k = normals.len().min(n);
            padded[..k].copy_from_slice(&normals[..k]);
            gpu.normals.write(queue, 0, bytemuck::cast_slice(&padded));
        }
        gpu.indices.write(queue, 0, bytemuck::cast_slice(triangles));
    }
    let u = MeshUploaded {
        revision: layer.revision,
        vertices: n,
        indices: index_count,
        own_normals,
        valid,
    };
    gpu.uploaded = Some(u);
    draw(&u)
}

/// Brings a line layer's instance buffer up to date; returns the instances to draw.
fn upload_lines(
    device: &wgpu::Device,
    queue: &wgpu::Queue,
    gpu: &mut GpuLines,
    layer: &LineLayer3d,
) -> u32 {
    let key = (layer.revision, layer.positions.len(), layer.segments.len());
    let positions: &[[f32; 3]] = &layer.positions;
    let instance = |&[a, b]: &[u32; 2]| {
        let a = positions.get(a as usize)?;
        let b = positions.get(b as usize)?;
        Some([a[0], a[1], a[2], b[0], b[1], b[2]])
    };
    match gpu.uploaded {
        Some((r, p, s, count)) if (r, p, s) == key => return count,
        // Every segment was drawable, so instance i is segment i: rewrite the changed ones.
        Some((_, p, s, count))
            if (p, s) == (key.1, key.2)
                && count as usize == s
                && let Some(ranges) = &layer.dirty =>
        {
            for range in ranges {
                let (start, end) = (range.start.min(s), range.end.min(s));
                let Some(changed) = layer.segments[start..end]
                    .iter()
                    .map(instance)
                    .collect::<Option<Vec<[f32; 6]>>>()
                else {
                    continue;
                };
                gpu.segments.write(
                    queue,
                    start as u64 * SEGMENT_BYTES,
                    bytemuck::cast_slice(&changed),
                );
            }
            gpu.uploaded = Some((key.0, key.1, key.2, count));
            return count;
        }
        _ => {}
    }
    let segments: Vec<[f32; 6]> = layer.segments.iter().filter_map(instance).collect();
    let Ok(count) = u32::try_from(segments.len()) else {
        gpu.uploaded = None;
        return 0;
    };
    if !gpu
        .segments
        .reserve(device, u64::from(count) * SEGMENT_BYTES)
    {
        gpu.uploaded = None;
        return 0;
    }
    gpu.segments
        .write(queue, 0, bytemuck::cast_slice(&segments));
    gpu.uploaded = Some((key.0, key.1, key.2, count));
    count
}

/// Brings a point layer's instance buffer up to date; returns the instances to draw.
fn upload_points(
    device: &wgpu::Device,
    queue: &wgpu::Queue,
    gpu: &mut GpuPoints,
    layer: &PointLayer3d,
) -> u32 {
    let positions: &[[f32; 3]] = &layer.positions;
    let Ok(count) = u32::try_from(positions.len()) else {
        return 0;
    };
    let key = (layer.revision, positions.len());
    if gpu.uploaded == Some(key) {
        return count;
    }
    if !gpu.positions.reserve(device, u64::from(count) * VEC3_BYTES) {
        gpu.uploaded = None;
        return 0;
    }
    gpu.positions
        .write(queue, 0, bytemuck::cast_slice(positions));
    gpu.uploaded = Some(key);
    count
}
