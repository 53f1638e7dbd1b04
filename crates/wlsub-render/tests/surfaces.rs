//! Offscreen tests of the 3D surface renderer (need a Vulkan driver, e.g. lavapipe).

mod common;

use std::f32::consts::FRAC_PI_2;
use std::sync::Arc;

use common::{Image, assert_close, draw_into_texture, gpu};
use glam::{Vec2, Vec3};
use wlsub_render::{
    LineLayer3d, MeshLayer, OrbitCamera, PointLayer3d, RenderError, SurfaceRenderer, SurfaceScene,
};

const W: u32 = 96;
const H: u32 = 96;
const SIZE: [f32; 2] = [W as f32, H as f32];
const BACKGROUND: [u8; 4] = [10, 12, 14, 255];
const ORANGE: [u8; 4] = [200, 120, 60, 255];
const BLUE: [u8; 4] = [40, 60, 220, 255];
const GREEN: [u8; 4] = [40, 210, 60, 255];
/// Light from the upper right, in front: not exactly a headlight, so the
/// specular highlight stays small.
const LIGHT: [f32; 3] = [0.5, 0.5, 1.0];

/// Eye at (0, −4, 0) looking along +y at the origin, x right, z up, 60° fov.
fn camera() -> OrbitCamera {
    OrbitCamera {
        target: Vec3::ZERO,
        distance: 4.0,
        yaw: -FRAC_PI_2,
        pitch: 0.0,
        fov_y: 60f32.to_radians(),
    }
}

/// A rectangle in the plane y = `y`, spanning x in ±`hx` and z in ±`hz`,
/// with normals pointing at the camera.
fn quad(y: f32, hx: f32, hz: f32, color: [u8; 4]) -> MeshLayer {
    MeshLayer {
        positions: Arc::new(vec![[-hx, y, -hz], [hx, y, -hz], [hx, y, hz], [-hx, y, hz]]),
        normals: Arc::new(vec![[0.0, -1.0, 0.0]; 4]),
        triangles: Arc::new(vec![0, 1, 2, 0, 2, 3]),
        color,
        revision: 0,
        dirty: None,
        visible: true,
    }
}

fn scene(meshes: Vec<MeshLayer>) -> SurfaceScene {
    SurfaceScene {
        meshes,
        lines: vec![],
        points: vec![],
        background: BACKGROUND,
        light_dir_view: LIGHT,
    }
}

fn render(scene: &SurfaceScene, name: &str) -> Image {
    let gpu = gpu();
    let mut renderer = SurfaceRenderer::new(&gpu.device, wgpu::TextureFormat::Rgba8Unorm);
    let data = renderer
        .render_to_rgba(&gpu.device, &gpu.queue, scene, &camera(), [W, H])
        .expect("render");
    let img = Image::new(W, H, data);
    img.save_if_asked(name);
    img
}

fn px(p: Vec3) -> (u32, u32) {
    let q = camera().project(p, SIZE).expect("in front of the camera");
    (q.x.floor() as u32, q.y.floor() as u32)
}

fn dominant(c: [u8; 4]) -> usize {
    (0..3).max_by_key(|&i| c[i]).unwrap_or(0)
}

#[test]
fn lit_quad_appears_where_projected() {
    let front = quad(0.0, 1.0, 1.0, ORANGE);
    let img = render(&scene(vec![front]), "surface_quad");
    // Projected corners bound the quad on screen.
    let corners = [
        [-1.0, 0.0, -1.0],
        [1.0, 0.0, -1.0],
        [1.0, 0.0, 1.0],
        [-1.0, 0.0, 1.0],
    ]
    .map(|c| camera().project(Vec3::from(c), SIZE).expect("visible"));
    let min = corners.iter().fold(Vec2::splat(f32::MAX), |a, &b| a.min(b));
    let max = corners.iter().fold(Vec2::splat(f32::MIN), |a, &b| a.max(b));
    assert!(max.x - min.x > 30.0, "quad spans {min}..{max}");
    let (mut inside, mut outside) = (0, 0);
    for y in 0..H {
        for x in 0..W {
            let c = Vec2::new(x as f32 + 0.5, y as f32 + 0.5);
            let pixel = img.at(x, y);
            if c.cmpgt(min + 1.5).all() && c.cmplt(max - 1.5).all() {
                assert_ne!(
                    pixel, BACKGROUND,
                    "pixel ({x}, {y}) inside the projected quad"
                );
                assert_eq!(
                    dominant(pixel),
                    0,
                    "pixel ({x}, {y}) is orange-ish: {pixel:?}"
                );
                inside += 1;
            } else if c.cmplt(min - 1.5).any() || c.cmpgt(max + 1.5).any() {
                assert_eq!(
                    pixel, BACKGROUND,
                    "pixel ({x}, {y}) outside the projected quad"
                );
                outside += 1;
            }
        }
    }
    assert!(
        inside > 900 && outside > 3000,
        "{inside} inside, {outside} outside"
    );
}

