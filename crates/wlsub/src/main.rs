//! `wlsub`: with no arguments, the editor; with a subcommand, a headless tool for scripts.

mod bench;
mod commands;
mod export;
mod memory;
mod mesh;
mod options;

use std::path::PathBuf;
use std::process::ExitCode;

use clap::{Parser, Subcommand};

use options::SchemeArgs;
use wlsub_core::error::{quote, quote_limited, sanitize};

/// Weighted least squares subdivision: design, compare and refine curves and surfaces.
#[derive(Parser, Debug)]
#[command(name = "wlsub", version, about, args_conflicts_with_subcommands = true)]
struct Cli {
    #[command(subcommand)]
    command: Option<Command>,
    /// A project file to open in the editor, or an OBJ mesh, CSV points or an SVG path to start
    /// a new project from (by the file's extension).
    project: Option<PathBuf>,
    /// Open the editor on a preset (see `wlsub presets`).
    #[arg(long)]
    preset: Option<String>,
    /// Save a PNG of the editor window after a few frames, then quit (for CI and docs); exits
    /// with an error if the PNG cannot be written.
    #[arg(long, value_name = "PNG")]
    screenshot: Option<PathBuf>,
}

#[derive(Subcommand, Debug)]
enum Command {
    /// Print the rules and the mask of a scheme.
    Mask {
        #[command(flatten)]
        scheme: SchemeArgs,
        /// The level k (non-stationary schemes).
        #[arg(long, allow_negative_numbers = true, value_parser = crate::options::count::<u32>, default_value_t = 0)]
        level: u32,
        /// A surface scheme (b² bivariate rules).
        #[arg(long)]
        surface: bool,
        /// Surface fit: total degree or tensor product.
        #[arg(long, default_value = "total")]
        fit: String,
        /// Surface weights: product w(dx)w(dy) or radial w(√(dx²+dy²)).
        #[arg(long, default_value = "product")]
        combine: String,
        /// The stencils of the new vertices of an N-gon face of a mesh (with --face-sides).
        #[arg(long, conflicts_with = "surface")]
        mesh: bool,
        /// The number of sides N of the face (--mesh).
        #[arg(long, allow_negative_numbers = true, value_parser = crate::options::face_sides, value_name = "N", requires = "mesh")]
        face_sides: Option<usize>,
        /// Print JSON.
        #[arg(long)]
        json: bool,
    },
    /// Refine a polygon (or a control net with --grid) from CSV, or a polygon mesh from OBJ
    /// (an input named .obj; any faces, boundaries allowed; b = 2).
    Refine {
        /// Input: CSV, one point per line, 2 or 3 numbers; or an OBJ polygon mesh (named .obj);
        /// `-` reads CSV from standard input.
        input: PathBuf,
        /// Output file: .csv, .obj or .json (a mesh: .obj only); `-` writes to standard
        /// output (CSV, or the --format; OBJ for a mesh).
        #[arg(short, long)]
        output: PathBuf,
        /// The output format, whatever the output's name says (for `-o -`).
        #[arg(long, value_parser = ["csv", "obj", "json"])]
        format: Option<String>,
        /// Number of refinement steps.
        #[arg(long, allow_negative_numbers = true, value_parser = crate::options::count::<u32>, default_value_t = 4)]
        levels: u32,
        /// The level of the first step (non-stationary schemes).
        #[arg(long, allow_negative_numbers = true, value_parser = crate::options::count::<u32>, default_value_t = 0)]
        start_level: u32,
        /// The polygon is closed.
        #[arg(long)]
        closed: bool,
        /// The input is a ROWSxCOLS control net, row-major.
        #[arg(long, value_name = "ROWSxCOLS", allow_hyphen_values = true)]
        grid: Option<String>,
        /// Closed directions of the net: none, u (rows direction), v or uv [default: none].
        #[arg(long)]
        wrap: Option<String>,
        /// Surface fit (nets and meshes): total degree or tensor product [default: total].
        #[arg(long)]
        fit: Option<String>,
        /// Surface weights (nets and meshes): product or radial [default: product]; about mesh
        /// faces that are not quads (and vertices not of four quads) product weights are radial.
        #[arg(long)]
        combine: Option<String>,
        /// Refuse to make more points than this (by default only the memory budget limits).
        #[arg(long, allow_negative_numbers = true, value_parser = crate::options::count::<u64>)]
        max_points: Option<u64>,
        /// Refuse a refinement that would hold more memory than this: bytes, or with a K, M,
        /// G or T suffix (e.g. 4G) [default: 3/4 of the available memory].
        #[arg(long, value_name = "BYTES", allow_hyphen_values = true)]
        max_memory: Option<String>,
        #[command(flatten)]
        scheme: SchemeArgs,
        /// Turn a surface OBJ over (it faces outward, or up for open sheets, by default).
        #[arg(long)]
        flip_normals: bool,
        /// Extra output of a curve: curvature (a column of the CSV, a "curvature" array of
        /// the JSON; the circle through each point and its neighbours, signed in the plane).
        #[arg(long = "with", value_name = "COLUMN", value_parser = ["curvature"])]
        with: Vec<String>,
    },
    /// Analyse a curve scheme: sum rules, polynomial generation and reproduction, Hölder
    /// regularity, support, noise variance factors; distances to the stationary limit for
    /// non-stationary schemes.
    Analyze {
        #[command(flatten)]
        scheme: SchemeArgs,
        /// Analyse the rules of this level instead of the stationary limit (non-stationary schemes).
        #[arg(long, allow_negative_numbers = true, value_parser = crate::options::count::<u32>)]
        level: Option<u32>,
        /// Analyse the mesh scheme around an N-gon face (with --face-sides): its local
        /// subdivision matrix, leading eigenvalues and Reif's C¹ conditions.
        #[arg(long)]
        mesh: bool,
        /// The number of sides N of the face (--mesh).
        #[arg(long, allow_negative_numbers = true, value_parser = crate::options::face_sides, value_name = "N", requires = "mesh")]
        face_sides: Option<usize>,
        /// Surface fit of the mesh scheme (--mesh): total degree or tensor product.
        #[arg(long, default_value = "total")]
        fit: String,
        /// Surface weights of the mesh scheme (--mesh): product or radial (about faces that are
        /// not quads, and vertices not of four quads, product weights are radial).
        #[arg(long, default_value = "product")]
        combine: String,
        /// Samples of the basic limit function to print (JSON only), after this many levels
        /// (curve schemes: a mesh scheme's analysis has no limit function).
        #[arg(long, allow_negative_numbers = true, value_parser = crate::options::count::<u32>, default_value_t = 0, conflicts_with = "mesh")]
        limit_levels: u32,
        /// Print JSON.
        #[arg(long)]
        json: bool,
    },
    /// Conic reproduction: refine samples of the unit circle with LS, the paper's cosine scheme
    /// and the trigonometric basis, and report the radius of the result.
    Conics {
        /// Samples of the circle.
        #[arg(long, allow_negative_numbers = true, value_parser = crate::options::count::<usize>, default_value_t = 8)]
        points: usize,
        /// Refinement steps.
        #[arg(long, allow_negative_numbers = true, value_parser = crate::options::count::<u32>, default_value_t = 6)]
        levels: u32,
        /// Print JSON.
        #[arg(long)]
        json: bool,
    },
    /// Measure refinement speed against memory copies, local updates and threads.
    Bench {
        /// Print JSON.
        #[arg(long)]
        json: bool,
        /// Runs per measurement (the median is reported).
        #[arg(long, allow_negative_numbers = true, value_parser = crate::options::count::<usize>, default_value_t = bench::DEFAULT_RUNS)]
        runs: usize,
    },
    /// List the editor's presets, one name per line.
    Presets,
    /// Export a project's refined curve (OBJ, CSV, SVG) or surface (OBJ) as the editor does.
    Export(export::ExportArgs),
    /// The noise benchmark: RMSE of every scheme on noisy samples with outliers, and LOWESS.
    Noise {
        /// Number of draws averaged.
        #[arg(long, allow_negative_numbers = true, value_parser = crate::options::count::<u32>, default_value_t = 20)]
        draws: u32,
        /// Seed of the first draw.
        #[arg(long, allow_negative_numbers = true, value_parser = crate::options::count::<u64>, default_value_t = 2024)]
        seed: u64,
        /// Print JSON.
        #[arg(long)]
        json: bool,
    },
}

