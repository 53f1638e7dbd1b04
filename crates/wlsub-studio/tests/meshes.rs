//! Control meshes in the surface workspace as a user meets them: an OBJ cage imported through
//! the in-app dialog and refined, a cage vertex dragged (the refinement follows bit for bit and
//! undo takes it back), the refined mesh exported as OBJ facing outward, the mesh presets, and
//! a malformed OBJ that changes nothing.

mod common;

use egui::accesskit::Role;
use egui::{Key, Modifiers, Pos2, Vec2};
use egui_kittest::Harness;
use egui_kittest::kittest::{NodeT, Queryable};
use wlsub_core::RefineOptions;
use wlsub_core::mesh::obj::vertex_normals;
use wlsub_core::mesh::{MeshRefinement, MeshScheme, PolyMesh};
use wlsub_studio::document::{Document, SavedOrbit, Workspace};
use wlsub_studio::files::{self, ExportTarget};
use wlsub_studio::{StudioApp, StudioOptions};

use common::{
    click_at, click_button, drag, harness, harness_with, settle, temp_dir, type_and_enter,
    type_file_name,
};

/// A square pyramid: a quad base and four triangles (5 vertices, 16 face corners).
const PYRAMID: &str = "\
v -1 -1 0
v 1 -1 0
v 1 1 0
v -1 1 0
v 0 0 1.5
f 1 4 3 2
f 1 2 5
f 2 3 5
f 3 4 5
f 4 1 5
";

fn bits(v: &[[f64; 3]]) -> Vec<[u64; 3]> {
    v.iter().map(|p| p.map(f64::to_bits)).collect()
}

/// The document's cage refined by scheme `scheme` from scratch with the core.
fn fresh_refinement(doc: &Document, scheme: usize) -> MeshRefinement {
    let cage = doc.surfaces.mesh.as_ref().expect("a control mesh");
    let s = &doc.surfaces.schemes[scheme];
    let mesh = PolyMesh::new(cage.vertices.clone(), &cage.faces).expect("mesh");
    let core = MeshScheme::new(s.params.clone()).expect("scheme");
    let opts = RefineOptions::default()
        .with_levels(s.levels)
        .with_start_level(s.start_level);
    MeshRefinement::new(&core, &mesh, &opts).expect("refine")
}

/// Opens File › Import mesh (OBJ)… and picks `path` in the in-app dialog; whether the dialog
/// closed (a file that cannot be imported keeps it open, with the reason).
fn import_through_the_dialog(h: &mut Harness<'_, StudioApp>, path: &std::path::Path) -> bool {
    h.get_by_label("File").click();
    h.run();
    h.get_by_role_and_label(Role::Button, "Import mesh (OBJ)…")
        .click();
    h.run();
    assert!(h.state().file_dialog_open(), "the import opened no dialog");
    type_file_name(h, &path.display().to_string());
    click_button(h, "Open");
    !h.state().file_dialog_open()
}

#[test]
fn an_obj_cage_imported_through_the_dialog_is_refined_and_a_bad_one_changes_nothing() {
    let dir = temp_dir("mesh-import");
    // Imported from the curve workspace: the editor shows the mesh in the surface workspace.
    let mut h = harness();
    assert_eq!(h.state().workspace(), Workspace::Curves);
    let obj = dir.join("pyramid.obj");
    std::fs::write(&obj, PYRAMID).expect("write");
    assert!(import_through_the_dialog(&mut h, &obj));
    assert_eq!(h.state().workspace(), Workspace::Surfaces);
    let doc = h.state().document().clone();
    let cage = doc.surfaces.mesh.clone().expect("the mesh is the control");
    assert_eq!((cage.vertices.len(), cage.faces.len()), (5, 5));
    assert_eq!(cage.vertices[4], [0.0, 0.0, 1.5]);
    let (msg, error) = h.state().status().expect("status");
    assert!(!error && msg.contains("5 vertices"), "{msg}");
    for scheme in 0..doc.surfaces.schemes.len() {
        let r = h.state().surface_cache().result(scheme).expect("result");
        assert!(r.error.is_none(), "{:?}", r.error);
        let m = r.mesh_surface().expect("a refined mesh");
        let levels = m.refinement().levels();
        assert_eq!(levels.len() as u32, doc.surfaces.schemes[scheme].levels + 1);
        // One vertex per face corner at each level: 4 + 4·3 = 16 after the first.
        assert_eq!(levels[1].vertices().len(), 16);
        for k in 1..levels.len() {
            assert_eq!(levels[k].vertices().len(), levels[k - 1].corner_count());
            // A closed mesh keeps its Euler characteristic (a sphere: 2).
            assert_eq!(levels[k].euler_characteristic(), 2);
        }
        assert_eq!(
            r.gpu_positions().len(),
            levels[levels.len() - 1].vertices().len()
        );
    }
    // Undo brings the net back.
    h.key_press_modifiers(Modifiers::COMMAND, Key::Z);
    h.run();
    assert!(h.state().document().surfaces.mesh.is_none());
    h.key_press_modifiers(Modifiers::COMMAND, Key::Y);
    h.run();
    let doc = h.state().document().clone();
    assert!(doc.surfaces.mesh.is_some(), "redo");

    // Malformed: a face with an index past the vertices, an edge shared by three faces,
    // text that is no OBJ at all, an empty file, a coordinate past the limit.
    for (name, text, says) in [
        ("range.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 9\n", ""),
        (
            "fin.obj",
            "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 -1 0\nv 0 0 1\nf 1 2 3\nf 2 1 4\nf 1 2 5\n",
            "",
        ),
        ("text.obj", "hello\n", "no faces"),
        ("empty.obj", "", "the file is empty"),
        // Past the editor's coordinate limit, named by the file's count and line.
        (
            "huge.obj",
            "# a square\nv 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 1e300\nf 1 2 3 4\n",
            "vertex 4 (line 5) of the mesh",
        ),
    ] {
        let bad = dir.join(name);
        std::fs::write(&bad, text).expect("write");
        assert!(
            !import_through_the_dialog(&mut h, &bad),
            "{name}: the dialog closed"
        );
        assert_eq!(h.state().document(), &doc, "{name} changed the document");
        let (msg, error) = h.state().status().expect("status");
        assert!(error, "{name}: {msg}");
        assert!(msg.starts_with("Could not import"), "{name}: {msg}");
        assert!(msg.contains(says), "{name}: {msg}");
        assert_eq!(msg.lines().count(), 1, "{msg:?}");
        // The reason is in the dialog too; Cancel leaves it.
        assert_eq!(h.query_all_by_label(msg).count(), 2, "{name}");
        click_button(&mut h, "Cancel");
        assert!(!h.state().file_dialog_open());
    }
    let _ = std::fs::remove_dir_all(&dir);
}

