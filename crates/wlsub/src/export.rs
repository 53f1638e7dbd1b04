//! `wlsub export`: what the studio's Export writes, from a saved project or a preset.

use std::path::PathBuf;

use anyhow::{Result, bail};

/// The arguments of `wlsub export`.
#[derive(clap::Args, Debug)]
pub struct ExportArgs {
    /// The project file (as saved by the editor, or a preset file).
    #[arg(required_unless_present = "preset", conflicts_with = "preset")]
    pub project: Option<PathBuf>,
    /// Export a built-in preset instead (see `wlsub presets`).
    #[arg(long)]
    pub preset: Option<String>,
    /// The scheme: its exact name or its 0-based index, `#N` for index N only (default: the
    /// first).
    #[arg(long, value_name = "NAME|INDEX|#INDEX", allow_hyphen_values = true)]
    pub scheme: Option<String>,
    /// The curve to export, 0-based (default: the first); exports the curves whichever
    /// workspace the project was saved in.
    #[arg(long, allow_negative_numbers = true, value_parser = crate::options::count::<usize>, value_name = "N", conflicts_with = "surface")]
    pub curve: Option<usize>,
    /// Export the surface, whichever workspace the project was saved in.
    #[arg(long)]
    pub surface: bool,
    /// Turn the exported surface over (it faces outward, or up for open sheets, by default).
    #[arg(long)]
    pub flip_normals: bool,
    /// The output: .obj, .csv or .svg for curves, .obj for surfaces; a folder gets the default
    /// name (project-scheme.ext).
    #[arg(short, long)]
    pub output: PathBuf,
    /// Refuse a mesh export that would hold more memory than this: bytes, or with a K, M, G or
    /// T suffix (e.g. 4G) [default: 3/4 of the available memory].
    #[arg(long, value_name = "BYTES", allow_hyphen_values = true)]
    pub max_memory: Option<String>,
}

/// Which of `names` the `--scheme` argument means: `#N` is index `N`; anything else is an exact
/// name, or else a 0-based index. A name several schemes have, or a number that names one
/// scheme and indexes another, is refused with the `#N` of each.
pub fn resolve_scheme(names: &[&str], arg: Option<&str>, kind: &str) -> Result<usize> {
    let list = || {
        names
            .iter()
            .enumerate()
            .map(|(i, n)| format!("#{i} = {n}"))
            .collect::<Vec<_>>()
            .join(", ")
    };
    let Some(arg) = arg else {
        if names.is_empty() {
            bail!("the project has no {kind} schemes");
        }
        return Ok(0);
    };
    let has = || {
        if names.is_empty() {
            "none".to_owned()
        } else {
            format!("{} {kind} schemes: {}", names.len(), list())
        }
    };
    if let Some(index) = arg.strip_prefix('#') {
        return match index.parse::<usize>() {
            Ok(i) if i < names.len() => Ok(i),
            _ => bail!(
                "no {kind} scheme '{}' (the project has {})",
                one_line(arg),
                has()
            ),
        };
    }
    let by_name: Vec<usize> = (0..names.len()).filter(|&i| names[i] == arg).collect();
    let by_index = arg.parse::<usize>().ok().filter(|&i| i < names.len());
    let mut meant: Vec<usize> = by_name.iter().copied().chain(by_index).collect();
    meant.sort_unstable();
    meant.dedup();
    match meant.as_slice() {
        [i] => Ok(*i),
        [] => bail!(
            "no {kind} scheme '{}' (the project has {})",
            one_line(arg),
            has()
        ),
        several => {
            let choices: Vec<String> = several.iter().map(|i| format!("'#{i}'")).collect();
            let (last, rest) = choices.split_last().unwrap_or((&choices[0], &[]));
            bail!(
                "--scheme '{}' could mean scheme {}: give {} or {last} ({})",
                one_line(arg),
                several
                    .iter()
                    .map(usize::to_string)
                    .collect::<Vec<_>>()
                    .join(" or "),
                rest.join(", "),
                list()
            )
        }
    }
}

