//! Built-in example projects, embedded from `assets/presets/*.json` so the program finds them
//! from any directory.
//!
//! A preset file is `{ "description": …, "document": <project>, "sample_curve": i?, "net": …? }`.
//! With `sample_curve`, that curve's points are generated from the document's noise settings (a
//! fixed seed gives the same data everywhere), so the file holds the recipe rather than the
//! numbers; `net` does the same for the control net of the surface workspace (a
//! [`crate::document::NetRecipe`]), and `mesh` for a control mesh (a
//! [`crate::document::MeshRecipe`], built in code). A surface preset may leave out the curves
//! and schemes.

use thiserror::Error;

use crate::files::{PresetFile, Project};

const PRESETS: &[(&str, &str)] = &[
    (
        "default",
        include_str!("../../../assets/presets/default.json"),
    ),
    (
        "fig1-noise-free",
        include_str!("../../../assets/presets/fig1-noise-free.json"),
    ),
    (
        "fig2a-noisy",
        include_str!("../../../assets/presets/fig2a-noisy.json"),
    ),
    (
        "fig2b-outliers",
        include_str!("../../../assets/presets/fig2b-outliers.json"),
    ),
    (
        "fig3-nonstationary",
        include_str!("../../../assets/presets/fig3-nonstationary.json"),
    ),
    (
        "conics",
        include_str!("../../../assets/presets/conics.json"),
    ),
    (
        "fig5-surface",
        include_str!("../../../assets/presets/fig5-surface.json"),
    ),
    (
        "fig6-surface",
        include_str!("../../../assets/presets/fig6-surface.json"),
    ),
    ("torus", include_str!("../../../assets/presets/torus.json")),
    (
        "height-field",
        include_str!("../../../assets/presets/height-field.json"),
    ),
    (
        "noisy-height-field",
        include_str!("../../../assets/presets/noisy-height-field.json"),
    ),
    ("cube", include_str!("../../../assets/presets/cube.json")),
    (
        "tetrahedron",
        include_str!("../../../assets/presets/tetrahedron.json"),
    ),
    (
        "pentagonal-prism",
        include_str!("../../../assets/presets/pentagonal-prism.json"),
    ),
    (
        "open-box",
        include_str!("../../../assets/presets/open-box.json"),
    ),
    (
        "noisy-sphere",
        include_str!("../../../assets/presets/noisy-sphere.json"),
    ),
];

/// Names the presets had before they were named after the paper's figures (Figure 2 (a) and
/// (b), Figure 3), still read so that scripts using them keep working.
const FORMER_NAMES: &[(&str, &str)] = &[
    ("fig2-noisy", "fig2a-noisy"),
    ("fig3-outliers", "fig2b-outliers"),
    ("fig4-nonstationary", "fig3-nonstationary"),
];

/// Why a preset could not be loaded.
#[derive(Debug, Error, PartialEq)]
pub enum PresetError {
    /// No preset has this name.
    #[error("there is no preset '{name}'{hint} (the presets are: {known})")]
    Unknown {
        /// The name asked for.
        name: String,
        /// ", did you mean '…'?" naming the presets close to it (at most three), else empty.
        hint: String,
        /// The names there are, comma-separated.
        known: String,
    },
    /// The embedded file is broken (a bug in the build).
    #[error("preset '{name}' is broken: {message}")]
    Broken {
        /// The preset.
        name: String,
        /// What is wrong.
        message: String,
    },
}

/// The names of the built-in presets, in menu order.
pub fn preset_names() -> Vec<&'static str> {
    PRESETS.iter().map(|(n, _)| *n).collect()
}

/// The preset `name` names, by its own name: `name` itself, or the name a former one has now.
pub fn preset_name(name: &str) -> Option<&'static str> {
    preset(name).map(|(n, _)| *n)
}

/// The preset `name` names (its own name or a former one): its name and its file.
fn preset(name: &str) -> Option<&'static (&'static str, &'static str)> {
    let own = FORMER_NAMES
        .iter()
        .find(|(former, _)| *former == name)
        .map_or(name, |(_, now)| *now);
    PRESETS.iter().find(|(n, _)| *n == own)
}

/// The presets `name` may have meant (by their own names, at most three): those whose name,
/// or former name, starts with it, else those at the fewest edits (an insertion, deletion,
/// change or swap of neighbours; two at most) from one.
fn suggestions(name: &str) -> Vec<&'static str> {
    let name = name.trim().to_lowercase();
    if name.is_empty() {
        return Vec::new();
    }
    // Every name a preset answers to, with the preset's own.
    let names: Vec<(&str, &'static str)> = PRESETS
        .iter()
        .map(|(n, _)| (*n, *n))
        .chain(FORMER_NAMES.iter().copied())
        .collect();
    let add = |found: &mut Vec<&'static str>, n: &'static str| {
        if !found.contains(&n) {
            found.push(n);
        }
    };
    let mut found: Vec<&'static str> = Vec::new();
    for (said, own) in &names {
        if said.starts_with(&name) {
            add(&mut found, own);
        }
    }
    if found.is_empty() {
        let distances: Vec<usize> = names.iter().map(|(n, _)| edit_distance(&name, n)).collect();
        if let Some(&least) = distances.iter().min().filter(|&&d| d <= 2) {
            for ((_, own), d) in names.iter().zip(&distances) {
                if *d == least {
                    add(&mut found, own);
                }
            }
        }
    }
    if found.len() > 3 { Vec::new() } else { found }
}