/// The first control vertex that the shaded surface does not hide in view 0.
fn visible_vertex(h: &Harness<'_, StudioApp>) -> (usize, Pos2) {
    let hidden = h.state().hidden_net_vertices(0).to_vec();
    let rect = h.state().view3d_rect(0).expect("view");
    let n = h.state().document().surfaces.control_points().len();
    assert_eq!(hidden.len(), n);
    (0..n)
        .filter(|&i| !hidden[i])
        .find_map(|i| {
            let p = h.state().net_vertex_to_screen(0, i)?;
            rect.shrink(40.0).contains(p).then_some((i, p))
        })
        .expect("a visible vertex")
}

#[test]
fn dragging_a_cage_vertex_refines_locally_as_a_fresh_refinement_and_exports_outward() {
    let dir = temp_dir("mesh-drag");
    // The cube seen along a diagonal: its far corner is behind the refined surface.
    let mut project = wlsub_studio::load_preset("cube").expect("preset");
    project.view.camera_3d = Some(SavedOrbit {
        target: [0.0; 3],
        distance: 9.0,
        yaw: std::f32::consts::FRAC_PI_4,
        pitch: 0.615_48,
    });
    let saved = dir.join("cube.json");
    files::save_project(&saved, &project).expect("save");
    let mut h = harness_with(StudioOptions {
        project: Some(saved),
        ..StudioOptions::default()
    });
    h.run();
    assert_eq!(h.state().workspace(), Workspace::Surfaces);
    let before = h.state().document().clone();
    let (index, from) = visible_vertex(&h);
    let hidden = h.state().hidden_net_vertices(0).to_vec();
    assert_eq!(
        hidden.iter().filter(|&&x| x).count(),
        1,
        "one corner hidden: {hidden:?}"
    );
    let locals = h.state().surface_cache().local_updates();
    let to = from + Vec2::new(25.0, -30.0);
    drag(&mut h, from, to);
    let doc = h.state().document().clone();
    let cage = doc.surfaces.mesh.as_ref().expect("mesh");
    let old = before.surfaces.mesh.as_ref().expect("mesh");
    assert_ne!(
        cage.vertices[index], old.vertices[index],
        "the vertex did not move"
    );
    let moved = (0..cage.vertices.len())
        .filter(|&i| cage.vertices[i] != old.vertices[i])
        .count();
    assert_eq!(moved, 1, "only the dragged vertex moved");
    // Dragged in the view plane: it stays under the pointer.
    let back = h.state().net_vertex_to_screen(0, index).expect("on screen");
    assert!(
        (back - to).length() < 1.5,
        "vertex at {back:?}, pointer at {to:?}"
    );
    let cache = h.state().surface_cache();
    assert!(
        cache.local_updates() >= locals + 2,
        "the drag went through the local path"
    );
    for scheme in 0..doc.surfaces.schemes.len() {
        let r = cache.result(scheme).expect("result");
        let m = r.mesh_surface().expect("mesh");
        let fresh = fresh_refinement(&doc, scheme);
        for (a, b) in m.refinement().levels().iter().zip(fresh.levels()) {
            assert_eq!(bits(a.vertices()), bits(b.vertices()));
        }
        let normals = vertex_normals(fresh.finest());
        assert_eq!(bits(r.normals().expect("normals")), bits(&normals));
        let f32s: Vec<[f32; 3]> = fresh
            .finest()
            .vertices()
            .iter()
            .map(|p| p.map(|x| x as f32))
            .collect();
        assert_eq!(r.gpu_positions(), f32s.as_slice());
    }

    // Export: the studio writes what the shared export (and so `wlsub export`) writes.
    for scheme in 0..doc.surfaces.schemes.len() {
        let studio = dir.join(format!("studio-{scheme}.obj"));
        let shared = dir.join(format!("shared-{scheme}.obj"));
        assert!(h.state_mut().export_surface(&studio, scheme));
        let target = ExportTarget::Surface {
            scheme,
            flip_normals: false,
        };
        files::export_document(&doc, &target, &shared).expect("export");
        assert!(
            std::fs::read(&studio).expect("studio") == std::fs::read(&shared).expect("shared"),
            "scheme {scheme}: the files differ"
        );
        check_outward_obj(&studio, &fresh_refinement(&doc, scheme));
    }

    // The drag is one undo step.
    h.key_press_modifiers(Modifiers::COMMAND, Key::Z);
    h.run();
    assert_eq!(h.state().document(), &before);
    let r = h.state().surface_cache().result(0).expect("result");
    let fresh = fresh_refinement(&before, 0);
    assert_eq!(
        bits(r.positions().expect("positions")),
        bits(fresh.finest().vertices())
    );
    let _ = std::fs::remove_dir_all(&dir);
}

