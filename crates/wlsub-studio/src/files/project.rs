//! Project files: reading (strictly, with a clear message for anything that is not a wlsub
//! project) and writing (atomically), and CSV import of control points.

use std::io;
use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};
use thiserror::Error;
use wlsub_core::error::{quote_limited, sanitize};
use wlsub_core::io::{self as core_io, write_atomic};

use crate::document::{
    ComparedScheme, Curve, Document, DocumentError, EARLIER_SURFACE_NAMES, FORMAT_VERSION,
    MAX_CONTROL_POINTS, MeshRecipe, NetRecipe, NoiseSettings, SavedCamera2d, SavedOrbit,
    SurfaceDocument, ViewOptions, ViewState, Workspace, auto_name, checked_samples,
    surface_auto_name,
};

/// Project files larger than this are refused (a project is a few kilobytes to megabytes; a
/// net of the largest size, 1024 × 1024, is about 70 MiB): the editor writes none larger.
pub const MAX_PROJECT_BYTES: u64 = 256 * 1024 * 1024;

/// Projects whose indented JSON is larger than this are written compact, on one line (the
/// indented form puts every coordinate on a line of its own, and is about twice the size).
pub const MAX_INDENTED_BYTES: usize = 16 * 1024 * 1024;

/// What every project file says it is.
pub const PROJECT_FORMAT: &str = "wlsub project";

/// Why a file operation failed; the message names the file.
#[derive(Debug, Error)]
pub enum FileError {
    /// Reading or writing failed.
    #[error("{path}: {source}")]
    Io {
        /// The file.
        path: PathBuf,
        /// What the system said.
        source: io::Error,
    },
    /// The file is not a usable project.
    #[error("{path}: {source}")]
    Document {
        /// The file.
        path: PathBuf,
        /// What is wrong with it.
        source: DocumentError,
    },
    /// The CSV cannot be read.
    #[error("{path}: {message}")]
    Csv {
        /// The file.
        path: PathBuf,
        /// What is wrong with it.
        message: String,
    },
    /// Anything else, with its reason.
    #[error("{0}")]
    Other(String),
}

pub(crate) fn io_err(path: &Path) -> impl FnOnce(io::Error) -> FileError + '_ {
    move |source| FileError::Io {
        path: path.to_path_buf(),
        source,
    }
}

/// A project: the document (edited, undone, marked unsaved) and the view state (saved with it,
/// never undone).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(into = "ProjectFile", try_from = "ProjectFile")]
pub struct Project {
    /// What the user made.
    pub document: Document,
    /// Which workspace is shown and the cameras.
    pub view: ViewState,
}

impl Project {
    /// A project of `document` shown as `workspace`, with the cameras fitted on opening.
    pub fn new(document: Document, workspace: Workspace) -> Self {
        Project {
            document,
            view: ViewState {
                workspace,
                ..ViewState::default()
            },
        }
    }

    /// Reads a project from JSON and checks it; the message says what is wrong and where.
    pub fn from_json(text: &str) -> Result<Self, DocumentError> {
        let text = text.strip_prefix('\u{feff}').unwrap_or(text);
        let file: ProjectFile = serde_json::from_str(text).map_err(|e| {
            newer_version(text).map_or_else(|| explain(text, &e), DocumentError::Invalid)
        })?;
        Project::try_from(file).map_err(DocumentError::Invalid)
    }

    /// The project as pretty-printed JSON, or compact where that is larger than
    /// [`MAX_INDENTED_BYTES`].
    pub fn to_json(&self) -> String {
        // The indented form is written until it passes the limit, and no further.
        let mut pretty = Capped {
            bytes: Vec::new(),
            cap: MAX_INDENTED_BYTES,
        };
        // Plain data with string keys always serialises: only the cap stops it.
        if serde_json::to_writer_pretty(&mut pretty, self).is_ok() {
            return String::from_utf8(pretty.bytes).unwrap_or_default();
        }
        drop(pretty);
        serde_json::to_string(self).unwrap_or_default()
    }
}

/// A buffer that refuses to grow past `cap` bytes.
struct Capped {
    bytes: Vec<u8>,
    cap: usize,
}

impl io::Write for Capped {
    fn write(&mut self, buf: &[u8]) -> io::Result<usize> {
        if self.bytes.len() + buf.len() > self.cap {
            return Err(io::Error::other("over the cap"));
        }
        self.bytes.extend_from_slice(buf);
        Ok(buf.len())
    }

    fn flush(&mut self) -> io::Result<()> {
        Ok(())
    }
}

/// The file format of a project: the document's parts, the view state, the format name and
/// its version. Unknown keys are refused, so a misspelt key is an error, not a silent default.
#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ProjectFile {
    /// Always [`PROJECT_FORMAT`] (optional in version 1 files, which did not write it).
    #[serde(default)]
    format: Option<String>,
    /// The format version.
    version: u32,
    #[serde(default)]
    curves: Vec<Curve>,
    #[serde(default)]
    schemes: Vec<ComparedScheme>,
    #[serde(default)]
    noise: NoiseSettings,
    #[serde(default)]
    view: ViewOptions,
    #[serde(default)]
    surfaces: SurfaceDocument,
    #[serde(default)]
    workspace: Workspace,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    camera_2d: Option<SavedCamera2d>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    camera_3d: Option<SavedOrbit>,
}

impl From<Project> for ProjectFile {
    fn from(p: Project) -> Self {
        let d = p.document;
        ProjectFile {
            format: Some(PROJECT_FORMAT.to_owned()),
            version: FORMAT_VERSION,
            curves: d.curves,
            schemes: d.schemes,
            noise: d.noise,
            view: d.view,
            surfaces: d.surfaces,
            workspace: p.view.workspace,
            camera_2d: p.view.camera_2d,
            camera_3d: p.view.camera_3d,
        }
    }
}