/// ", did you mean 'a'?" or ", did you mean 'a' or 'b'?" for [`suggestions`], else empty.
fn did_you_mean(name: &str) -> String {
    let quoted: Vec<String> = suggestions(name).iter().map(|n| format!("'{n}'")).collect();
    match quoted.split_last() {
        None => String::new(),
        Some((last, [])) => format!(", did you mean {last}?"),
        Some((last, rest)) => format!(", did you mean {} or {last}?", rest.join(", ")),
    }
}

/// The optimal string alignment distance of `a` and `b` (Levenshtein's, with a swap of two
/// neighbouring characters as one edit), by characters.
fn edit_distance(a: &str, b: &str) -> usize {
    let (a, b): (Vec<char>, Vec<char>) = (a.chars().collect(), b.chars().collect());
    // Rows i − 2, i − 1 and i of the distance table.
    let mut before: Vec<usize> = Vec::new();
    let mut last: Vec<usize> = (0..=b.len()).collect();
    for i in 1..=a.len() {
        let mut row = vec![i; b.len() + 1];
        for j in 1..=b.len() {
            let change = usize::from(a[i - 1] != b[j - 1]);
            row[j] = (last[j] + 1).min(row[j - 1] + 1).min(last[j - 1] + change);
            if i > 1 && j > 1 && a[i - 1] == b[j - 2] && a[i - 2] == b[j - 1] {
                row[j] = row[j].min(before[j - 2] + 1);
            }
        }
        before = std::mem::replace(&mut last, row);
    }
    last[b.len()]
}

fn parse(name: &str) -> Result<PresetFile, PresetError> {
    let text = preset(name)
        .map(|(_, t)| *t)
        .ok_or_else(|| PresetError::Unknown {
            name: name.to_owned(),
            hint: did_you_mean(name),
            known: preset_names().join(", "),
        })?;
    PresetFile::from_json(text).map_err(|message| PresetError::Broken {
        name: name.to_owned(),
        message,
    })
}

/// The one-line description of a preset.
pub fn preset_description(name: &str) -> Option<String> {
    parse(name).ok().map(|p| p.description)
}