/// The exported OBJ: one vertex per face corner of the level before the finest, unit normals,
/// positive signed volume (⅙ Σ a·(b × c) over the faces as wound), every face's winding
/// normal agreeing with its vertices' normals.
fn check_outward_obj(path: &std::path::Path, refinement: &MeshRefinement) {
    let text = std::fs::read_to_string(path).expect("read");
    let mut v: Vec<[f64; 3]> = Vec::new();
    let mut n: Vec<[f64; 3]> = Vec::new();
    let mut faces: Vec<Vec<usize>> = Vec::new();
    for line in text.lines() {
        let mut it = line.split_whitespace();
        let nums = |it: std::str::SplitWhitespace<'_>| -> [f64; 3] {
            let x: Vec<f64> = it.map(|t| t.parse().expect("number")).collect();
            [x[0], x[1], x[2]]
        };
        match it.next() {
            Some("v") => v.push(nums(it)),
            Some("vn") => n.push(nums(it)),
            Some("f") => faces.push(
                it.map(|c| {
                    c.split('/')
                        .next()
                        .expect("index")
                        .parse::<usize>()
                        .expect("index")
                        - 1
                })
                .collect(),
            ),
            _ => {}
        }
    }
    let levels = refinement.levels();
    let previous = &levels[levels.len() - 2];
    assert_eq!(
        v.len(),
        previous.corner_count(),
        "Σ n_f of the level before"
    );
    assert_eq!(n.len(), v.len());
    assert_eq!(faces.len(), refinement.finest().face_count());
    let dot = |a: [f64; 3], b: [f64; 3]| a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
    let cross = |a: [f64; 3], b: [f64; 3]| {
        [
            a[1] * b[2] - a[2] * b[1],
            a[2] * b[0] - a[0] * b[2],
            a[0] * b[1] - a[1] * b[0],
        ]
    };
    let sub = |a: [f64; 3], b: [f64; 3]| [a[0] - b[0], a[1] - b[1], a[2] - b[2]];
    assert!(n.iter().all(|x| (dot(*x, *x).sqrt() - 1.0).abs() < 1e-6));
    let mut volume = 0.0;
    let mut against = 0usize;
    for f in &faces {
        let mut area = [0.0; 3];
        for k in 1..f.len() - 1 {
            let (a, b, c) = (v[f[0]], v[f[k]], v[f[k + 1]]);
            volume += dot(a, cross(b, c)) / 6.0;
            let t = cross(sub(b, a), sub(c, a));
            area = [area[0] + t[0], area[1] + t[1], area[2] + t[2]];
        }
        if f.iter().any(|&i| dot(area, n[i]) <= 0.0) {
            against += 1;
        }
    }
    assert!(volume > 0.0, "signed volume {volume}");
    assert_eq!(against, 0, "faces wound against their vertices' normals");
}

#[test]
fn every_mesh_preset_loads_in_the_surface_workspace_and_refines() {
    for (name, corners) in [
        ("cube", 24),
        ("tetrahedron", 12),
        ("pentagonal-prism", 30),
        ("open-box", 20),
        ("noisy-sphere", 864),
    ] {
        let h = harness_with(StudioOptions {
            preset: Some(name.to_owned()),
            ..StudioOptions::default()
        });
        assert_eq!(h.state().workspace(), Workspace::Surfaces, "{name}");
        let doc = h.state().document();
        assert!(doc.surfaces.mesh.is_some(), "{name}");
        for scheme in 0..doc.surfaces.schemes.len() {
            let r = h.state().surface_cache().result(scheme).expect("result");
            assert!(r.error.is_none(), "{name}: {:?}", r.error);
            let m = r.mesh_surface().expect("mesh");
            assert_eq!(
                m.refinement().levels()[1].vertices().len(),
                corners,
                "{name}"
            );
            let fresh = fresh_refinement(doc, scheme);
            assert_eq!(
                bits(m.refinement().finest().vertices()),
                bits(fresh.finest().vertices()),
                "{name}"
            );
        }
        // The scheme names are in the captions of the views.
        let first = doc.surfaces.schemes[0].name.clone();
        assert!(
            h.query_all_by_label_contains(&first).next().is_some(),
            "{name}: {first}"
        );
    }
}

