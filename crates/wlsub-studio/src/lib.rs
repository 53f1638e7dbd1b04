//! wlsub-studio: the desktop editor of weighted least squares subdivision.
//!
//! Edit control polygons, compare subdivision schemes side by side (least squares against
//! weighted least squares by default), read their rules as the paper writes them, and measure
//! their error on noisy data.
//!
//! The architecture, in one direction: the [`Document`] (the only thing saved and undone) is
//! changed only through [`Command`]s applied by the [`Editor`]; a [`curves::cache::RefineCache`] (curves)
//! and a [`surfaces::cache::SurfaceCache`] (control nets) turn it into refined point buffers with
//! wlsub-core, only when it changed — when a drag moved one point, through wlsub-core's local
//! path, recomputing only what that point reaches and logging the changed range in a
//! [`buffers::ChangeLog`]; the views draw those buffers with wlsub-render inside egui paint
//! callbacks ([`gpu`], which turns the logs into partial uploads per renderer), or with egui's
//! painter when there is no wgpu.
//!
//! The `wlsub` binary calls [`run`]; [`preset_names`] and [`load_preset`] list and load the
//! built-in examples.

pub mod action;
pub mod app;
pub mod buffers;
pub mod coordinates;
pub mod curves;
pub mod document;
pub mod drag_bench;
pub mod editor;
pub mod files;
pub mod gpu;
pub mod menu;
pub mod presets;
pub mod shots;
pub mod surfaces;
pub mod widgets;

use std::path::PathBuf;

use thiserror::Error;

pub use app::{AppConfig, StudioApp};
pub use document::{Command, CommandError, ComparedScheme, Curve, Document, DocumentError};
pub use editor::Editor;
pub use presets::{PresetError, load_preset, preset_description, preset_name, preset_names};

/// How the editor starts.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct StudioOptions {
    /// A project file to open.
    pub project: Option<PathBuf>,
    /// A built-in preset to start from (see [`preset_names`]); ignored when `project` is set.
    pub preset: Option<String>,
    /// Save a PNG of the window to this path after this many frames, then quit (for CI).
    pub screenshot: Option<(PathBuf, u32)>,
    /// A message to show in the status bar at start (why the project asked for did not open).
    pub startup_message: Option<String>,
}