/// The message for a first argument that names no file and looks like a word, not a path (no
/// `/`, no `.`): a mistyped subcommand rather than a project to open, with the nearest
/// subcommand and the list of them.
fn mistyped_subcommand(project: &std::path::Path) -> Option<String> {
    let name = project.to_str()?;
    if name.is_empty() || name.contains(['/', '.']) || project.symlink_metadata().is_ok() {
        return None;
    }
    let command = <Cli as clap::CommandFactory>::command();
    let names: Vec<&str> = command
        .get_subcommands()
        .map(clap::Command::get_name)
        .filter(|n| *n != "help")
        .collect();
    let nearest = names
        .iter()
        .map(|n| (strsim::damerau_levenshtein(name, n), *n))
        .filter(|&(d, n)| d <= 2.max(n.len() / 3) || n.starts_with(name))
        .min();
    let suggestion = match nearest {
        Some((_, n)) => format!(" (did you mean {}?)", quote(n)),
        None => String::new(),
    };
    Some(format!(
        "{} is neither a subcommand nor a project file{suggestion}; the subcommands are {}; \
         see 'wlsub --help'",
        quote_limited(name, 80),
        names.join(", ")
    ))
}

/// A command-line error as one line: the value or argument at fault quoted (escaped and cut,
/// never megabytes of it), then what is wrong.
fn usage_error(e: &clap::Error) -> String {
    use clap::error::{ContextKind, ContextValue, ErrorKind};
    let context = |kind| match e.get(kind) {
        Some(ContextValue::String(v)) => Some(v.clone()),
        Some(ContextValue::Strings(v)) => v.first().cloned(),
        _ => None,
    };
    let all = |kind| match e.get(kind) {
        Some(ContextValue::Strings(v)) => v.clone(),
        Some(ContextValue::String(v)) => vec![v.clone()],
        _ => Vec::new(),
    };
    let arg = context(ContextKind::InvalidArg);
    let value = context(ContextKind::InvalidValue);
    let reason = std::error::Error::source(e).map(|s| s.to_string());
    let hint = match subcommand_named() {
        Some(sub) => format!("see 'wlsub {sub} --help'"),
        None => "see 'wlsub --help'".to_owned(),
    };
    let valid = all(ContextKind::ValidValue);
    let possible = if valid.is_empty() {
        String::new()
    } else {
        format!(" (one of {})", valid.join(", "))
    };
    let suggested = all(ContextKind::SuggestedArg);
    let suggestion = match suggested.first() {
        Some(s) => format!(" (did you mean {}?)", quote(s)),
        None => String::new(),
    };
    match (e.kind(), arg, value) {
        (ErrorKind::InvalidValue | ErrorKind::ValueValidation, Some(arg), Some(value))
            if !value.is_empty() =>
        {
            format!(
                "invalid value {} for {}{}{possible}; {hint}",
                quote(&value),
                quote_limited(&arg, 80),
                reason.map_or(String::new(), |r| format!(": {r}"))
            )
        }
        (ErrorKind::InvalidValue, Some(arg), _) => {
            format!(
                "{} needs a value{possible}; {hint}",
                quote_limited(&arg, 80)
            )
        }
        (ErrorKind::MissingRequiredArgument, _, _) => {
            let missing = all(ContextKind::InvalidArg);
            format!("missing {}; {hint}", missing.join(", "))
        }
        (ErrorKind::UnknownArgument, Some(arg), _) => {
            format!("unexpected argument {}{suggestion}; {hint}", quote(&arg))
        }
        (ErrorKind::InvalidSubcommand, Some(arg), _) => {
            format!("unknown subcommand {}; {hint}", quote(&arg))
        }
        _ => {
            // Clap's own first line, with its quoted values cut and escaped.
            let text = e.to_string();
            let first = text.lines().next().unwrap_or("invalid arguments");
            let first = first.strip_prefix("error: ").unwrap_or(first);
            format!("{}; {hint}", sanitize(first, 200))
        }
    }
}