/// Why a file that is not this version's shape cannot be read, when the reason is that a newer
/// wlsub wrote it: a newer format brings keys this one does not know, which would otherwise be
/// reported first.
fn newer_version(text: &str) -> Option<String> {
    #[derive(Deserialize)]
    struct Probe {
        version: Option<u64>,
        format: Option<String>,
    }
    let probe: Probe = serde_json::from_str(text).ok()?;
    let version = probe.version?;
    (version > u64::from(FORMAT_VERSION)
        && probe.format.as_deref().is_none_or(|f| f == PROJECT_FORMAT))
    .then(|| {
        format!(
            "it was written by a newer wlsub (format version {version}; this one reads up to \
             {FORMAT_VERSION})"
        )
    })
}

impl TryFrom<ProjectFile> for Project {
    type Error = String;

    fn try_from(f: ProjectFile) -> Result<Self, String> {
        match f.format.as_deref() {
            Some(PROJECT_FORMAT) => {}
            Some(other) => {
                return Err(format!(
                    "the file says it is a {}, not a {PROJECT_FORMAT}",
                    quote_limited(other, 60)
                ));
            }
            None if f.version >= 2 => {
                return Err(format!(
                    "the key `format` (\"{PROJECT_FORMAT}\") is missing"
                ));
            }
            None => {}
        }
        if f.version == 0 {
            return Err("format version 0 does not exist".to_owned());
        }
        if f.version > FORMAT_VERSION {
            return Err(format!(
                "it was written by a newer wlsub (format version {}; this one reads up to {FORMAT_VERSION})",
                f.version
            ));
        }
        let mut schemes = f.schemes;
        if f.version == 1 {
            // Version 1 did not record renames: a name other than the automatic one was one.
            for s in &mut schemes {
                s.renamed = s.name != auto_name(&s.params);
            }
        }
        let mut surfaces = f.surfaces;
        for s in &mut surfaces.schemes {
            if EARLIER_SURFACE_NAMES.contains(&s.name.as_str()) {
                s.name = surface_auto_name(&s.params);
            }
        }
        // A project of the surface workspace alone, as a preset may be written, gets the
        // built-in example's curves and schemes for its Curves tab.
        let (curves, schemes) =
            if f.curves.is_empty() && schemes.is_empty() && f.workspace == Workspace::Surfaces {
                let example = Document::example();
                (example.curves, example.schemes)
            } else {
                (f.curves, schemes)
            };
        let document = Document {
            curves,
            schemes,
            noise: f.noise,
            view: f.view,
            surfaces,
        };
        document.validate().map_err(|e| match e {
            DocumentError::Invalid(m) | DocumentError::Parse(m) => m,
        })?;
        Ok(Project {
            document,
            view: ViewState {
                workspace: f.workspace,
                camera_2d: f.camera_2d.filter(SavedCamera2d::is_usable),
                camera_3d: f.camera_3d.filter(SavedOrbit::is_usable),
            },
        })
    }
}

/// A serde error as one sentence a user can act on: what the file is if it is not a project,
/// else which key is wrong and on which line.
fn explain(text: &str, e: &serde_json::Error) -> DocumentError {
    syntax_fault(text, e, &|t| serde_json::from_str::<ProjectFile>(t).err())
        .or_else(|| what_else(text))
        .unwrap_or_else(|| explain_value(text, e))
}

/// A serde error of a preset file (JSON with a description and a document), as [`explain`]
/// says it of a project.
fn explain_preset(text: &str, e: &serde_json::Error) -> DocumentError {
    match syntax_fault(text, e, &|t| PresetFile::parse(t).err())
        .unwrap_or_else(|| explain_value(text, e))
    {
        DocumentError::Parse(m) => DocumentError::Parse(format!("as a preset file, {m}")),
        DocumentError::Invalid(m) => DocumentError::Invalid(format!("as a preset file, {m}")),
    }
}

/// The faults of the JSON text itself, or of a list's length or a number's range, or a value
/// of another kind where a name is expected (`reparse` reads the text as the file's type).
fn syntax_fault(
    text: &str,
    e: &serde_json::Error,
    reparse: &dyn Fn(&str) -> Option<serde_json::Error>,
) -> Option<DocumentError> {
    let valid_json = || serde_json::from_str::<serde_json::Value>(text).is_ok();
    if e.is_syntax() && e.to_string().starts_with("trailing characters") && valid_json() {
        // A fixed-length list (a point's coordinates) with more entries than it takes.
        return Some(DocumentError::Parse(format!(
            "a list has more entries than it takes (a point has 2 coordinates, a mesh vertex 3) \
             at line {} column {}",
            e.line(),
            e.column()
        )));
    }
    if e.is_syntax() && e.to_string().starts_with("number out of range") && valid_json() {
        // Valid JSON whose number does not fit its key (an angle of 1e300 in single precision).
        return Some(DocumentError::Invalid(format!(
            "the number at line {} column {} is out of range for its key",
            e.line(),
            e.column()
        )));
    }
    if e.is_syntax() && e.to_string().starts_with("expected value") && valid_json() {
        // Valid JSON that serde calls "expected value": a number, null, a list or an object
        // where a name (`"odd"`, `"uniform"`) goes.
        return Some(DocumentError::Invalid(wrong_kind_of_name(text, e, reparse)));
    }
    (e.is_syntax() || e.is_eof() || e.is_io())
        .then(|| DocumentError::Parse(format!("not valid JSON ({e})")))
}

/// The byte offset of `line`, `column` (1-based, as serde_json counts) in `text`.
fn offset_of(text: &str, line: usize, column: usize) -> usize {
    let mut offset = 0usize;
    for (i, l) in text.split('\n').enumerate() {
        if i + 1 == line {
            return offset + column.saturating_sub(1).min(l.len());
        }
        offset += l.len() + 1;
    }
    text.len()
}