/// Why the editor could not start or ended with an error.
#[derive(Debug, Error)]
pub enum StudioError {
    /// The project given on the command line could not be opened.
    #[error("cannot open the project: {0}")]
    Open(String),
    /// The OBJ, CSV or SVG file given on the command line could not be imported.
    #[error("{0}")]
    Start(String),
    /// The preset does not exist.
    #[error(transparent)]
    Preset(#[from] PresetError),
    /// The window or its graphics could not be created.
    #[error("the editor window failed: {0}")]
    Window(String),
    /// The `--screenshot` PNG could not be written.
    #[error("cannot write the screenshot: {0}")]
    Screenshot(String),
}

/// Opens the editor window and runs until it is closed.
pub fn run(options: StudioOptions) -> Result<(), StudioError> {
    // Check the start-up document before opening a window, so errors reach the terminal.
    let probe = StudioOptions {
        screenshot: None,
        ..options.clone()
    };
    let mut options = options;
    if let Err(e) = check_start(&probe) {
        // In a terminal the message is read there; started from a file manager or a desktop
        // launcher nobody sees a terminal, so the editor opens and shows it.
        if std::io::IsTerminal::is_terminal(&std::io::stderr()) || options.screenshot.is_some() {
            return Err(e);
        }
        eprintln!("wlsub: {e}");
        options = StudioOptions {
            project: None,
            preset: None,
            startup_message: Some(format!("{e}; the built-in example is open instead")),
            ..options
        };
    }
    let screenshot = options.screenshot.is_some();
    let native = eframe::NativeOptions {
        viewport: egui::ViewportBuilder::default()
            .with_title("wlsub")
            .with_inner_size([1280.0, 800.0])
            .with_min_inner_size([640.0, 400.0])
            .with_max_inner_size([MAX_WINDOW_SIDE, MAX_WINDOW_SIDE]),
        renderer: eframe::Renderer::Wgpu,
        wgpu_options: wgpu_options(),
        multisampling: 0,
        depth_buffer: 0,
        persist_window: !screenshot,
        ..eframe::NativeOptions::default()
    };
    if let Some((path, _)) = &options.screenshot {
        check_screenshot_folder(path)?;
    }
    let error: std::sync::Arc<std::sync::Mutex<Option<StudioError>>> = Default::default();
    let error_slot = error.clone();
    let shot_failure: std::sync::Arc<std::sync::Mutex<Option<String>>> = Default::default();
    let shot_slot = shot_failure.clone();
    let result = eframe::run_native(
        "wlsub",
        native,
        Box::new(move |cc| match StudioApp::new(cc, options) {
            Ok(mut app) => {
                end_on_signals(&app, &cc.egui_ctx);
                app.report_screenshot_failure_to(shot_slot);
                Ok(Box::new(app) as Box<dyn eframe::App>)
            }
            Err(e) => {
                let message = e.to_string();
                if let Ok(mut slot) = error_slot.lock() {
                    *slot = Some(e);
                }
                Err(message.into())
            }
        }),
    );
    if let Some(e) = error.lock().ok().and_then(|mut e| e.take()) {
        return Err(e);
    }
    result.map_err(|e| StudioError::Window(e.to_string()))?;
    match shot_failure.lock().ok().and_then(|mut f| f.take()) {
        Some(e) => Err(StudioError::Screenshot(e)),
        None => Ok(()),
    }
}

/// The widest and tallest window asked for, in points: 8192, the largest surface egui's
/// device draws on every adapter (window managers keep to it; a bare X server does not, and
/// [`wgpu_options`] covers that).
const MAX_WINDOW_SIDE: f32 = 8192.0;

/// eframe's wgpu setup with the device's texture size limit raised to the adapter's own: egui
/// asks for 8192 pixels a side, and a window wider than that (across several monitors, or made
/// so on an X server without a window manager) ended the editor in a panic when its surface
/// was configured.
fn wgpu_options() -> eframe::egui_wgpu::WgpuConfiguration {
    use eframe::egui_wgpu::{WgpuConfiguration, WgpuSetup, WgpuSetupCreateNew};
    let mut setup = WgpuSetupCreateNew::without_display_handle();
    let base = setup.device_descriptor.clone();
    setup.device_descriptor = std::sync::Arc::new(move |adapter| {
        let mut descriptor = base(adapter);
        let limits = &mut descriptor.required_limits;
        limits.max_texture_dimension_2d = limits
            .max_texture_dimension_2d
            .max(adapter.limits().max_texture_dimension_2d);
        descriptor
    });
    WgpuConfiguration {
        wgpu_setup: WgpuSetup::CreateNew(setup),
        ..WgpuConfiguration::default()
    }
}

/// On `SIGTERM`, `SIGHUP` or `SIGINT` the editor autosaves its unsaved work and closes (at its
/// next frame, which the signal asks for); if no frame comes within a few seconds (a
/// computation holds it), the process ends with the signal's status anyway.
#[cfg(unix)]
fn end_on_signals(app: &StudioApp, ctx: &egui::Context) {
    use signal_hook::consts::{SIGHUP, SIGINT, SIGTERM, SIGXFSZ};
    // A save past the file size limit (`ulimit -f`) fails with "File too large" and the work
    // stays, instead of the signal ending the editor and losing it.
    let ignored = std::sync::Arc::new(std::sync::atomic::AtomicBool::new(false));
    let _ = signal_hook::flag::register(SIGXFSZ, ignored);
    let Ok(mut signals) = signal_hook::iterator::Signals::new([SIGTERM, SIGHUP, SIGINT]) else {
        return;
    };
    let (flag, ctx) = (app.termination_flag(), ctx.clone());
    let spawned = std::thread::Builder::new()
        .name("wlsub signals".to_owned())
        .spawn(move || {
            if let Some(signal) = signals.forever().next() {
                flag.store(true, std::sync::atomic::Ordering::Relaxed);
                ctx.request_repaint();
                std::thread::sleep(std::time::Duration::from_secs(5));
                wlsub_core::output::remove_live_temps();
                std::process::exit(128 + signal);
            }
        });
    if spawned.is_err() {
        eprintln!("wlsub: no thread for termination signals; they end the editor at once");
    }
}

#[cfg(not(unix))]
fn end_on_signals(_: &StudioApp, _: &egui::Context) {}

/// Refuses a `--screenshot` path whose folder is missing before a window opens (what else
/// keeps the PNG from being written is reported when the window closes).
fn check_screenshot_folder(path: &std::path::Path) -> Result<(), StudioError> {
    let dir = match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d,
        _ => std::path::Path::new("."),
    };
    if dir.is_dir() {
        return Ok(());
    }
    Err(StudioError::Screenshot(format!(
        "{}: the folder does not exist ({})",
        path.display(),
        dir.display()
    )))
}

fn check_start(options: &StudioOptions) -> Result<(), StudioError> {
    if let Some(path) = &options.project {
        match files::StartFile::of(path) {
            Some(kind) => app::check_start_file(path, kind).map_err(StudioError::Start)?,
            None => {
                files::open_project(path).map_err(|e| StudioError::Open(e.to_string()))?;
            }
        }
    } else if let Some(name) = &options.preset {
        load_preset(name)?;
    }
    Ok(())
}