/// The subcommand on the command line, if there is one (for the hint of a usage error).
fn subcommand_named() -> Option<String> {
    use clap::CommandFactory;
    let names: Vec<String> = Cli::command()
        .get_subcommands()
        .map(|c| c.get_name().to_owned())
        .collect();
    std::env::args()
        .skip(1)
        .find(|a| !a.starts_with('-'))
        .filter(|a| names.contains(a))
}

/// Whether `e` comes from writing to a pipe whose reader has gone (as `| head` does): the
/// output that was wanted has been written, so that is no failure.
fn is_broken_pipe(e: &anyhow::Error) -> bool {
    e.chain().any(|c| {
        c.downcast_ref::<std::io::Error>()
            .is_some_and(|io| io.kind() == std::io::ErrorKind::BrokenPipe)
    })
}

/// The surface fit and weight combination when none is given.
const DEFAULT_FIT: &str = "total";
const DEFAULT_COMBINE: &str = "product";

/// Starts the global thread pool: its usual threads, or the calling thread alone where no
/// thread can be started (a low process or memory limit), so that the work still runs. The
/// usual pool is tried as a pool of its own first: a failed global start cannot be retried.
fn start_thread_pool() -> anyhow::Result<()> {
    if rayon::ThreadPoolBuilder::new().build().is_ok() {
        if rayon::ThreadPoolBuilder::new().build_global().is_ok() {
            return Ok(());
        }
    } else if rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .use_current_thread()
        .build_global()
        .is_ok()
    {
        return Ok(());
    }
    anyhow::bail!("cannot start the worker threads (a process or memory limit is too low)")
}