/// The project of preset `name`: its document and the workspace it opens in.
pub fn load_preset(name: &str) -> Result<Project, PresetError> {
    parse(name)?
        .into_project()
        .map_err(|message| PresetError::Broken {
            name: name.to_owned(),
            message,
        })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_preset_loads_and_refines() {
        for name in preset_names() {
            let doc = load_preset(name).unwrap_or_else(|e| panic!("{e}")).document;
            assert!(preset_description(name).is_some());
            let mut cache = crate::curves::cache::RefineCache::new();
            cache.update(&doc, false);
            for si in 0..doc.schemes.len() {
                let r = cache.refined(0, si).expect("refined");
                assert!(r.error.is_none(), "{name} scheme {si}: {:?}", r.error);
            }
            let mut surfaces = crate::surfaces::cache::SurfaceCache::default();
            surfaces.update(&doc, false);
            for si in 0..doc.surfaces.schemes.len() {
                let r = surfaces.result(si).expect("surface");
                assert!(r.error.is_none(), "{name} surface {si}: {:?}", r.error);
                assert!(r.has_mesh());
            }
            // Their names say their settings, so that they follow a change of them.
            for s in &doc.surfaces.schemes {
                assert_eq!(
                    s.name,
                    crate::document::surface_auto_name(&s.params),
                    "{name}"
                );
            }
        }
        for name in [
            "fig5-surface",
            "fig6-surface",
            "torus",
            "height-field",
            "noisy-height-field",
        ] {
            let project = load_preset(name).unwrap_or_else(|e| panic!("{e}"));
            assert_eq!(
                project.view.workspace,
                crate::document::Workspace::Surfaces,
                "{name}"
            );
        }
        let noisy = load_preset("noisy-height-field").expect("noisy").document;
        let clean = crate::document::height_field(13, 13, 0.05, 5);
        let outliers = noisy
            .surfaces
            .net
            .points
            .iter()
            .zip(&clean.points)
            .filter(|(a, b)| (a[2] - b[2]).abs() > 0.5)
            .count();
        assert_eq!(outliers, 4);
        assert_eq!(
            load_preset("default").ok().map(|p| p.document),
            Some(crate::document::Document::example())
        );
        assert!(matches!(
            load_preset("nope"),
            Err(PresetError::Unknown { .. })
        ));
    }

    #[test]
    fn presets_follow_the_papers_figures_and_keep_their_former_names() {
        // The paper's Figure 2 (a) and (b) and Figure 3, and the names they had.
        for (former, name, figure) in [
            ("fig2-noisy", "fig2a-noisy", "Figure 2(a)"),
            ("fig3-outliers", "fig2b-outliers", "Figure 2(b)"),
            ("fig4-nonstationary", "fig3-nonstationary", "Figure 3"),
        ] {
            assert!(preset_names().contains(&name));
            assert!(!preset_names().contains(&former));
            assert_eq!(load_preset(former), load_preset(name));
            let description = preset_description(name).expect(name);
            assert!(description.contains(figure), "{name}: {description}");
        }
    }

    proptest::proptest! {
        /// Any name, of any characters and length, opens its preset or is refused with a
        /// message naming it (the guess is made by characters, never by bytes: no panic).
        #[test]
        fn any_name_opens_a_preset_or_is_refused_naming_it(name in ".{0,40}") {
            match load_preset(&name) {
                Ok(_) => proptest::prop_assert!(preset_name(&name).is_some()),
                Err(e) => {
                    let text = e.to_string();
                    let start = format!("there is no preset '{name}'");
                    proptest::prop_assert!(text.starts_with(&start), "{}", text);
                }
            }
        }
    }

    #[test]
    fn a_mistyped_preset_name_is_told_the_one_it_is_near() {
        let message = |name: &str| match load_preset(name) {
            Err(e) => e.to_string(),
            Ok(_) => panic!("{name} loaded"),
        };
        for (typed, meant) in [
            ("fig1", "fig1-noise-free"),
            ("tours", "torus"),
            ("Torus", "torus"),
            ("cub", "cube"),
            ("tetrahedon", "tetrahedron"),
            ("open_box", "open-box"),
            ("noisy-spehre", "noisy-sphere"),
        ] {
            let m = message(typed);
            assert!(
                m.starts_with(&format!(
                    "there is no preset '{typed}', did you mean '{meant}'? (the presets are: default,"
                )),
                "{m}"
            );
        }
        // Former names are near too, and several as near are all named.
        for (typed, meant) in [
            ("fig3-outlier", "'fig2b-outliers'"),
            ("fig2", "'fig2a-noisy' or 'fig2b-outliers'"),
            ("noisy", "'noisy-height-field' or 'noisy-sphere'"),
            ("fig7-surface", "'fig5-surface' or 'fig6-surface'"),
        ] {
            let m = message(typed);
            assert!(
                m.starts_with(&format!(
                    "there is no preset '{typed}', did you mean {meant}? ("
                )),
                "{m}"
            );
        }
        // Nothing near, or too many: no guess.
        for typed in ["fig", "zzzzzz", ""] {
            let m = message(typed);
            assert!(
                m.starts_with(&format!("there is no preset '{typed}' (the presets are:")),
                "{m}"
            );
        }
    }

    #[test]
    fn mesh_presets_refine_their_cages_and_robust_fits_land_nearer_the_sphere() {
        for (name, vertices, faces) in [
            ("cube", 8, 6),
            ("tetrahedron", 4, 4),
            ("pentagonal-prism", 10, 7),
            ("open-box", 8, 5),
            ("noisy-sphere", 218, 216),
        ] {
            let project = load_preset(name).unwrap_or_else(|e| panic!("{e}"));
            assert_eq!(project.view.workspace, crate::document::Workspace::Surfaces);
            let cage = project.document.surfaces.mesh.clone().expect(name);
            assert_eq!((cage.vertices.len(), cage.faces.len()), (vertices, faces));
            let mut cache = crate::surfaces::cache::SurfaceCache::default();
            cache.update(&project.document, false);
            for si in 0..project.document.surfaces.schemes.len() {
                let r = cache.result(si).expect("result");
                let m = r.mesh_surface().expect("a refined mesh");
                // After the first level, one vertex per face corner: Σ n_f.
                let corners: usize = cage.faces.iter().map(Vec::len).sum();
                assert_eq!(m.refinement().levels()[1].vertices().len(), corners);
                assert_eq!(
                    r.gpu_positions().len(),
                    m.refinement().finest().vertices().len()
                );
            }
        }
        // The noisy sphere: the distance of the refined vertices from the unit sphere.
        let doc = load_preset("noisy-sphere").expect("sphere").document;
        let mut cache = crate::surfaces::cache::SurfaceCache::default();
        cache.update(&doc, false);
        let rms = |s: usize| {
            let p = cache
                .result(s)
                .and_then(|r| r.positions())
                .expect("positions");
            let sum: f64 = p
                .iter()
                .map(|q| ((q[0] * q[0] + q[1] * q[1] + q[2] * q[2]).sqrt() - 1.0).powi(2))
                .sum();
            (sum / p.len() as f64).sqrt()
        };
        let (plain, robust) = (rms(0), rms(1));
        assert!(robust < 0.8 * plain, "robust {robust}, plain {plain}");
    }

    #[test]
    fn the_trig_basis_stays_on_the_circle_and_the_cosine_scheme_shrinks() {
        let doc = load_preset("conics").expect("conics").document;
        let mut cache = crate::curves::cache::RefineCache::new();
        cache.update(&doc, false);
        let shrink = cache.error_of(0, 0).expect("error").max;
        let trig = cache.error_of(0, 1).expect("error").max;
        assert!(shrink > 0.01, "{shrink}");
        assert!(trig < 1e-3, "{trig}");
    }
}