#[test]
fn quad_is_lit_in_its_own_colour() {
    let (cx, cy) = px(Vec3::ZERO);
    let lit = render(&scene(vec![quad(0.0, 1.0, 1.0, ORANGE)]), "surface_lit").at(cx, cy);
    let mut from_behind = scene(vec![quad(0.0, 1.0, 1.0, ORANGE)]);
    from_behind.light_dir_view = [0.0, 0.0, -1.0];
    let ambient = render(&from_behind, "surface_ambient_only").at(cx, cy);
    for i in 0..3 {
        assert!(
            lit[i] > ambient[i],
            "lit {lit:?} brighter than ambient only {ambient:?}"
        );
    }
    assert!(
        ambient.iter().take(3).any(|&c| c > 0),
        "ambient light is not black: {ambient:?}"
    );
    assert!(lit[0] > 120, "lit is not dark: {lit:?}");
    // Facing a light ~35° off the view axis, the quad shows nearly its own colour.
    assert_close(lit, ORANGE, 30, "lit colour");
    assert!(lit[0] > lit[1] && lit[1] > lit[2], "hue kept: {lit:?}");

    let blue = render(&scene(vec![quad(0.0, 1.0, 1.0, BLUE)]), "surface_lit_blue").at(cx, cy);
    assert_close(blue, BLUE, 30, "lit blue");
    assert_eq!(dominant(blue), 2);
}

#[test]
fn depth_test_hides_the_quad_behind() {
    // The back quad is listed last (painter's order would put it on top),
    // is wider (sticks out left and right) and flatter.
    let front = quad(0.0, 1.0, 1.0, ORANGE);
    let back = quad(1.0, 2.0, 0.4, BLUE);
    let img = render(&scene(vec![front, back]), "surface_depth");
    let (cx, cy) = px(Vec3::ZERO);
    assert_eq!(
        dominant(img.at(cx, cy)),
        0,
        "front quad wins where they overlap"
    );
    let (ox, oy) = px(Vec3::new(0.7, 0.0, 0.2));
    assert_eq!(
        dominant(img.at(ox, oy)),
        0,
        "front quad wins off-centre too"
    );
    let (sx, sy) = px(Vec3::new(1.6, 1.0, 0.0));
    assert_eq!(
        dominant(img.at(sx, sy)),
        2,
        "back quad shows where it sticks out"
    );
    let (sx, sy) = px(Vec3::new(-1.6, 1.0, 0.0));
    assert_eq!(
        dominant(img.at(sx, sy)),
        2,
        "back quad shows where it sticks out"
    );
}

#[test]
fn wire_on_surface_shows_and_wire_behind_is_hidden() {
    let mut s = scene(vec![quad(0.0, 1.0, 1.0, ORANGE)]);
    s.lines.push(LineLayer3d {
        positions: Arc::new(vec![
            [-0.8, 0.0, 0.5],
            [0.8, 0.0, 0.5],
            [-0.8, 0.5, -0.5],
            [0.8, 0.5, -0.5],
        ]),
        // The last pair is out of range and skipped.
        segments: Arc::new(vec![[0, 1], [2, 3], [3, 99]]),
        color: GREEN,
        width_px: 3.0,
        revision: 0,
        dirty: None,
        visible: true,
    });
    let img = render(&s, "surface_wire");
    let (x, y) = px(Vec3::new(0.0, 0.0, 0.5));
    assert_close(img.at(x, y), GREEN, 2, "wire lying on the surface");
    let (x, y) = px(Vec3::new(0.0, 0.5, -0.5));
    assert_eq!(
        dominant(img.at(x, y)),
        0,
        "wire behind the surface is hidden"
    );
    let (x, y) = px(Vec3::new(0.0, 0.0, 0.0));
    assert_eq!(dominant(img.at(x, y)), 0, "no wire between the lines");
}