/// Ctrl-C, `SIGTERM` or `SIGHUP` during a headless command removes the temporary file of the
/// write in progress, if any (the file it would have replaced stays as it was), and ends the
/// process as the signal does, which skips the destructors that would have removed it.
#[cfg(unix)]
fn clean_up_on_signals() {
    use signal_hook::consts::{SIGHUP, SIGINT, SIGTERM, SIGXFSZ};
    // A write past the file size limit (`ulimit -f`) then fails with "File too large", which
    // is reported and cleaned up as any failed write, instead of ending the process without a
    // word and leaving its temporary file.
    let ignored = std::sync::Arc::new(std::sync::atomic::AtomicBool::new(false));
    let _ = signal_hook::flag::register(SIGXFSZ, ignored);
    let Ok(mut signals) = signal_hook::iterator::Signals::new([SIGTERM, SIGHUP, SIGINT]) else {
        return;
    };
    let spawned = std::thread::Builder::new()
        .name("wlsub signals".to_owned())
        .spawn(move || {
            if let Some(signal) = signals.forever().next() {
                wlsub_core::output::remove_live_temps();
                // Ended by the signal, as the shell expects (a loop stops on Ctrl-C).
                let _ = signal_hook::low_level::emulate_default_handler(signal);
                std::process::exit(128 + signal);
            }
        });
    if spawned.is_err() {
        eprintln!("wlsub: no thread for termination signals; they end the run at once");
    }
}

#[cfg(not(unix))]
fn clean_up_on_signals() {}

/// Under an address-space limit (`ulimit -v`) glibc's allocator reserves 64 MiB of address
/// space for each thread that allocates (its arenas), which the memory budget, half the room
/// left, must count as used: on 2 cores a 250 MB limit left a budget of 9 MiB, on 32 cores a
/// 1 GB limit left 1 MiB. The process starts itself again with one arena
/// (`MALLOC_ARENA_MAX=1`, which glibc reads only at start) unless the variable is set; if that
/// cannot be done it goes on as it is.
#[cfg(target_os = "linux")]
fn one_arena_under_an_address_space_limit() {
    use std::os::unix::process::CommandExt;
    if std::env::var_os("MALLOC_ARENA_MAX").is_some() {
        return;
    }
    let limited = std::fs::read_to_string("/proc/self/limits")
        .ok()
        .is_some_and(|t| memory::address_space_limit(&t).is_some());
    if !limited {
        return;
    }
    let Ok(exe) = std::env::current_exe() else {
        return;
    };
    let mut args = std::env::args_os();
    let mut command = std::process::Command::new(exe);
    if let Some(name) = args.next() {
        command.arg0(name);
    }
    // Returns only if the process could not be started again.
    let _ = command.args(args).env("MALLOC_ARENA_MAX", "1").exec();
}

#[cfg(not(target_os = "linux"))]
fn one_arena_under_an_address_space_limit() {}