/// What is wrong with the value that starts at the place of `e`, where the file has a name:
/// its key, what it is, and the names the key takes (found by reading the file again with an
/// unknown name in its place).
fn wrong_kind_of_name(
    text: &str,
    e: &serde_json::Error,
    reparse: &dyn Fn(&str) -> Option<serde_json::Error>,
) -> String {
    let (line, column) = (e.line(), e.column());
    let at = offset_of(text, line, column);
    let key = text
        .get(..at)
        .and_then(key_ending)
        .map(|k| format!("`{k}`: "))
        .unwrap_or_default();
    let mut values = text
        .get(at..)
        .map(|rest| serde_json::Deserializer::from_str(rest).into_iter::<serde_json::Value>());
    let value = values.as_mut().and_then(Iterator::next);
    let (found, names) = match (value, values) {
        (Some(Ok(value)), Some(values)) => {
            let found = match value {
                serde_json::Value::Null => "null",
                serde_json::Value::Bool(_) => "true or false",
                serde_json::Value::Number(_) => "a number",
                serde_json::Value::String(_) => "a string",
                serde_json::Value::Array(_) => "a list",
                serde_json::Value::Object(_) => "an object",
            };
            let end = at + values.byte_offset();
            (found, names_taken(text, at..end, reparse))
        }
        _ => ("a value", None),
    };
    let names = names.map(|n| format!(" ({n})")).unwrap_or_default();
    sanitize(
        &format!("{key}{found} where a name in quotes goes{names} at line {line}, column {column}"),
        300,
    )
}

/// The names the value at bytes `value` of `text` may take, as serde lists them when it meets
/// an unknown one: the value replaced by `"?"` and the text read again.
fn names_taken(
    text: &str,
    value: std::ops::Range<usize>,
    reparse: &dyn Fn(&str) -> Option<serde_json::Error>,
) -> Option<String> {
    let replaced = format!(
        "{}\"?\"{}",
        text.get(..value.start)?,
        text.get(value.end..)?
    );
    let message = reparse(&replaced)?.to_string();
    let expected = message
        .strip_prefix("unknown variant `?`, ")?
        .split(" at line ")
        .next()?;
    Some(expected.replace("expected one of", "one of"))
}

/// What JSON text that does not read as a project is instead, if that can be told from its
/// top level: refined points, another kind of value, an object without a version.
fn what_else(text: &str) -> Option<DocumentError> {
    let value = serde_json::from_str::<serde_json::Value>(text).ok()?;
    let kind = match &value {
        serde_json::Value::Object(map) => {
            if map.contains_key("points") || map.contains_key("positions") {
                return Some(DocumentError::Parse(
                    "this looks like refined points (a `wlsub refine` output), not a project; import points from CSV instead".to_owned(),
                ));
            }
            if !map.contains_key("version") {
                return Some(DocumentError::Parse(
                    "the key `version` is missing (a wlsub project says its format and version)"
                        .to_owned(),
                ));
            }
            return None;
        }
        serde_json::Value::Array(_) => "an array",
        serde_json::Value::String(_) => "a string",
        serde_json::Value::Number(_) => "a number",
        serde_json::Value::Bool(_) => "a boolean",
        serde_json::Value::Null => "null",
    };
    Some(DocumentError::Parse(format!(
        "the file holds {kind}, not a JSON object with the keys of a project"
    )))
}

/// A serde error of JSON whose top level is a project's (or a preset's), as one sentence:
/// which key is wrong, what it should be, and on which line.
fn explain_value(text: &str, e: &serde_json::Error) -> DocumentError {
    let line = e.line();
    let message = e.to_string();
    let first = message.split(" at line ").next().unwrap_or(&message);
    // A misspelt value names the key and the values it takes: a project to mend.
    if let Some(rest) = first.strip_prefix("unknown variant ") {
        let (value, expected) = rest.split_once(", ").unwrap_or((rest, ""));
        let key = key_before(text, line, e.column())
            .map(|k| format!("`{k}`: "))
            .unwrap_or_default();
        let expected = if expected.is_empty() {
            String::new()
        } else {
            format!(" ({})", expected.replace("expected one of", "one of"))
        };
        let said = sanitize(&format!("{key}unknown value {value}{expected}"), 300);
        return DocumentError::Invalid(if line > 0 {
            format!("{said} at line {line}, column {}", e.column())
        } else {
            said
        });
    }
    let short = if let Some(rest) = first.strip_prefix("unknown field ") {
        let key = rest.split(',').next().unwrap_or(rest);
        format!("unknown key {key}")
    } else if let Some(rest) = first.strip_prefix("missing field ") {
        format!("missing key {rest}")
    } else {
        first.to_owned()
    };
    let short = sanitize(&short, 200);
    // A value out of its range or of the wrong type in a file of the right shape (a negative
    // count, `3.0` for a count, a number written as text): a project, with a value to mend,
    // named by its key and place (in words, not Rust's type names).
    let key = || {
        key_before(text, line, e.column())
            .map(|k| format!("`{k}`: "))
            .unwrap_or_default()
    };
    let scalar = [
        "expected u8",
        "expected u32",
        "expected u64",
        "expected usize",
        "expected i32",
        "expected i64",
        "expected f32",
        "expected f64",
        "expected a string",
    ]
    .iter()
    .any(|k| first.contains(k));
    if first.starts_with("invalid value") || first.starts_with("invalid type") && scalar {
        let said = plain_type_words(&short);
        let key = key();
        return DocumentError::Invalid(if line > 0 {
            format!("{key}{said} at line {line}, column {}", e.column())
        } else {
            format!("{key}{said}")
        });
    }
    if first.starts_with("invalid type") && line > 0 {
        // A list or an object where the project has another kind of value: not a project
        // (as far as can be told), with the key and the words of a person.
        return DocumentError::Parse(format!(
            "{}{} at line {line}, column {}",
            key(),
            plain_type_words(&short),
            e.column()
        ));
    }
    if line > 0 {
        DocumentError::Parse(format!("{short} at line {line}"))
    } else {
        DocumentError::Invalid(short)
    }
}