#[test]
fn control_points_are_on_top_and_highlight_grows() {
    let mut s = scene(vec![quad(0.0, 1.0, 1.0, ORANGE)]);
    let behind = Vec3::new(-0.5, 0.5, -0.3);
    s.points.push(PointLayer3d {
        positions: Arc::new(vec![behind.to_array(), [0.5, -0.5, 0.3]]),
        color: GREEN,
        radius_px: 4.0,
        revision: 0,
        visible: true,
        highlighted: None,
    });
    let img = render(&s, "surface_points");
    let (x, y) = px(behind);
    assert_close(
        img.at(x, y),
        GREEN,
        2,
        "control point behind the surface still shows",
    );
    let q = camera().project(behind, SIZE).expect("visible");
    let ring = (q.x + 5.0, q.y);
    assert_eq!(
        dominant(img.at(ring.0 as u32, ring.1 as u32)),
        0,
        "5 px away is outside radius 4"
    );

    s.points[0].highlighted = Some(0);
    let img = render(&s, "surface_points_highlighted");
    let c = img.at(ring.0 as u32, ring.1 as u32);
    assert!(
        c.iter().take(3).all(|&v| v > 180),
        "highlighted marker (radius 6) has a light ring: {c:?}"
    );
    let (x, y) = px(Vec3::new(0.5, -0.5, 0.3));
    assert_close(img.at(x, y), GREEN, 2, "other point");
}

#[test]
fn empty_scene_and_degenerate_input() {
    let img = render(&scene(vec![]), "surface_empty");
    assert!(
        img.data.chunks_exact(4).all(|px| px == BACKGROUND),
        "empty scene is background"
    );

    // Invisible, out-of-range and empty meshes draw nothing.
    let mut hidden = quad(0.0, 1.0, 1.0, ORANGE);
    hidden.visible = false;
    let mut bad = quad(0.0, 1.0, 1.0, ORANGE);
    bad.triangles = Arc::new(vec![0, 1, 7]);
    let empty = MeshLayer {
        positions: Arc::new(vec![]),
        normals: Arc::new(vec![]),
        triangles: Arc::new(vec![]),
        ..quad(0.0, 1.0, 1.0, ORANGE)
    };
    let img = render(&scene(vec![hidden, bad, empty]), "surface_nothing");
    assert!(
        img.data.chunks_exact(4).all(|px| px == BACKGROUND),
        "nothing drawn"
    );

    let gpu = gpu();
    let mut renderer = SurfaceRenderer::new(&gpu.device, wgpu::TextureFormat::Bgra8Unorm);
    let s = scene(vec![quad(0.0, 1.0, 1.0, ORANGE)]);
    assert!(
        renderer
            .prepare(&gpu.device, &gpu.queue, &s, &camera(), [0, 10])
            .is_none()
    );
    assert!(matches!(
        renderer.render_to_rgba(&gpu.device, &gpu.queue, &s, &camera(), [10, 0]),
        Err(RenderError::InvalidSize { .. })
    ));
    // A degenerate camera and light still render without NaN trouble.
    let weird = OrbitCamera {
        target: Vec3::NAN,
        distance: 0.0,
        yaw: f32::NAN,
        pitch: 100.0,
        fov_y: -1.0,
    };
    let mut s = s;
    s.light_dir_view = [0.0, 0.0, 0.0];
    renderer
        .render_to_rgba(&gpu.device, &gpu.queue, &s, &weird, [16, 16])
        .expect("degenerate camera renders");
}

#[test]
fn missing_normals_fall_back_to_facets() {
    let mut m = quad(0.0, 1.0, 1.0, ORANGE);
    m.normals = Arc::new(vec![]);
    let img = render(&scene(vec![m]), "surface_facet_normals");
    let (cx, cy) = px(Vec3::ZERO);
    let reference = render(&scene(vec![quad(0.0, 1.0, 1.0, ORANGE)]), "surface_lit").at(cx, cy);
    assert_close(
        img.at(cx, cy),
        reference,
        2,
        "facet normal of a flat quad = its vertex normal",
    );
}