/// A clicked cage vertex shows its coordinates in the panel; a typed z puts it exactly there
/// (one undo step, refined through the local path, equal to a fresh refinement); text that is
/// not a number is refused beside the fields; a click beside the cage deselects.
/// A mesh imported into an untitled project started from another file: the clicked vertex
/// (whose number names another vertex of the new mesh) is forgotten, and Save and Export
/// propose the new mesh's name.
#[test]
fn an_imported_mesh_forgets_the_clicked_vertex_and_names_the_project() {
    let dir = temp_dir("mesh-reimport");
    let first = dir.join("house.obj");
    std::fs::write(&first, PYRAMID).expect("write");
    let second = dir.join("cube-cage.obj");
    std::fs::copy(
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../assets/meshes/cube.obj"),
        &second,
    )
    .expect("copy");
    let mut h = harness_with(StudioOptions {
        project: Some(first),
        ..StudioOptions::default()
    });
    h.run();
    let (index, at) = visible_vertex(&h);
    click_at(&mut h, at);
    let label = format!("vertex {}", index + 1);
    assert!(h.query_by_label(&label).is_some());
    assert!(import_through_the_dialog(&mut h, &second));
    h.run();
    assert!(
        h.query_by_label(&label).is_none(),
        "{label} is still selected"
    );
    assert!(
        h.query_by_label_contains("click a vertex in a view")
            .is_some()
    );
    assert_eq!(
        common::proposed_name(&mut h, Modifiers::COMMAND | Modifiers::SHIFT, Key::S),
        "cube-cage.json"
    );
    let export = common::proposed_name(&mut h, Modifiers::COMMAND, Key::E);
    assert!(export.starts_with("cube-cage-"), "{export}");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_clicked_cage_vertex_takes_typed_coordinates() {
    let mut h = harness_with(StudioOptions {
        preset: Some("cube".to_owned()),
        ..StudioOptions::default()
    });
    h.run();
    let (index, at) = visible_vertex(&h);
    click_at(&mut h, at);
    assert!(
        h.query_by_label_contains(&format!("vertex {}", index + 1))
            .is_some(),
        "the panel names the clicked vertex as the OBJ file counts it"
    );
    let before = h.state().document().surfaces.control_points()[index];
    let shown = h
        .get_by_role_and_label(Role::TextInput, "z")
        .value()
        .unwrap_or_default();
    assert_eq!(shown.parse::<f64>(), Ok(before[2]));
    let locals = h.state().surface_cache().local_updates();
    type_and_enter(&mut h, "z", "0.3125");
    let doc = h.state().document().clone();
    assert_eq!(
        doc.surfaces.control_points()[index],
        [before[0], before[1], 0.3125]
    );
    let cache = h.state().surface_cache();
    assert!(
        cache.local_updates() > locals,
        "refined through the local path"
    );
    for scheme in 0..doc.surfaces.schemes.len() {
        let m = cache
            .result(scheme)
            .and_then(|r| r.mesh_surface())
            .expect("mesh");
        assert_eq!(
            bits(m.refinement().finest().vertices()),
            bits(fresh_refinement(&doc, scheme).finest().vertices())
        );
    }
    type_and_enter(&mut h, "x", "two");
    assert_eq!(
        h.state().document().surfaces.control_points()[index],
        [before[0], before[1], 0.3125]
    );
    assert!(
        h.query_by_label_contains("x: 'two' is not a number")
            .is_some()
    );
    // Past f64's range: out of range, not "not a number".
    type_and_enter(&mut h, "x", "1e400");
    assert!(
        h.query_by_label_contains("x: '1e400': coordinates must be finite numbers within")
            .is_some()
    );
    h.state_mut().undo();
    h.run();
    assert_eq!(
        h.state().document().surfaces.control_points()[index],
        before
    );
    // A click on the background: no vertex; the fields stay in their place, disabled.
    let rect = h.state().view3d_rect(0).expect("view");
    click_at(
        &mut h,
        rect.left_top() + Vec2::new(12.0, rect.height() - 60.0),
    );
    let z = h.get_by_role_and_label(Role::TextInput, "z");
    assert!(z.accesskit_node().is_disabled());
}

/// A coordinate typed for a cage vertex and left by clicking "use the net instead" goes to
/// that cage vertex, before the net replaces the cage: the net's vertex of the same number is
/// untouched.
#[test]
fn a_typed_coordinate_left_for_another_control_stays_with_its_vertex() {
    let mut h = harness_with(StudioOptions {
        preset: Some("cube".to_owned()),
        ..StudioOptions::default()
    });
    h.run();
    let net_before = h.state().document().surfaces.net.points.clone();
    let (index, at) = visible_vertex(&h);
    click_at(&mut h, at);
    h.get_by_role_and_label(Role::TextInput, "x").focus();
    h.run();
    h.key_press_modifiers(Modifiers::COMMAND, Key::A);
    h.get_by_role_and_label(Role::TextInput, "x")
        .type_text("0.75");
    h.run();
    h.get_by_label_contains("net instead").click();
    h.run();
    h.run();
    let doc = h.state().document().clone();
    assert!(doc.surfaces.mesh.is_none(), "the net is the control");
    assert_eq!(doc.surfaces.net.points, net_before, "the net is untouched");
    // Undoing the switch brings the cage back with the typed x on its vertex.
    h.state_mut().undo();
    h.run();
    let cage = h
        .state()
        .document()
        .surfaces
        .mesh
        .clone()
        .expect("the cage");
    assert_eq!(cage.vertices[index][0], 0.75);
}

/// A cage far from the origin (a georeferenced scan at x = y = 10⁶) moves by the drag's own
/// amount, as the same cage about the origin does: the move is not rounded to the grid `f32`
/// has there (1/16), where the points are drawn.
#[test]
fn a_dragged_vertex_far_from_the_origin_keeps_its_digits() {
    let dir = temp_dir("mesh-far");
    let moved_by = |offset: f64| {
        let mut project = wlsub_studio::load_preset("cube").expect("preset");
        if let Some(mesh) = &mut project.document.surfaces.mesh {
            for v in &mut mesh.vertices {
                v[0] += offset;
                v[1] += offset;
            }
        }
        project.view.camera_3d = Some(SavedOrbit {
            target: [offset as f32, offset as f32, 0.0],
            distance: 9.0,
            yaw: 0.5,
            pitch: 0.4,
        });
        let saved = dir.join(format!("cube-{offset}.json"));
        files::save_project(&saved, &project).expect("save");
        let mut h = harness_with(StudioOptions {
            project: Some(saved),
            ..StudioOptions::default()
        });
        h.run();
        let (index, from) = visible_vertex(&h);
        let before = h.state().document().surfaces.control_points()[index];
        drag(&mut h, from, from + Vec2::new(23.0, -17.0));
        let after = h.state().document().surfaces.control_points()[index];
        (index, [0, 1, 2].map(|d| after[d] - before[d]))
    };
    let (i0, near) = moved_by(0.0);
    let (i1, far) = moved_by(1e6);
    assert_eq!(i0, i1);
    let size = near.iter().map(|d| d * d).sum::<f64>().sqrt();
    assert!(size > 0.1, "{near:?}");
    for d in 0..3 {
        assert!(
            (far[d] - near[d]).abs() < 0.01 * size,
            "{far:?} against {near:?}"
        );
    }
    // Not a multiple of 1/16, as a move made of `f32` points at 10⁶ is.
    assert!(far.iter().any(|d| (d * 16.0).fract() != 0.0), "{far:?}");
    let _ = std::fs::remove_dir_all(&dir);
}

/// A cage far from the origin (a scan in map coordinates, at 10⁸) is drawn as the same cage
/// about the origin: the views draw offsets from the cage, so the refined surface keeps its
/// shape (in `f32` at 10⁸ the points are 8 apart and the unit cube drew nothing), its control
/// vertices land where they do for the cage at the origin, and the picture is the same.
#[test]
fn a_cage_far_from_the_origin_is_drawn_as_it_is_about_the_origin() {
    let dir = temp_dir("mesh-far-drawn");
    let drawn = |offset: f64| {
        let mut project = wlsub_studio::load_preset("cube").expect("preset");
        if let Some(mesh) = &mut project.document.surfaces.mesh {
            for v in &mut mesh.vertices {
                v[0] += offset;
                v[1] -= offset;
            }
        }
        project.view.camera_3d = None;
        let saved = dir.join(format!("cube-{offset}.json"));
        files::save_project(&saved, &project).expect("save");
        let mut h = Harness::builder()
            .with_size(Vec2::new(1100.0, 700.0))
            .with_theme(egui::Theme::Light)
            .with_max_steps(40)
            .wgpu()
            .build_eframe(move |cc| {
                StudioApp::with_config(
                    cc,
                    StudioOptions {
                        project: Some(saved.clone()),
                        ..StudioOptions::default()
                    },
                    common::config(),
                )
                .expect("app")
            });
        h.get_by_label("Fit to view").click();
        settle(&mut h);
        let n = h.state().document().surfaces.control_points().len();
        let shown: Vec<Pos2> = (0..n)
            .map(|i| h.state().net_vertex_to_screen(0, i).expect("on screen"))
            .collect();
        let surface = h
            .state()
            .surface_cache()
            .result(0)
            .expect("refined")
            .gpu_positions()
            .to_vec();
        let origin = h.state().surface_cache().origin();
        let rect = h.state().view3d_rect(0).expect("view");
        let image = h.render().expect("render");
        let ppp = h.ctx.pixels_per_point();
        let pixels: Vec<[u8; 4]> = ((rect.min.y * ppp) as u32..(rect.max.y * ppp) as u32)
            .flat_map(|y| {
                ((rect.min.x * ppp) as u32..(rect.max.x * ppp) as u32).map(move |x| (x, y))
            })
            .map(|(x, y)| image.get_pixel(x, y).0)
            .collect();
        (shown, surface, origin, pixels)
    };
    let (near, near_surface, near_origin, near_pixels) = drawn(0.0);
    let (far, far_surface, far_origin, far_pixels) = drawn(1e8);
    // The preset about the origin is drawn as it always was.
    assert_eq!(near_origin, [0.0; 3]);
    assert_eq!(far_origin, [1e8, -1e8, 0.0]);
    for (a, b) in near.iter().zip(&far) {
        assert!(a.distance(*b) < 0.5, "{a:?} against {b:?}");
    }
    assert_eq!(near_surface.len(), far_surface.len());
    for (a, b) in near_surface.iter().zip(&far_surface) {
        for d in 0..3 {
            assert!((a[d] - b[d]).abs() < 1e-5, "{a:?} against {b:?}");
        }
    }
    // The same picture, pixel for pixel but for rounding at the edges.
    assert_eq!(near_pixels.len(), far_pixels.len());
    let differ = near_pixels
        .iter()
        .zip(&far_pixels)
        .filter(|(a, b)| (0..3).any(|k| a[k].abs_diff(b[k]) > 24))
        .count();
    let background = near_pixels.iter().filter(|p| **p == near_pixels[0]).count();
    assert!(
        background < near_pixels.len() * 9 / 10,
        "the cube covers little of the view: {background} of {}",
        near_pixels.len()
    );
    assert!(
        differ < near_pixels.len() / 200,
        "{differ} of {} pixels differ",
        near_pixels.len()
    );
    let _ = std::fs::remove_dir_all(&dir);
}

/// A cage a micrometre across (or a picometre) is framed as a metre-sized one is: Fit to
/// view brings it to fill the view, where the camera could come no closer than 1e-4.
#[test]
fn a_tiny_cage_is_framed() {
    let dir = temp_dir("mesh-tiny");
    for scale in [1.0, 1e-6, 1e-12] {
        let mut project = wlsub_studio::load_preset("cube").expect("preset");
        if let Some(mesh) = &mut project.document.surfaces.mesh {
            for v in &mut mesh.vertices {
                *v = v.map(|c| c * scale);
            }
        }
        project.view.camera_3d = None;
        let saved = dir.join(format!("cube-{scale}.json"));
        files::save_project(&saved, &project).expect("save");
        let mut h = harness_with(StudioOptions {
            project: Some(saved),
            ..StudioOptions::default()
        });
        h.get_by_label("Fit to view").click();
        h.run();
        let n = h.state().document().surfaces.control_points().len();
        let shown: Vec<Pos2> = (0..n)
            .filter_map(|i| h.state().net_vertex_to_screen(0, i))
            .collect();
        assert_eq!(shown.len(), n, "scale {scale}");
        let spread = shown
            .iter()
            .flat_map(|a| shown.iter().map(move |b| (*a - *b).length()))
            .fold(0.0f32, f32::max);
        assert!(spread > 150.0, "scale {scale}: the cage spans {spread} px");
    }
    let _ = std::fs::remove_dir_all(&dir);
}

/// The panel says how large the refined mesh is: the cube's 8 vertices, 12 edges and 6 faces
/// after 3 dual splits, each of which makes a vertex of every face corner (2E on a closed
/// mesh), a face of every face, edge and vertex, and 4 edges of every new vertex's 4 halves.
#[test]
fn the_panel_counts_the_refined_mesh() {
    let h = harness_with(StudioOptions {
        preset: Some("cube".to_owned()),
        ..StudioOptions::default()
    });
    let levels = h.state().document().surfaces.schemes[0].levels;
    assert_eq!(levels, 3);
    let (mut v, mut e, mut f) = (8usize, 12usize, 6usize);
    for _ in 0..levels {
        (v, e, f) = (2 * e, 4 * e, f + e + v);
    }
    let want = format!("refined mesh: {v} vertices, {f} faces");
    assert!(
        h.query_all_by_label_contains(&want).next().is_some(),
        "no label {want:?}"
    );
}

#[test]
fn the_panel_picks_a_robust_fit_for_a_mesh_and_offers_none_for_a_net() {
    let mut h = harness_with(StudioOptions {
        preset: Some("cube".to_owned()),
        ..StudioOptions::default()
    });
    assert!(h.query_by_label("surface robust levels").is_none());
    h.get_by_role_and_label(Role::ComboBox, "robust").click();
    h.run();
    h.get_by_label("bisquare").click();
    h.run();
    let doc = h.state().document().clone();
    let s = &doc.surfaces.schemes[0];
    assert_eq!(s.params.curve.robust, wlsub_core::Robust::Bisquare);
    assert_eq!(
        s.name,
        "robust (bisquare) LS surface (uniform, 2×2, total degree 1)"
    );
    assert!(h.query_by_label("surface robust levels").is_some());
    let r = h.state().surface_cache().result(0).expect("result");
    assert!(r.error.is_none(), "{:?}", r.error);
    let m = r.mesh_surface().expect("mesh");
    assert_eq!(
        bits(m.refinement().finest().vertices()),
        bits(fresh_refinement(&doc, 0).finest().vertices())
    );
    // One undo step takes it back.
    h.key_press_modifiers(Modifiers::COMMAND, Key::Z);
    h.run();
    assert_eq!(
        h.state().document().surfaces.schemes[0].params.curve.robust,
        wlsub_core::Robust::None
    );

    // Back to the net from a mesh with a robust scheme: the net has no robust fits, so the
    // scheme fits without (its automatic name follows), in one undo step.
    h.get_by_role_and_label(Role::ComboBox, "robust").click();
    h.run();
    h.get_by_label("bisquare").click();
    h.run();
    h.get_by_label_contains("net instead").click();
    h.run();
    h.run();
    let doc = h.state().document().clone();
    assert!(doc.surfaces.mesh.is_none(), "the net is not back");
    let s = &doc.surfaces.schemes[0];
    assert_eq!(s.params.curve.robust, wlsub_core::Robust::None);
    assert_eq!(s.name, "LS surface (uniform, 2×2, total degree 1)");
    h.key_press_modifiers(Modifiers::COMMAND, Key::Z);
    h.run();
    let doc = h.state().document();
    assert!(doc.surfaces.mesh.is_some());
    assert_eq!(
        doc.surfaces.schemes[0].params.curve.robust,
        wlsub_core::Robust::Bisquare
    );

    // A grid net has no robust fits, so the panel offers none.
    let h = harness_with(StudioOptions {
        preset: Some("height-field".to_owned()),
        ..StudioOptions::default()
    });
    assert!(h.query_all_by_label("robust").next().is_none());
}

/// Sets the selected surface scheme's ν and degree in the panel.
fn set_nu_and_degree(h: &mut Harness<'_, StudioApp>, nu: usize, degree: usize) {
    h.get_by_role_and_label(Role::SpinButton, "surface ν")
        .set_value_accesskit(nu as f64);
    h.run();
    h.get_by_role_and_label(Role::SpinButton, "surface degree p")
        .set_value_accesskit(degree as f64);
    h.run();
}

#[test]
fn the_panel_warns_where_a_mesh_fit_had_to_use_a_lower_degree_or_the_whole_cage() {
    let mut h = harness_with(StudioOptions {
        preset: Some("open-box".to_owned()),
        ..StudioOptions::default()
    });
    let warned = |h: &Harness<'_, StudioApp>| {
        h.query_all_by_label_contains("fitted with a lower degree")
            .next()
            .is_some()
    };
    let whole = |h: &Harness<'_, StudioApp>| {
        h.query_all_by_label_contains("5 face neighbourhoods reach all of its 8 vertices")
            .next()
            .is_some()
    };
    assert!(!warned(&h));
    assert!(!whole(&h));
    // The first scheme's even window to ν = 2 (4×4) and a quadric: the box's rim has too few
    // points around it for six coefficients, and a face with the faces around it is the
    // whole box.
    set_nu_and_degree(&mut h, 2, 2);
    let s = &h.state().document().surfaces.schemes[0].params.curve;
    assert_eq!((s.nu, s.basis.degree()), (2, Some(2)));
    assert!(warned(&h));
    assert!(whole(&h));
}