/// serde's words for what a value should have been, as a user says them.
fn plain_type_words(message: &str) -> String {
    let words = [
        ("expected u32", "expected a whole number, 0 or more"),
        ("expected u64", "expected a whole number, 0 or more"),
        ("expected usize", "expected a whole number, 0 or more"),
        ("expected u8", "expected a whole number from 0 to 255"),
        ("expected i32", "expected a whole number"),
        ("expected i64", "expected a whole number"),
        ("expected f32", "expected a number"),
        ("expected f64", "expected a number"),
        ("floating point", "the number"),
        ("expected a sequence", "expected a list [ … ]"),
        ("expected a map", "expected an object { … }"),
    ];
    let mut said = words.iter().fold(message.to_owned(), |t, (rust, plain)| {
        t.replace(rust, plain)
    });
    // `expected internally tagged enum Weight`, `expected struct TrueCurve`, `expected
    // variant identifier`: Rust's names of the file's objects.
    for rust in [
        "expected internally tagged enum ",
        "expected struct ",
        "expected enum ",
    ] {
        if let Some(at) = said.find(rust) {
            let rest = &said[at + rust.len()..];
            let name_end = rest
                .find(|c: char| !c.is_alphanumeric())
                .unwrap_or(rest.len());
            said = format!(
                "{}expected an object {{ … }} as a saved project has there{}",
                &said[..at],
                &rest[name_end..]
            );
        }
    }
    said.replace(
        "expected variant identifier",
        "expected one of the names a saved project uses",
    )
}

/// The key whose value ends at `line`, `column` (1-based, as serde_json counts) of `text`:
/// the last `"key":` before that place, on its line or the lines before it.
fn key_before(text: &str, line: usize, column: usize) -> Option<String> {
    // Up to and with the character at the place.
    key_ending(text.get(..offset_of(text, line, column.saturating_add(1)))?)
}

/// The key of the value `before` ends with (or of the value that follows it, when it ends
/// with the colon): the last `"key":` of `before`.
fn key_ending(before: &str) -> Option<String> {
    let mut before = before.trim_end();
    // A string value may hold colons and quotes of its own: back over it first.
    if let Some(value) = before.strip_suffix('"') {
        let bytes = value.as_bytes();
        let open = (0..bytes.len()).rev().find(|&i| {
            let escapes = bytes[..i].iter().rev().take_while(|&&b| b == b'\\').count();
            bytes[i] == b'"' && escapes % 2 == 0
        })?;
        before = value[..open].trim_end();
    }
    // Back from the place: the last colon outside the value, the quoted key before it.
    let colon = before.rfind(':')?;
    let head = before[..colon].trim_end();
    let head = head.strip_suffix('"')?;
    let open = head.rfind('"')?;
    let key = &head[open + 1..];
    (!key.is_empty() && key.len() <= 64 && !key.contains(['{', '}', ',', ':']))
        .then(|| key.to_owned())
}

/// A preset file: a description, the project, and recipes for generated data. A preset of the
/// surface workspace may leave out the curves and the schemes: it gets the built-in example's.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PresetFile {
    /// One line for menus.
    pub description: String,
    /// The project (without the generated data).
    pub document: ProjectFile,
    /// Generate this curve's points from the noise settings.
    #[serde(default)]
    pub sample_curve: Option<usize>,
    /// Generate the control net.
    #[serde(default)]
    pub net: Option<NetRecipe>,
    /// Generate the control mesh.
    #[serde(default)]
    pub mesh: Option<MeshRecipe>,
}

impl PresetFile {
    /// Parses a preset file.
    pub fn from_json(text: &str) -> Result<Self, String> {
        Self::parse(text).map_err(|e| e.to_string())
    }

    fn parse(text: &str) -> Result<Self, serde_json::Error> {
        serde_json::from_str(text)
    }

    /// The project it describes, with its data generated and checked.
    pub fn into_project(self) -> Result<Project, String> {
        let mut file = self.document;
        if file.curves.is_empty() && file.schemes.is_empty() {
            let example = Document::example();
            file.curves = example.curves;
            file.schemes = example.schemes;
        }
        if let Some(ci) = self.sample_curve {
            let curves = file.curves.len();
            let curve = file
                .curves
                .get_mut(ci)
                .ok_or_else(|| format!("it has no curve {ci} (it has {curves})"))?;
            curve.points = checked_samples(&file.noise)?;
        }
        if let Some(recipe) = &self.net {
            file.surfaces.net = recipe.net()?;
        }
        if let Some(recipe) = &self.mesh {
            file.surfaces.mesh = Some(recipe.cage()?);
        }
        let mut project = Project::try_from(file)?;
        // A preset names its schemes by their settings ("M3 (WLS 1/d, 3-point, p = 1)"): a name
        // that no longer says them once they change (the legend, the exports' names) follows
        // them, as an automatic one does, until the user types one.
        for s in &mut project.document.schemes {
            s.renamed = false;
        }
        Ok(project)
    }
}

/// A size as people read it: `64 MiB`, `3.00 GiB`, `512 bytes`.
fn size_text(bytes: u64) -> String {
    const MIB: f64 = 1024.0 * 1024.0;
    let b = bytes as f64;
    if bytes < 1024 * 1024 {
        format!("{bytes} bytes")
    } else if b < 1024.0 * MIB {
        format!("{:.0} MiB", b / MIB)
    } else {
        format!("{:.2} GiB", b / (1024.0 * MIB))
    }
}

/// Why `path` cannot be read as a file, if it cannot: a folder, or a device or named pipe,
/// which reports no size and may never end (/dev/zero) or never start (a pipe without a
/// writer blocks the open itself). `None` for a regular file (or one that does not exist,
/// which opening it says).
pub fn not_a_file(path: &Path) -> Option<String> {
    let meta = std::fs::metadata(path).ok()?;
    if meta.is_dir() {
        Some(format!("{} is a folder", crate::files::shown_path(path)))
    } else if !meta.is_file() {
        Some(format!(
            "{} is not a regular file (a device, pipe or socket)",
            crate::files::shown_path(path)
        ))
    } else {
        None
    }
}