#[test]
fn dirty_vertex_range_moves_only_those_vertices() {
    let gpu = gpu();
    let mut renderer = SurfaceRenderer::new(&gpu.device, wgpu::TextureFormat::Rgba8Unorm);
    let mut m = quad(0.0, 1.0, 1.0, ORANGE);
    let mut render = |m: &MeshLayer| {
        let data = renderer
            .render_to_rgba(
                &gpu.device,
                &gpu.queue,
                &scene(vec![m.clone()]),
                &camera(),
                [W, H],
            )
            .expect("render");
        Image::new(W, H, data)
    };
    let _ = render(&m);
    // Shrink the top edge (vertices 2 and 3) down to z = 0.
    let mut p = (*m.positions).clone();
    p[2][2] = 0.0;
    p[3][2] = 0.0;
    m.positions = Arc::new(p);
    m.revision = 1;
    m.dirty = Some(std::iter::once(2..4).collect());
    let img = render(&m);
    img.save_if_asked("surface_dirty");
    let (x, y) = px(Vec3::new(0.0, 0.0, 0.6));
    assert_eq!(img.at(x, y), BACKGROUND, "top half gone");
    let (x, y) = px(Vec3::new(0.0, 0.0, -0.6));
    assert_eq!(dominant(img.at(x, y)), 0, "bottom half kept");
}

#[test]
fn composite_into_a_pass_matches_the_read_back() {
    let gpu = gpu();
    let mut s = scene(vec![quad(0.0, 1.0, 1.0, ORANGE), quad(1.0, 2.0, 0.4, BLUE)]);
    s.background = [30, 40, 50, 255];
    let mut reference = SurfaceRenderer::new(&gpu.device, wgpu::TextureFormat::Rgba8Unorm);
    let expected = Image::new(
        W,
        H,
        reference
            .render_to_rgba(&gpu.device, &gpu.queue, &s, &camera(), [W, H])
            .expect("render"),
    );
    for format in [
        wgpu::TextureFormat::Rgba8Unorm,
        wgpu::TextureFormat::Rgba8UnormSrgb,
    ] {
        let mut renderer = SurfaceRenderer::new(&gpu.device, format);
        let commands = renderer.prepare(&gpu.device, &gpu.queue, &s, &camera(), [W, H]);
        assert!(commands.is_some());
        // Composite into the right half of a wider pass, as egui's viewport would.
        let img = draw_into_texture(
            format,
            [W + 40, H],
            wgpu::Color::RED,
            commands.into_iter().collect(),
            |pass| {
                pass.set_viewport(40.0, 0.0, W as f32, H as f32, 0.0, 1.0);
                pass.set_scissor_rect(40, 0, W, H);
                renderer.paint(pass);
            },
        );
        img.save_if_asked(&format!("surface_composite_{format:?}"));
        assert_close(
            img.at(5, 5),
            [255, 0, 0, 255],
            0,
            "outside the viewport is untouched",
        );
        for (x, y) in [(2, 2), (48, 48), (10, 47), (85, 47), (60, 30)] {
            assert_close(
                img.at(x + 40, y),
                expected.at(x, y),
                2,
                &format!("{format:?} pixel ({x}, {y})"),
            );
        }
    }
    // After a zero-size prepare, paint draws nothing.
    let mut renderer = SurfaceRenderer::new(&gpu.device, wgpu::TextureFormat::Rgba8Unorm);
    assert!(
        renderer
            .prepare(&gpu.device, &gpu.queue, &s, &camera(), [0, 0])
            .is_none()
    );
    let img = draw_into_texture(
        wgpu::TextureFormat::Rgba8Unorm,
        [8, 8],
        wgpu::Color::GREEN,
        vec![],
        |pass| renderer.paint(pass),
    );
    assert!(img.data.chunks_exact(4).all(|px| px == [0, 255, 0, 255]));
}

#[test]
fn mesh_edges_are_multisampled() {
    let gpu = gpu();
    let renderer = SurfaceRenderer::new(&gpu.device, wgpu::TextureFormat::Rgba8Unorm);
    assert_eq!(
        renderer.sample_count(),
        4,
        "4x MSAA is guaranteed for the offscreen formats"
    );
    let mut tri = quad(0.0, 1.0, 1.0, [255, 255, 255, 255]);
    tri.triangles = Arc::new(vec![0, 1, 2]);
    let img = render(&scene(vec![tri]), "surface_msaa");
    let (cx, cy) = px(Vec3::new(0.5, 0.0, -0.5));
    let inside = img.at(cx, cy)[0];
    let partial = img
        .data
        .chunks_exact(4)
        .filter(|px| px[0] > BACKGROUND[0] + 20 && u16::from(px[0]) + 20 < u16::from(inside))
        .count();
    assert!(partial >= 20, "diagonal edge has blended pixels: {partial}");
}