#[test]
fn fit_to_view_frames_a_refined_surface_that_reaches_past_its_cage() {
    // Wide, low views, where the height of the view frames the cage's bounding sphere with the
    // least room to spare.
    let mut h = Harness::builder()
        .with_size(Vec2::new(1800.0, 560.0))
        .with_max_steps(40)
        .build_eframe(|cc| {
            let options = StudioOptions {
                preset: Some("pentagonal-prism".to_owned()),
                ..StudioOptions::default()
            };
            StudioApp::with_config(cc, options, common::config()).expect("app")
        });
    h.run();
    // Quadrics over the 4×4 window of each face swell the prism to 1.56 times the radius of
    // its cage.
    set_nu_and_degree(&mut h, 2, 2);
    h.get_by_label("Fit to view").click();
    h.run();
    let doc = h.state().document().clone();
    let cage = doc.surfaces.mesh.as_ref().expect("cage");
    assert_eq!(cage.vertices.len(), 10);
    let r = h.state().surface_cache().result(0).expect("result");
    assert!(r.error.is_none(), "{:?}", r.error);
    let fine = r
        .mesh_surface()
        .expect("mesh")
        .refinement()
        .finest()
        .clone();
    let rect = h.state().view3d_rect(0).expect("view");
    let outside = |p: &[f64; 3]| {
        h.state()
            .world3_to_screen(0, *p)
            .is_none_or(|s| !rect.contains(s))
    };
    assert!(!cage.vertices.iter().any(outside));
    let out = fine.vertices().iter().filter(|p| outside(p)).count();
    assert_eq!(
        out,
        0,
        "{out} of {} vertices outside the view",
        fine.vertices().len()
    );
}