/// Reads a project file, or a preset file as the preset it describes.
pub fn open_project(path: &Path) -> Result<Project, FileError> {
    let meta = std::fs::metadata(path).map_err(io_err(path))?;
    if let Some(why) = not_a_file(path) {
        return Err(FileError::Other(why));
    }
    let too_large = |len: u64| {
        FileError::Other(format!(
            "{}: {} is too large for a project file (the limit is {})",
            crate::files::shown_path(path),
            size_text(len),
            size_text(MAX_PROJECT_BYTES),
        ))
    };
    if meta.len() > MAX_PROJECT_BYTES {
        return Err(too_large(meta.len()));
    }
    // The size read, not the size reported: a file may grow while it is read.
    let mut bytes = Vec::new();
    std::io::Read::read_to_end(
        &mut std::io::Read::take(
            std::fs::File::open(path).map_err(io_err(path))?,
            MAX_PROJECT_BYTES + 1,
        ),
        &mut bytes,
    )
    .map_err(io_err(path))?;
    if bytes.len() as u64 > MAX_PROJECT_BYTES {
        return Err(too_large(bytes.len() as u64));
    }
    let document_error = |source| FileError::Document {
        path: path.to_path_buf(),
        source,
    };
    let text = String::from_utf8(bytes)
        .map_err(|e| document_error(DocumentError::Parse(not_text(e.as_bytes()))))?;
    let text = text.strip_prefix('\u{feff}').unwrap_or(&text);
    match PresetFile::parse(text) {
        Ok(preset) => {
            return preset
                .into_project()
                .map_err(|m| document_error(DocumentError::Invalid(m)));
        }
        // A preset file that does not read: its own fault, not a project's.
        Err(e) if is_preset_shaped(text) => {
            return Err(document_error(explain_preset(text, &e)));
        }
        Err(_) => {}
    }
    // A refusal of text that is not JSON at all says so: a cut-short preset was otherwise
    // refused for the preset's keys, as a project. (Read as JSON only on this path: a file
    // that opens is parsed no more than before.)
    Project::from_json(text).map_err(|e| {
        match serde_json::from_str::<serde::de::IgnoredAny>(text) {
            Err(j) => document_error(DocumentError::Parse(not_json(text, &j))),
            Ok(_) => document_error(e),
        }
    })
}

/// Why bytes that are not UTF-8 are no project, naming the common kinds of file they are.
fn not_text(bytes: &[u8]) -> String {
    let kinds: [(&[u8], &str); 6] = [
        (b"\x89PNG", "a PNG image"),
        (b"\xff\xd8\xff", "a JPEG image"),
        (b"%PDF", "a PDF document"),
        (b"PK\x03\x04", "a zip archive"),
        (b"\x1f\x8b", "a gzip archive"),
        (b"\x7fELF", "a program"),
    ];
    match kinds.iter().find(|(magic, _)| bytes.starts_with(magic)) {
        Some((_, kind)) => format!("this is {kind}, not JSON text"),
        None => "this is not text (a project is JSON text)".to_owned(),
    }
}

/// Why text that does not parse as JSON is no project: empty, cut short, or where the JSON
/// goes wrong.
fn not_json(text: &str, e: &serde_json::Error) -> String {
    // The first lines that are not blank or a comment say what other file of ours this is.
    let mut lines = text
        .lines()
        .map(str::trim)
        .filter(|l| !l.is_empty() && !l.starts_with('#'));
    let first = lines.next();
    let second = lines.next();
    let fields = |l: &str| -> Vec<String> { l.split(',').map(|f| f.trim().to_owned()).collect() };
    let numbers = |l: &str| {
        let f = fields(l);
        (2..=3).contains(&f.len()) && f.iter().all(|f| f.parse::<f64>().is_ok())
    };
    // A header of two or three names (`x,y`), then numbers.
    let header = |l: &str| {
        let f = fields(l);
        (2..=3).contains(&f.len()) && f.iter().all(|f| !f.is_empty() && f.parse::<f64>().is_err())
    };
    let csv =
        first.is_some_and(numbers) || (first.is_some_and(header) && second.is_some_and(numbers));
    let svg = first.is_some_and(|l| l.starts_with("<?xml") || l.starts_with("<svg"));
    if text.trim().is_empty() {
        "the file is empty".to_owned()
    } else if first.is_some_and(wlsub_core::io::looks_like_obj) {
        "this is an OBJ file, not a project: File › Import mesh (OBJ) or Import net (OBJ quad \
         grid) reads a mesh or a grid"
            .to_owned()
    } else if svg {
        "this is an SVG file, not a project: File › Import SVG path reads its path".to_owned()
    } else if csv {
        "these are CSV points, not a project: File › Import points (CSV) or Import net (CSV) \
         reads them"
            .to_owned()
    } else if e.is_eof() {
        format!(
            "the file ends in the middle of its JSON (line {}): it was cut short",
            e.line()
        )
    } else {
        // serde_json's message ends with the place, which this one starts with.
        let message = e.to_string();
        let what = message
            .rsplit_once(" at line ")
            .map_or(message.as_str(), |(what, _)| what);
        format!(
            "not valid JSON at line {}, column {}: {}",
            e.line(),
            e.column(),
            sanitize(what, 200)
        )
    }
}

/// Whether `text` is a JSON object with a preset file's two keys.
fn is_preset_shaped(text: &str) -> bool {
    serde_json::from_str::<serde_json::Value>(text).is_ok_and(|v| {
        v.as_object()
            .is_some_and(|map| map.contains_key("document") && map.contains_key("description"))
    })
}