/// A wavy height field with its wireframe and a coarse control net: mainly
/// for looking at (`WLSUB_RENDER_PNG_DIR=/tmp/x cargo test -p wlsub-render`).
#[test]
fn wavy_surface_with_wireframe_and_control_net() {
    let n = 40;
    let f = |x: f32, y: f32| 0.35 * (2.0 * x).sin() * (1.5 * y).cos();
    let mut positions = Vec::new();
    let mut normals = Vec::new();
    for j in 0..=n {
        for i in 0..=n {
            let x = -1.5 + 3.0 * i as f32 / n as f32;
            let y = -1.5 + 3.0 * j as f32 / n as f32;
            positions.push([x, y, f(x, y)]);
            let dx = 0.7 * (2.0 * x).cos() * (1.5 * y).cos();
            let dy = -0.525 * (2.0 * x).sin() * (1.5 * y).sin();
            normals.push(Vec3::new(-dx, -dy, 1.0).normalize().to_array());
        }
    }
    let idx = |i: u32, j: u32| j * (n + 1) + i;
    let mut triangles = Vec::new();
    for j in 0..n {
        for i in 0..n {
            triangles.extend([
                idx(i, j),
                idx(i + 1, j),
                idx(i + 1, j + 1),
                idx(i, j),
                idx(i + 1, j + 1),
                idx(i, j + 1),
            ]);
        }
    }
    let segments: Vec<[u32; 2]> = (0..=n)
        .step_by(4)
        .flat_map(|k| {
            (0..n).flat_map(move |t| [[idx(t, k), idx(t + 1, k)], [idx(k, t), idx(k, t + 1)]])
        })
        .collect();
    let net: Vec<[f32; 3]> = (0..=4)
        .flat_map(|j| {
            (0..=4).map(move |i| {
                let x = -1.5 + 0.75 * i as f32;
                let y = -1.5 + 0.75 * j as f32;
                [x, y, f(x, y) + 0.25]
            })
        })
        .collect();
    let net_segments: Vec<[u32; 2]> = (0..5u32)
        .flat_map(|j| {
            (0..4u32).flat_map(move |i| [[j * 5 + i, j * 5 + i + 1], [i * 5 + j, (i + 1) * 5 + j]])
        })
        .collect();
    let net = Arc::new(net);
    let s = SurfaceScene {
        meshes: vec![MeshLayer {
            positions: Arc::new(positions.clone()),
            normals: Arc::new(normals),
            triangles: Arc::new(triangles),
            color: [90, 150, 210, 255],
            revision: 0,
            dirty: None,
            visible: true,
        }],
        lines: vec![
            LineLayer3d {
                positions: Arc::new(positions),
                segments: Arc::new(segments),
                color: [20, 30, 40, 255],
                width_px: 1.2,
                revision: 0,
                dirty: None,
                visible: true,
            },
            LineLayer3d {
                positions: net.clone(),
                segments: Arc::new(net_segments),
                color: [240, 170, 40, 255],
                width_px: 2.0,
                revision: 0,
                dirty: None,
                visible: true,
            },
        ],
        points: vec![PointLayer3d {
            positions: net,
            color: [240, 170, 40, 255],
            radius_px: 4.0,
            revision: 0,
            visible: true,
            highlighted: Some(12),
        }],
        background: [28, 30, 36, 255],
        light_dir_view: [0.3, 0.5, 1.0],
    };
    let mut cam = OrbitCamera::default();
    cam.fit_with_aspect(
        Vec3::new(-1.5, -1.5, -0.4),
        Vec3::new(1.5, 1.5, 0.6),
        4.0 / 3.0,
    );
    let gpu = gpu();
    let mut renderer = SurfaceRenderer::new(&gpu.device, wgpu::TextureFormat::Bgra8Unorm);
    let data = renderer
        .render_to_rgba(&gpu.device, &gpu.queue, &s, &cam, [480, 360])
        .expect("render");
    let img = Image::new(480, 360, data);
    img.save_if_asked("surface_wavy");
    assert_ne!(img.at(240, 180), [28, 30, 36, 255], "surface in the middle");
    assert_eq!(img.at(1, 1), [28, 30, 36, 255], "background in the corner");
}