#[test]
fn the_panel_warns_of_folded_faces_as_the_command_line_does() {
    let mut h = harness_with(StudioOptions {
        preset: Some("cube".to_owned()),
        ..StudioOptions::default()
    });
    let folded = |h: &Harness<'_, StudioApp>| {
        h.query_all_by_label_contains("faces are folded over")
            .map(|n| n.value().unwrap_or_default())
            .collect::<Vec<_>>()
    };
    let set_levels = |h: &mut Harness<'_, StudioApp>, levels: u32| {
        h.get_by_role_and_label(Role::SpinButton, "surface levels")
            .set_value_accesskit(f64::from(levels));
        h.run();
    };
    // The plain plane fit of `wlsub refine cage.obj` (the odd window) folds the cube's 12 edge
    // quads at level 1 (tests/mesh.rs checks the same count on the command line) and unfolds
    // them by level 3.
    assert_eq!(folded(&h), Vec::<String>::new());
    h.get_by_label("odd").click();
    h.run();
    set_levels(&mut h, 1);
    let s = &h.state().document().surfaces.schemes[0];
    assert_eq!(s.levels, 1);
    assert_eq!(s.params, wlsub_core::SurfaceParams::default());
    let w = folded(&h);
    assert_eq!(w.len(), 1, "{w:?}");
    assert!(w[0].contains("12 of the 26 faces are folded over"), "{w:?}");
    set_levels(&mut h, 3);
    assert_eq!(folded(&h), Vec::<String>::new());
}