/// Writes a project file atomically.
pub fn save_project(path: &Path, project: &Project) -> Result<(), FileError> {
    let json = project.to_json();
    // What could not be opened again is not written (the work stays in the editor).
    if json.len() as u64 > MAX_PROJECT_BYTES {
        return Err(FileError::Other(format!(
            "{}: the project is {} as JSON, more than the {} a project file may be; export \
             its largest curves or net as CSV and remove them, then save",
            crate::files::shown_path(path),
            size_text(json.len() as u64),
            size_text(MAX_PROJECT_BYTES)
        )));
    }
    write_atomic(path, |w| w.write_all(json.as_bytes())).map_err(io_err(path))
}

/// The kinds of file besides projects that the editor starts a new project from.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum StartFile {
    /// An OBJ polygon mesh: the surface workspace's control.
    Obj,
    /// CSV points: a curve's control polygon (two columns) or a control net (three).
    Csv,
    /// An SVG path: a curve's control polygon.
    Svg,
}

/// The extensions of point files: CSV, and the same points by other names (tab-separated,
/// gnuplot's and `numpy.savetxt`'s text, point clouds), whose separators the CSV reader takes.
pub const POINT_FILES: &[&str] = &["csv", "tsv", "txt", "dat", "xyz"];

impl StartFile {
    /// The kind of `path` by its extension (any case), or `None` for a project.
    pub fn of(path: &Path) -> Option<StartFile> {
        let ext = path.extension()?.to_str()?.to_ascii_lowercase();
        match ext.as_str() {
            "obj" => Some(StartFile::Obj),
            e if POINT_FILES.contains(&e) => Some(StartFile::Csv),
            "svg" => Some(StartFile::Svg),
            _ => None,
        }
    }
}

/// The number of coordinates (2 or 3) of the points of a CSV file.
pub fn csv_dimension(path: &Path) -> Result<usize, FileError> {
    let file = std::fs::File::open(path).map_err(io_err(path))?;
    let table = core_io::read_points_csv(file).map_err(|e| FileError::Csv {
        path: path.to_path_buf(),
        message: e.to_string(),
    })?;
    Ok(table.dimension)
}