/// `s` on one line: control characters escaped, cut only past what any message of ours holds
/// (so a long pasted name cannot flood the terminal, and a parse error keeps its line number).
fn one_line(s: &str) -> String {
    wlsub_core::error::sanitize(s, 600)
}

/// `wlsub export`.
#[cfg(feature = "studio")]
pub fn run(args: &ExportArgs) -> Result<()> {
    use wlsub_studio::document::Workspace;
    use wlsub_studio::files::{self, CurveFormat, ExportTarget};

    let (project, project_name) = match (&args.project, &args.preset) {
        (Some(path), _) => (
            files::open_project(path).map_err(|e| anyhow::anyhow!(one_line(&e.to_string())))?,
            path.file_stem().map_or_else(
                || "project".to_owned(),
                |s| s.to_string_lossy().into_owned(),
            ),
        ),
        (None, Some(name)) => (
            wlsub_studio::load_preset(name)
                .map_err(|e| anyhow::anyhow!(one_line(&e.to_string())))?,
            // A former name gives the files the preset's name.
            wlsub_studio::preset_name(name).unwrap_or(name).to_owned(),
        ),
        (None, None) => bail!("give a project file or --preset NAME"),
    };
    if args.output.as_os_str() == "-" {
        bail!(
            "export writes a file, as the editor's Export does: name one (or a folder); \
             `wlsub refine` writes to standard output"
        );
    }
    let doc = &project.document;
    // The surface or a curve: as asked (`--surface`, `--curve`, `--flip-normals`, or an output
    // only curves have, `.csv` or `.svg`), or else the workspace the project was saved in.
    let curve_only = matches!(
        CurveFormat::from_path(&args.output),
        Some(CurveFormat::Csv | CurveFormat::Svg)
    );
    if args.surface && curve_only {
        bail!(
            "a surface exports as OBJ: name the output .obj, not {}",
            one_line(&args.output.display().to_string())
        );
    }
    let surface = args.surface
        || (args.curve.is_none() && !curve_only && project.view.workspace == Workspace::Surfaces);
    if args.flip_normals && !surface {
        bail!(
            "--flip-normals turns a surface over, and this exports a curve{}",
            if curve_only || args.curve.is_some() {
                ""
            } else {
                " (the project was saved on the Curves tab): add --surface for its surface"
            }
        );
    }
    let (names, kind): (Vec<&str>, &str) = if surface {
        let names = doc.surfaces.schemes.iter().map(|s| s.name.as_str());
        (names.collect(), "surface")
    } else {
        (
            doc.schemes.iter().map(|s| s.name.as_str()).collect(),
            "curve",
        )
    };
    let scheme = resolve_scheme(&names, args.scheme.as_deref(), kind)?;
    let mut path = args.output.clone();
    // A name ending in a slash is a folder, which must exist (a file name is made in it).
    let as_folder = path
        .as_os_str()
        .to_string_lossy()
        .ends_with(std::path::MAIN_SEPARATOR);
    if as_folder && !path.is_dir() {
        let shown = one_line(&path.display().to_string());
        let text = path.as_os_str().to_string_lossy();
        let bare = std::path::Path::new(text.trim_end_matches(std::path::MAIN_SEPARATOR));
        if bare.is_file() {
            bail!("{shown} is a file, not a folder: name the output file, or a folder");
        }
        bail!("the folder {shown} does not exist");
    }
    if path.is_dir() {
        let name = files::default_export_name(&project_name, names.get(scheme).copied(), "obj");
        path.push(name);
    }
    let target = if surface {
        let obj = path
            .extension()
            .is_some_and(|e| e.eq_ignore_ascii_case("obj"))
            || crate::commands::is_device_or_pipe(&path);
        if !obj {
            bail!(
                "a surface exports as OBJ: name the output .obj, not {}",
                one_line(&path.display().to_string())
            );
        }
        ExportTarget::Surface {
            scheme,
            flip_normals: args.flip_normals,
        }
    } else {
        let Some(format) = CurveFormat::from_path(&path) else {
            bail!(
                "cannot tell the export format of {}: use a .obj, .csv or .svg file name",
                one_line(&path.display().to_string())
            );
        };
        ExportTarget::Curve {
            curve: args.curve.unwrap_or(0),
            scheme,
            format,
        }
    };
    if let Some(project) = &args.project {
        crate::commands::check_not_input(project, &path).map_err(|_| {
            anyhow::anyhow!(
                "the output {} is the project file: exporting into it would replace the \
                     project; name another output",
                one_line(&path.display().to_string())
            )
        })?;
    }
    // A mesh refinement is checked against the memory budget first, as `wlsub refine` checks
    // it: past it, one clear refusal rather than an allocation that aborts.
    let budget = crate::memory::budget(args.max_memory.as_deref())?;
    if surface
        && let Some(cage) = &doc.surfaces.mesh
        && let Some(s) = doc.surfaces.schemes.get(scheme)
        && let Ok(mesh) = cage.to_core()
        && let Ok(rules) = wlsub_core::mesh::MeshScheme::new(s.params.clone())
    {
        crate::mesh::mesh_need(&mesh, s.levels, &rules).check(&budget)?;
    }
    let summary = files::export_document(doc, &target, &path)
        .map_err(|e| anyhow::anyhow!(one_line(&e.to_string())))?;
    // Written, not printed: a closed or full stdout is an error to report, not a panic.
    use std::io::Write;
    // The names in it are the project's, which may hold control characters.
    writeln!(
        crate::commands::stdout(),
        "{}",
        one_line(&summary.to_string())
    )?;
    for w in &summary.warnings {
        eprintln!("warning: {}", one_line(w));
    }
    // A project saved on the Surfaces tab whose curve goes out because the name asks for one.
    if !surface && args.curve.is_none() && project.view.workspace == Workspace::Surfaces {
        eprintln!(
            "note: the project was saved on its Surfaces tab; this is the curve of its Curves \
             tab (name a .obj output, or add --surface, for its surface)"
        );
    }
    // What `refine` says of the rules it applied, for the curve's scheme.
    if let ExportTarget::Curve { curve, scheme, .. } = target
        && let Some(s) = doc.schemes.get(scheme)
        && let Ok(rules) = wlsub_core::Scheme::new(s.params.clone())
    {
        let open = doc.curves.get(curve).is_some_and(|c| !c.closed);
        crate::commands::print_rule_warnings(&rules, s.start_level, s.levels, open);
    }
    Ok(())
}