/// "About this preset" describes what the preset loaded: once the control mesh is replaced by
/// a net (or another mesh), it goes, and the panel no longer tells of outliers that are not
/// there.
#[test]
fn the_preset_description_goes_when_the_control_is_replaced() {
    let mut h = harness_with(StudioOptions {
        preset: Some("noisy-sphere".to_owned()),
        ..StudioOptions::default()
    });
    h.run();
    assert!(h.query_by_label("About this preset").is_some());
    h.get_by_label_contains("net instead").click();
    h.run();
    assert!(h.state().document().surfaces.mesh.is_none());
    assert!(h.query_by_label("About this preset").is_none());
}

/// A scheme whose refinement is over the editor's budget shows the control mesh alone (the
/// surface of the settings before is not drawn under the refusal), and exporting it is
/// refused before a file name is asked for.
#[test]
fn a_refusal_over_the_budget_shows_the_cage_alone_and_export_says_so_first() {
    // A quad sphere of 600 faces: 6 levels make 2 457 600 vertices, past the 2 000 000.
    let dir = temp_dir("over-budget");
    std::fs::create_dir_all(&dir).expect("dir");
    let path = dir.join("sphere.obj");
    let sphere = wlsub_core::mesh::shapes::quad_sphere(10).expect("sphere");
    let file = std::fs::File::create(&path).expect("create");
    wlsub_core::mesh::obj::write_mesh_obj(file, "sphere", &sphere).expect("write");
    let mut h = harness_with(StudioOptions {
        preset: Some("cube".to_owned()),
        ..StudioOptions::default()
    });
    h.run();
    assert!(import_through_the_dialog(&mut h, &path));
    h.run();
    let drawn = |h: &Harness<'_, StudioApp>| {
        let (scene, _) = wlsub_studio::surfaces::view::build_scene(
            h.state().document(),
            h.state().surface_cache(),
            Some(0),
            [0, 0, 0, 255],
            true,
        );
        (
            scene
                .meshes
                .iter()
                .any(|m| m.visible && !m.triangles.is_empty()),
            scene.lines.len(),
        )
    };
    assert!(drawn(&h).0, "the surface is drawn");
    let mut value = h.state().document().surfaces.schemes[0].clone();
    value.levels = 6;
    assert!(
        h.state_mut()
            .apply(wlsub_studio::Command::SetSurfaceScheme { scheme: 0, value })
    );
    h.run();
    let refused = h
        .state()
        .surface_cache()
        .result(0)
        .and_then(|r| r.error.clone());
    assert!(
        refused.as_deref().is_some_and(|e| e.contains("points")),
        "{refused:?}"
    );
    let (surface, lines) = drawn(&h);
    assert!(!surface, "the surface of 3 levels is still drawn");
    assert!(lines >= 1, "the cage is drawn");
    let ctx = h.ctx.clone();
    h.state_mut()
        .menu_action(&ctx, wlsub_studio::menu::MenuAction::ExportSurface(0));
    h.run();
    assert!(!h.state().file_dialog_open(), "a file name was asked for");
    let (msg, error) = h.state().status().expect("status");
    assert!(error && msg.starts_with("Could not export:"), "{msg}");
    let _ = std::fs::remove_dir_all(&dir);
}