/// Reads control points from CSV (2 or 3 numbers a line; `z` is dropped). Returns the points
/// and a note when something was dropped.
pub fn import_csv(path: &Path) -> Result<(Vec<[f64; 2]>, Option<String>), FileError> {
    let file = std::fs::File::open(path).map_err(io_err(path))?;
    let table = core_io::read_points_csv(file).map_err(|e| FileError::Csv {
        path: path.to_path_buf(),
        message: e.to_string(),
    })?;
    if table.points.len() > MAX_CONTROL_POINTS {
        return Err(FileError::Csv {
            path: path.to_path_buf(),
            message: format!(
                "{} points, more than the limit of {}",
                table.points.len(),
                MAX_CONTROL_POINTS
            ),
        });
    }
    let note = (table.dimension == 3).then(|| "the z coordinates were dropped".to_owned());
    Ok((table.points_2d(), note))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn temp_dir(name: &str) -> PathBuf {
        let dir = std::env::temp_dir().join(format!("wlsub-studio-{name}-{}", std::process::id()));
        let _ = std::fs::create_dir_all(&dir);
        dir
    }

    fn open_text(text: &str) -> String {
        match Project::from_json(text) {
            Ok(_) => "opened".to_owned(),
            Err(e) => e.to_string(),
        }
    }

    #[test]
    fn point_files_by_any_of_their_names_start_a_curve_or_net() {
        for name in ["a.csv", "b.TSV", "c.txt", "d.dat", "e.xyz"] {
            assert_eq!(
                StartFile::of(Path::new(name)),
                Some(StartFile::Csv),
                "{name}"
            );
        }
        assert_eq!(StartFile::of(Path::new("m.Obj")), Some(StartFile::Obj));
        assert_eq!(StartFile::of(Path::new("p.svg")), Some(StartFile::Svg));
        assert_eq!(StartFile::of(Path::new("project.json")), None);
    }

    #[test]
    fn project_round_trip_and_malformed_file() {
        let dir = temp_dir("files");
        let path = dir.join("p.json");
        let project = Project::new(Document::example(), Workspace::Surfaces);
        save_project(&path, &project).expect("save");
        assert_eq!(open_project(&path).expect("open"), project);
        std::fs::write(&path, "{ not json").expect("write");
        let e = open_project(&path)
            .err()
            .map(|e| e.to_string())
            .unwrap_or_default();
        assert!(e.contains("not a wlsub project"), "{e}");
        let _ = std::fs::remove_dir_all(&dir);
    }

    /// A value that does not fit its key in a file that is a project is named as such, not
    /// as "not valid JSON" or "not a wlsub project": an angle past single precision, a
    /// negative count.
    #[test]
    fn values_out_of_range_are_a_project_to_mend() {
        let project = Project::new(Document::example(), Workspace::Surfaces);
        // The refusal of the example's project with `key` of its JSON set to `value`.
        let refusal = |key: &[&str], value: serde_json::Value| {
            let mut v: serde_json::Value = serde_json::from_str(&project.to_json()).expect("json");
            let mut at = &mut v;
            for k in key {
                at = match k.parse::<usize>() {
                    Ok(i) => &mut at[i],
                    Err(_) => &mut at[*k],
                };
            }
            *at = value;
            let text = serde_json::to_string_pretty(&v).expect("json");
            Project::from_json(&text)
                .err()
                .map(|e| e.to_string())
                .unwrap_or_default()
        };
        let e = refusal(
            &["camera_3d"],
            serde_json::json!({
                "target": [0.0, 0.0, 0.0], "distance": 5.0, "yaw": 1e300, "pitch": 0.3
            }),
        );
        assert!(
            e.starts_with("the project cannot be used: the number at line")
                && e.ends_with("is out of range for its key"),
            "{e}"
        );
        let e = refusal(&["schemes", "0", "levels"], serde_json::json!(-1));
        assert!(
            e.starts_with("the project cannot be used: `levels`: invalid value: integer `-1`, expected a whole number, 0 or more at line"),
            "{e}"
        );
        // Values of the wrong type (what scripts writing JSON from floats or text produce):
        // named by their key, in words, with the line and column.
        let e = refusal(&["schemes", "0", "levels"], serde_json::json!(3.0));
        assert!(
            e.starts_with("the project cannot be used: `levels`: invalid type: the number `3.0`, expected a whole number, 0 or more at line")
                && e.contains(", column "),
            "{e}"
        );
        let e = refusal(&["schemes", "0", "params", "nu"], serde_json::json!("2"));
        assert!(
            e.starts_with("the project cannot be used: `nu`: invalid type: string \"2\", expected a whole number, 0 or more"),
            "{e}"
        );
        for rust in ["usize", "u32", "enum", "struct"] {
            assert!(!e.contains(rust), "{e}");
        }
        // A string value with colons of its own is passed over to find its key.
        let e = refusal(
            &["schemes", "0", "params", "weight"],
            serde_json::json!("gaussian: 1"),
        );
        assert!(
            e.contains("`weight`: invalid type: string \"gaussian: 1\", expected an object"),
            "{e}"
        );
        // A misspelt value names its key and the values it may take.
        let e = refusal(
            &["schemes", "0", "params", "window"],
            serde_json::json!("odds"),
        );
        assert!(
            e.starts_with("the project cannot be used: `window`: unknown value `odds` (expected `odd` or `even`) at line"),
            "{e}"
        );
        // Another kind of value where a name goes (serde says "expected value" of valid JSON):
        // its key, what it is, and the names the key takes.
        for (value, what) in [
            (serde_json::json!(3), "a number"),
            (serde_json::Value::Null, "null"),
            (serde_json::json!(["odd"]), "a list"),
        ] {
            let e = refusal(&["schemes", "0", "params", "window"], value);
            assert!(
                e.starts_with(&format!(
                    "the project cannot be used: `window`: {what} where a name in quotes goes \
                     (expected `odd` or `even`) at line"
                )),
                "{e}"
            );
        }
        // A misspelt key of a scheme's parameters is refused, not left for its default.
        let e = refusal(&["schemes", "0", "params", "nuu"], serde_json::json!(2));
        assert!(e.contains("unknown key `nuu`"), "{e}");
        let e = refusal(
            &["surfaces", "schemes", "0", "params", "curve", "degre"],
            serde_json::json!(2),
        );
        assert!(e.contains("unknown key `degre`"), "{e}");
    }

    /// What the editor saves it opens again: a project of 300 000 points, whose indented JSON
    /// would be about twice its compact form, is written compact and reads back the same.
    #[test]
    fn a_large_project_is_written_compact_and_opens_again() {
        let dir = temp_dir("large");
        let path = dir.join("large.json");
        let mut document = Document::example();
        let curve = document.curves[0].clone();
        document.curves = (0..3)
            .map(|k| {
                let mut c = curve.clone();
                c.points = (0..100_000)
                    .map(|i| {
                        let t = i as f64 * 0.000_062_831_853_071_795_86;
                        [
                            (1.0 + k as f64) * t.cos() / 3.0,
                            (1.0 + k as f64) * t.sin() / 7.0,
                        ]
                    })
                    .collect();
                c
            })
            .collect();
        for s in &mut document.schemes {
            s.levels = 1;
        }
        let project = Project::new(document, Workspace::Curves);
        let indented = serde_json::to_string_pretty(&project).expect("json").len();
        assert!(indented > MAX_INDENTED_BYTES, "{indented}");
        save_project(&path, &project).expect("save");
        let written = std::fs::metadata(&path).expect("meta").len();
        assert!(
            written * 10 < indented as u64 * 6,
            "{written} of {indented}"
        );
        assert_eq!(open_project(&path).expect("open"), project);
        let _ = std::fs::remove_dir_all(&dir);
    }

    proptest::proptest! {
        /// Finding the key of a faulty value reads any text at any place without a panic,
        /// and names only what was quoted before a colon.
        #[test]
        fn the_key_before_any_place_of_any_text(
            text in "[\"a-z:\\\\ ,{}\n]{0,60}",
            line in 0usize..6,
            column in 0usize..80,
        ) {
            if let Some(key) = key_before(&text, line, column) {
                proptest::prop_assert!(text.contains(&format!("\"{key}\"")), "{key}");
            }
        }
    }

    /// A preset file with a fault names the fault, whichever key it is in.
    #[test]
    fn broken_preset_files_say_what_is_wrong() {
        let dir = temp_dir("presets");
        let cube = include_str!("../../../../assets/presets/cube.json");
        for (from, to, want) in [
            (
                "\"kind\": \"cube\"",
                "\"kind\": \"sphere\"",
                "`kind`: unknown value `sphere` (one of `cube`, `tetrahedron`,",
            ),
            (
                "\"levels\": 3",
                "\"levels\": -3",
                "invalid value: integer `-3`",
            ),
            (
                "\"visible\": true",
                "\"visibel\": true",
                "unknown key `visibel` at line",
            ),
            (
                "\"kind\": \"uniform\"",
                "\"kind\": \"gaussian\", \"sigma\": \"1\"",
                "`sigma`: invalid type: string \"1\", expected a number at line",
            ),
        ] {
            assert!(cube.contains(from), "{from}");
            let path = dir.join("broken.json");
            std::fs::write(&path, cube.replacen(from, to, 1)).expect("write");
            let e = open_project(&path).expect_err("broken").to_string();
            assert!(
                e.contains(want) && !e.contains("open it as a preset"),
                "{e}"
            );
            for rust in ["variant", "field", "f64", "u32", "enum"] {
                assert!(!e.contains(rust), "{e}");
            }
        }
        let _ = std::fs::remove_dir_all(&dir);
    }

    /// A preset's sample count is checked before its samples are made: 10⁹ or 2⁶⁴ − 1 of them
    /// would abort the editor (and its unsaved work) allocating them.
    #[test]
    fn a_preset_asking_for_absurd_sample_counts_is_refused_before_making_them() {
        let dir = temp_dir("absurd-samples");
        let preset = include_str!("../../../../assets/presets/fig2a-noisy.json");
        let count = "\"count\": 41";
        assert!(preset.contains(count));
        for absurd in ["1000000000", "18446744073709551615", "2"] {
            let path = dir.join("many.json");
            let text = preset.replacen(count, &format!("\"count\": {absurd}"), 1);
            std::fs::write(&path, text).expect("write");
            let e = open_project(&path).expect_err("refused").to_string();
            assert!(
                e.contains(&format!(
                    "the sample count must be between 3 and 100000, got {absurd}"
                )),
                "{e}"
            );
        }
        let _ = std::fs::remove_dir_all(&dir);
    }

    #[test]
    fn what_is_not_a_project_says_so() {
        assert!(open_text("[]").contains("an array"), "{}", open_text("[]"));
        // The data files as they come, opened as projects: a comment, a header, then points;
        // an SVG drawing.
        let dir = temp_dir("not-projects");
        let open_file = |name: &str, text: &str| {
            let path = dir.join(name);
            std::fs::write(&path, text).expect("write");
            open_project(&path)
                .err()
                .map(|e| e.to_string())
                .unwrap_or_default()
        };
        for csv in [
            include_str!("../../../../assets/data/alpha30.csv"),
            "x,y\n0,1\n2,3\n",
            "0,1\n2,3\n",
        ] {
            let e = open_file("points.json", csv);
            assert!(e.contains("these are CSV points"), "{e}");
        }
        let svg = "<?xml version=\"1.0\"?>\n<svg xmlns=\"http://www.w3.org/2000/svg\"></svg>\n";
        let e = open_file("drawing.json", svg);
        assert!(e.contains("this is an SVG file"), "{e}");
        let _ = std::fs::remove_dir_all(&dir);
        assert!(open_text("{}").contains("`version`"), "{}", open_text("{}"));
        let refined = r#"{"kind": "curve", "points": [[0, 0]]}"#;
        assert!(
            open_text(refined).contains("wlsub refine"),
            "{}",
            open_text(refined)
        );
        let mut json = Project::new(Document::example(), Workspace::Curves).to_json();
        json = json.replacen("\"schemes\"", "\"scheme\"", 1);
        let e = open_text(&json);
        assert!(e.contains("unknown key `scheme` at line"), "{e}");
        let newer = Project::new(Document::example(), Workspace::Curves)
            .to_json()
            .replacen(
                &format!("\"version\": {FORMAT_VERSION}"),
                "\"version\": 99",
                1,
            );
        assert!(
            open_text(&newer).contains("newer wlsub"),
            "{}",
            open_text(&newer)
        );
        // A newer format with a key this one does not know is still told to be newer.
        let with_key = newer.replacen('{', "{\n  \"new_feature\": [1, 2],", 1);
        let e = open_text(&with_key);
        assert!(
            e.contains("written by a newer wlsub (format version 99"),
            "{e}"
        );
        // The same key in this version's file is an unknown key.
        let this = Project::new(Document::example(), Workspace::Curves)
            .to_json()
            .replacen('{', "{\n  \"new_feature\": [1, 2],", 1);
        assert!(
            open_text(&this).contains("unknown key `new_feature`"),
            "{}",
            open_text(&this)
        );
        let typo = Project::new(Document::example(), Workspace::Curves)
            .to_json()
            .replacen("\"control_polygon\"", "\"control_polgon\"", 1);
        assert!(
            open_text(&typo).contains("unknown key `control_polgon`"),
            "{}",
            open_text(&typo)
        );
    }

    #[test]
    fn a_version_1_file_without_format_still_opens() {
        let json = Project::new(Document::example(), Workspace::Curves)
            .to_json()
            .replacen(&format!("  \"format\": \"{PROJECT_FORMAT}\",\n"), "", 1)
            .replacen(
                &format!("\"version\": {FORMAT_VERSION}"),
                "\"version\": 1",
                1,
            );
        assert!(!json.contains("\"format\""), "{json}");
        assert_eq!(open_text(&json), "opened");
    }

    #[test]
    fn surface_names_of_earlier_releases_become_names_that_follow_the_settings() {
        let mut doc = Document::example();
        doc.surfaces.schemes[1].name = "WLS surface (inverse distance, total degree 1)".to_owned();
        doc.surfaces.schemes[0].name = "my fit".to_owned();
        let json = Project::new(doc, Workspace::Surfaces).to_json();
        let read = Project::from_json(&json).expect("parse").document;
        assert_eq!(read.surfaces.schemes[0].name, "my fit");
        assert_eq!(
            read.surfaces.schemes[1].name,
            "WLS surface (inverse distance, 3×3, total degree 1)"
        );
    }

    #[test]
    fn a_mesh_project_round_trips_and_version_2_files_still_open() {
        // A net project writes no mesh key, so it reads as version 2 as well.
        let net = Project::new(Document::example(), Workspace::Surfaces).to_json();
        assert!(!net.contains("\"mesh\""), "{net}");
        let v2 = net.replacen(
            &format!("\"version\": {FORMAT_VERSION}"),
            "\"version\": 2",
            1,
        );
        assert_eq!(open_text(&v2), "opened");
        let mut doc = Document::example();
        doc.surfaces.mesh = Some(MeshRecipe::PentagonalPrism.cage().expect("prism"));
        let json = Project::new(doc.clone(), Workspace::Surfaces).to_json();
        assert_eq!(Project::from_json(&json).expect("parse").document, doc);
        // A face that names a vertex the mesh does not have: one line saying so.
        let broken = json.replacen("[\n          4,", "[\n          40,", 1);
        assert_ne!(broken, json);
        let message = open_text(&broken);
        assert!(message.contains("control mesh"), "{message}");
        assert_eq!(message.lines().count(), 1);
    }
}