/// Several dirty ranges, of mesh vertices and of line segments: the vertices and segments in
/// them move, the others stay as uploaded even though their data changed (so what is drawn is
/// the partial upload, not a full one).
#[test]
fn dirty_ranges_rewrite_only_the_vertices_and_segments_in_them() {
    let gpu = gpu();
    let mut renderer = SurfaceRenderer::new(&gpu.device, wgpu::TextureFormat::Rgba8Unorm);
    // Three quads side by side (x in −0.9…−0.3, −0.3…0.3, 0.3…0.9), z in −0.3…0.3.
    let quads = |z: f32| -> Vec<[f32; 3]> {
        (0..3)
            .flat_map(|k| {
                let x = -0.9 + 0.6 * k as f32;
                [
                    [x, 0.0, -z],
                    [x + 0.6, 0.0, -z],
                    [x + 0.6, 0.0, z],
                    [x, 0.0, z],
                ]
            })
            .collect()
    };
    let mut mesh = MeshLayer {
        positions: Arc::new(quads(0.3)),
        normals: Arc::new(vec![[0.0, -1.0, 0.0]; 12]),
        triangles: Arc::new(
            (0..3)
                .flat_map(|k| [0, 1, 2, 0, 2, 3].map(|i| 4 * k + i))
                .collect(),
        ),
        color: ORANGE,
        revision: 0,
        dirty: None,
        visible: true,
    };
    // Three horizontal wires in front of the quads, at z = 0.45 (above them).
    let wire = |z: f32| -> Vec<[f32; 3]> {
        (0..3)
            .flat_map(|k| {
                let x = -0.9 + 0.6 * k as f32;
                [[x + 0.05, -0.1, z], [x + 0.55, -0.1, z]]
            })
            .collect()
    };
    let mut lines = LineLayer3d {
        positions: Arc::new(wire(0.45)),
        segments: Arc::new(vec![[0, 1], [2, 3], [4, 5]]),
        color: GREEN,
        width_px: 3.0,
        revision: 0,
        dirty: None,
        visible: true,
    };
    let mut draw = |mesh: &MeshLayer, lines: &LineLayer3d| {
        let mut s = scene(vec![mesh.clone()]);
        s.lines.push(lines.clone());
        let data = renderer
            .render_to_rgba(&gpu.device, &gpu.queue, &s, &camera(), [W, H])
            .expect("render");
        Image::new(W, H, data)
    };
    let _ = draw(&mesh, &lines);
    // Everything grows to z = ±0.8 and the wires drop to z = −0.6, but only quads 0 and 2
    // and wires 0 and 2 are said to have changed.
    mesh.positions = Arc::new(quads(0.8));
    mesh.revision = 1;
    mesh.dirty = Some(vec![0..4, 8..12]);
    lines.positions = Arc::new(wire(-0.6));
    lines.revision = 1;
    lines.dirty = Some(vec![0..1, 2..3]);
    let img = draw(&mesh, &lines);
    img.save_if_asked("surface_dirty_ranges");
    for (k, moved) in [(0, true), (1, false), (2, true)] {
        let x = -0.6 + 0.6 * k as f32;
        // The quad reaches z = 0.7 only if its vertices were rewritten.
        let (sx, sy) = px(Vec3::new(x, 0.0, 0.7));
        let top = img.at(sx, sy);
        // The wire is at its new height only if its segment was rewritten.
        let (ox, oy) = px(Vec3::new(x, -0.1, 0.45));
        let (nx, ny) = px(Vec3::new(x, -0.1, -0.6));
        if moved {
            assert_eq!(dominant(top), 0, "quad {k} grew: {top:?}");
            assert_close(img.at(nx, ny), GREEN, 2, "wire {k} moved");
            assert_ne!(img.at(ox, oy), GREEN, "wire {k} left its old place");
        } else {
            assert_eq!(top, BACKGROUND, "quad {k} kept its old height");
            assert_close(img.at(ox, oy), GREEN, 2, "wire {k} kept its old place");
        }
    }
    // A full upload (no ranges) draws the new data everywhere.
    mesh.revision = 2;
    mesh.dirty = None;
    lines.revision = 2;
    lines.dirty = None;
    let img = draw(&mesh, &lines);
    let (sx, sy) = px(Vec3::new(0.0, 0.0, 0.7));
    assert_eq!(dominant(img.at(sx, sy)), 0, "quad 1 grew");
    let (nx, ny) = px(Vec3::new(0.0, -0.1, -0.6));
    assert_close(img.at(nx, ny), GREEN, 2, "wire 1 moved");
}