fn main() -> ExitCode {
    one_arena_under_an_address_space_limit();
    if let Err(e) = start_thread_pool() {
        eprintln!("error: {e}");
        return ExitCode::FAILURE;
    }
    let cli = match Cli::try_parse() {
        Ok(cli) => cli,
        Err(e) => {
            use clap::error::ErrorKind;
            if matches!(
                e.kind(),
                ErrorKind::DisplayHelp
                    | ErrorKind::DisplayVersion
                    | ErrorKind::DisplayHelpOnMissingArgumentOrSubcommand
            ) {
                if e.use_stderr() {
                    e.exit();
                }
                // Help and version go to standard output, whose failure (a full disk) is an
                // error as any command's output is; a reader that has gone is none.
                use std::io::Write;
                let text = e.render().to_string();
                let mut out = commands::stdout();
                return match out.write_all(text.as_bytes()).and_then(|()| out.flush()) {
                    Ok(()) => ExitCode::SUCCESS,
                    Err(e) if e.kind() == std::io::ErrorKind::BrokenPipe => ExitCode::SUCCESS,
                    Err(e) => {
                        eprintln!("error: {e}");
                        ExitCode::FAILURE
                    }
                };
            }
            eprintln!("error: {}", usage_error(&e));
            return ExitCode::from(2);
        }
    };
    if cli.command.is_some() {
        clean_up_on_signals();
    }
    let result = match cli.command {
        Some(Command::Mask {
            scheme,
            level,
            surface: _,
            fit,
            combine,
            mesh: true,
            face_sides,
            json,
        }) => mesh::check_mesh_study(&scheme)
            .and_then(|()| mesh::mesh_scheme(&scheme, &fit, &combine))
            .and_then(|s| mesh::mask(&s, face_sides, level, json)),
        Some(Command::Mask {
            scheme,
            level,
            surface,
            fit,
            combine,
            json,
            ..
        }) => commands::mask(&scheme, level, surface, &fit, &combine, json),
        Some(Command::Refine {
            input,
            output,
            levels,
            start_level,
            grid: None,
            closed,
            wrap,
            fit,
            combine,
            max_points,
            max_memory,
            scheme,
            flip_normals,
            format,
            with,
            ..
        }) if mesh::is_obj(&input) => mesh::mesh_scheme(
            &scheme,
            fit.as_deref().unwrap_or(DEFAULT_FIT),
            combine.as_deref().unwrap_or(DEFAULT_COMBINE),
        )
        .and_then(|s| {
            if !with.is_empty() {
                anyhow::bail!("--with curvature is for curves; a mesh refines to OBJ with normals");
            }
            if scheme.ends_other_than_extrapolate() {
                anyhow::bail!("--ends applies to curves; a mesh's boundaries fit the points there are");
            }
            if format.as_deref().is_some_and(|f| f != "obj") {
                anyhow::bail!("a mesh refines to OBJ; --format {} is for points and nets", format.unwrap_or_default());
            }
            if closed || wrap.as_deref().is_some_and(|w| w != "none") {
                anyhow::bail!(
                    "--closed and --wrap are for polygons and nets; a mesh's faces say where it is closed"
                );
            }
            let opts = wlsub_core::RefineOptions::default()
                .with_levels(levels)
                .with_start_level(start_level)
                .with_max_points(max_points.unwrap_or(u64::MAX));
            let format_obj = format.as_deref() == Some("obj");
            mesh::refine_obj(
                &input,
                &output,
                &opts,
                &s,
                max_memory.as_deref(),
                (flip_normals, format_obj),
            )?;
            commands::report_peak();
            Ok(())
        }),
        Some(Command::Refine {
            input,
            output,
            levels,
            start_level,
            closed,
            grid,
            wrap,
            fit,
            combine,
            max_points,
            max_memory,
            scheme,
            flip_normals,
            with,
            format,
        }) => commands::refine(&commands::RefineArgs {
            input,
            output,
            format,
            levels,
            start_level,
            closed,
            grid,
            wrap,
            fit: fit.as_deref().unwrap_or(DEFAULT_FIT).to_owned(),
            combine: combine.as_deref().unwrap_or(DEFAULT_COMBINE).to_owned(),
            surface_options: fit.is_some() || combine.is_some(),
            max_points,
            max_memory,
            scheme,
            flip_normals,
            curvature: with.iter().any(|c| c == "curvature"),
        }),
        Some(Command::Presets) => commands::presets(),
        Some(Command::Export(args)) => export::run(&args).map(|()| commands::report_peak()),
        Some(Command::Bench { json, runs }) => bench::run(json, runs),
        Some(Command::Conics {
            points,
            levels,
            json,
        }) => commands::conics(points, levels, json),
        Some(Command::Analyze {
            scheme,
            level,
            mesh: true,
            face_sides,
            fit,
            combine,
            json,
            ..
        }) => mesh::check_mesh_study(&scheme)
            .and_then(|()| mesh::mesh_scheme(&scheme, &fit, &combine))
            .and_then(|s| mesh::analyze(&s, face_sides, level, json)),
        Some(Command::Analyze {
            scheme,
            level,
            limit_levels,
            json,
            ..
        }) => commands::analyze(&scheme, level, limit_levels, json),
        Some(Command::Noise { draws, seed, json }) => commands::noise(draws, seed, json),
        None => {
            if let Some(message) = cli.project.as_deref().and_then(mistyped_subcommand) {
                eprintln!("error: {message}");
                return ExitCode::from(2);
            }
            commands::studio(cli.project, cli.preset, cli.screenshot)
        }
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) if is_broken_pipe(&e) => ExitCode::SUCCESS,
        Err(e) => {
            // One line whatever a file name holds (a newline in a folder's name).
            let message = wlsub_core::error::sanitize(&format!("{e:#}"), usize::MAX);
            eprintln!("error: {message}");
            ExitCode::FAILURE
        }
    }
}