/// `wlsub export` without the editor.
#[cfg(not(feature = "studio"))]
pub fn run(args: &ExportArgs) -> Result<()> {
    let _ = args;
    bail!(
        "this wlsub was built without the editor (feature \"studio\"), so it cannot read projects"
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn schemes_resolve_by_exact_name_then_index() {
        let names = ["LS", "WLS", "1", "LS"];
        assert_eq!(resolve_scheme(&names, None, "curve").ok(), Some(0));
        assert_eq!(resolve_scheme(&names, Some("WLS"), "curve").ok(), Some(1));
        assert_eq!(resolve_scheme(&names, Some("3"), "curve").ok(), Some(3));
        // "1" names scheme 2 and indexes scheme 1; "LS" names two: refused with the `#N`
        // that pick each.
        for (arg, choices) in [("1", "give '#1' or '#2'"), ("LS", "give '#0' or '#3'")] {
            let e = resolve_scheme(&names, Some(arg), "curve").expect_err(arg);
            assert!(e.to_string().contains(choices), "{e}");
        }
        for (arg, want) in [("#1", 1), ("#2", 2), ("#0", 0), ("#3", 3)] {
            assert_eq!(resolve_scheme(&names, Some(arg), "curve").ok(), Some(want));
        }
        // "2" is the index of the scheme named "1": no clash.
        assert_eq!(resolve_scheme(&names, Some("2"), "curve").ok(), Some(2));
        for arg in ["wls", "4", "-1", " WLS", "", "#4", "#", "#-1", "#x"] {
            let e = resolve_scheme(&names, Some(arg), "curve").expect_err(arg);
            assert!(e.to_string().starts_with("no curve scheme"), "{e}");
        }
        assert!(resolve_scheme(&[], None, "surface").is_err());
    }
}