/// A frame that would draw what the last image shows keeps that image; any change the image
/// shows (camera, size, colour, revision, visibility, a highlight, the background, a layer
/// more) draws a new one, and every image read back is the one a fresh renderer draws.
#[test]
fn a_still_scene_is_drawn_once() {
    let gpu = gpu();
    let mut renderer = SurfaceRenderer::new(&gpu.device, wgpu::TextureFormat::Rgba8Unorm);
    let mut s = scene(vec![quad(0.0, 1.0, 1.0, ORANGE)]);
    s.points.push(PointLayer3d {
        positions: Arc::new(vec![[0.5, -0.5, 0.3]]),
        color: GREEN,
        radius_px: 4.0,
        revision: 0,
        visible: true,
        highlighted: None,
    });
    let mut drawn = 0;
    let mut frame = |renderer: &mut SurfaceRenderer,
                     s: &SurfaceScene,
                     cam: &OrbitCamera,
                     size: [u32; 2],
                     new_image: bool,
                     what: &str| {
        let kept = renderer
            .render_to_rgba(&gpu.device, &gpu.queue, s, cam, size)
            .expect("render");
        drawn += u64::from(new_image);
        assert_eq!(renderer.images_drawn(), drawn, "{what}");
        let mut fresh = SurfaceRenderer::new(&gpu.device, wgpu::TextureFormat::Rgba8Unorm);
        let want = fresh
            .render_to_rgba(&gpu.device, &gpu.queue, s, cam, size)
            .expect("fresh render");
        assert!(
            kept == want,
            "{what}: the image differs from a fresh render"
        );
    };
    let cam = camera();
    frame(&mut renderer, &s, &cam, [W, H], true, "first frame");
    frame(&mut renderer, &s, &cam, [W, H], false, "same frame");
    frame(&mut renderer, &s, &cam, [W, H], false, "same frame again");
    let turned = OrbitCamera {
        yaw: cam.yaw + 0.3,
        ..cam
    };
    frame(&mut renderer, &s, &turned, [W, H], true, "camera turned");
    frame(&mut renderer, &s, &cam, [W, H], true, "camera back");
    frame(&mut renderer, &s, &cam, [W + 8, H], true, "wider view");
    frame(&mut renderer, &s, &cam, [W, H], true, "size back");
    s.meshes[0].color = BLUE;
    frame(&mut renderer, &s, &cam, [W, H], true, "mesh colour");
    s.meshes[0].positions = Arc::new(vec![
        [-1.0, 0.0, -1.0],
        [1.0, 0.0, -1.0],
        [1.0, 0.0, 0.5],
        [-1.0, 0.0, 1.0],
    ]);
    s.meshes[0].revision += 1;
    frame(
        &mut renderer,
        &s,
        &cam,
        [W, H],
        true,
        "mesh moved (new revision)",
    );
    frame(&mut renderer, &s, &cam, [W, H], false, "mesh still");
    s.meshes[0].visible = false;
    frame(&mut renderer, &s, &cam, [W, H], true, "mesh hidden");
    s.meshes[0].visible = true;
    frame(&mut renderer, &s, &cam, [W, H], true, "mesh shown");
    s.points[0].highlighted = Some(0);
    frame(&mut renderer, &s, &cam, [W, H], true, "point highlighted");
    s.points[0].radius_px = 6.0;
    frame(&mut renderer, &s, &cam, [W, H], true, "bigger point");
    s.background = [60, 10, 10, 255];
    frame(&mut renderer, &s, &cam, [W, H], true, "background");
    s.meshes.push(quad(1.0, 1.5, 1.5, GREEN));
    frame(&mut renderer, &s, &cam, [W, H], true, "a mesh more");
    frame(&mut renderer, &s, &cam, [W, H], false, "still again");
}
