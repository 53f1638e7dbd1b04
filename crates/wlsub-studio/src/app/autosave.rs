//! The autosave of unsaved work: written once the changes have rested a few seconds (or, while
//! they go on, once the document has differed from the file for the configured interval),
//! removed when the work is saved or undone back to the saved state.

use std::time::Duration;

use crate::files;

use super::StudioApp;

impl StudioApp {
    /// Writes the document to this editor's autosave file now and records that it holds this
    /// revision; the reason when there is no file or it cannot be written.
    pub(super) fn write_autosave_now(&mut self) -> Result<(), String> {
        let path = self
            .autosave
            .path
            .clone()
            .ok_or_else(|| "this editor has no autosave folder".to_owned())?;
        let named_after = self
            .name_hint
            .clone()
            .filter(|_| self.project_path.is_none())
            .map(|name| files::NamedAfter {
                name,
                folder: self
                    .hint_folder
                    .as_deref()
                    .and_then(std::path::Path::to_str)
                    .map(str::to_owned),
            });
        files::write_autosave_named(
            &path,
            &self.project(),
            self.project_path.as_deref(),
            self.disk,
            named_after,
        )
        .map_err(|e| e.to_string())?;
        self.autosave.written_revision = self.editor.revision();
        self.autosave.dirty_since = None;
        Ok(())
    }

    /// Writes unsaved work to the autosave file once it has rested [`super::AUTOSAVE_QUIET`] or
    /// waited the interval, and schedules the frame that will do it.
    pub(super) fn autosave_tick(&mut self, ctx: &egui::Context, now: f64) {
        let Some(path) = self.autosave.path.clone() else {
            return;
        };
        let revision = self.editor.revision();
        if !self.editor.is_modified() {
            if self.autosave.written_revision != revision {
                files::remove_autosave(&path);
                self.autosave.written_revision = revision;
            }
            self.autosave.dirty_since = None;
            return;
        }
        if self.autosave.written_revision == revision {
            return;
        }
        let since = *self.autosave.dirty_since.get_or_insert(now);
        let changed = match self.autosave.last_change {
            Some((r, at)) if r == revision => at,
            _ => {
                self.autosave.last_change = Some((revision, now));
                now
            }
        };
        let due = (since + self.config.autosave_interval.as_secs_f64())
            .min(changed + self.config.autosave_quiet.as_secs_f64());
        if now < due {
            ctx.request_repaint_after(Duration::from_secs_f64(due - now));
            return;
        }
        match self.write_autosave_now() {
            Err(e) => {
                self.set_status(format!("Autosave failed: {e}"), true);
                self.autosave.dirty_since = Some(now);
            }
            // A failure still shown is over: say so rather than leave it up.
            Ok(()) => {
                if self
                    .status
                    .as_ref()
                    .is_some_and(|s| s.error && s.text.starts_with("Autosave failed"))
                {
                    self.set_status("Autosave works again", false);
                }
            }
        }
    }

    /// Seconds on the editor's clock: egui's input time while the window is shown (so a test's
    /// steps move it), carried on by the wall clock while egui's time stands still (the window
    /// covered or minimised, when only [`eframe::App::logic`] runs).
    pub(super) fn clock(&mut self, ctx: &egui::Context) -> f64 {
        let input = ctx.input(|i| i.time);
        match self.autosave.clock {
            Some((last, at)) if last == input => last + at.elapsed().as_secs_f64(),
            _ => {
                self.autosave.clock = Some((input, std::time::Instant::now()));
                input
            }
        }
    }

    /// The system asked the editor to end (logout, shutdown, `kill`): unsaved work is
    /// autosaved now, whatever the interval, and the window closes without asking (nobody may
    /// be there to answer). The next start offers the work for recovery.
    pub(super) fn end_on_request(&mut self, ctx: &egui::Context) {
        if self.editor.is_modified()
            && self.autosave.path.is_some()
            && self.autosave.written_revision != self.editor.revision()
            && let Err(e) = self.write_autosave_now()
        {
            eprintln!("wlsub: the unsaved work could not be autosaved: {e}");
        }
        self.allow_close = true;
        ctx.send_viewport_cmd(egui::ViewportCommand::Close);
    }

    /// The flag that asks the editor to end at its next frame (what a termination signal sets).
    pub fn termination_flag(&self) -> std::sync::Arc<std::sync::atomic::AtomicBool> {
        self.terminate.clone()
    }

    /// Where the editor puts why its `--screenshot` PNG could not be written, to be read
    /// once the window is closed.
    pub fn report_screenshot_failure_to(
        &mut self,
        slot: std::sync::Arc<std::sync::Mutex<Option<String>>>,
    ) {
        self.screenshot_failure = slot;
    }

    /// Whether the editor is closing without asking (it was asked to end).
    pub fn is_closing(&self) -> bool {
        self.allow_close
    }
}

impl Drop for StudioApp {
    /// A panic that ends the editor (the display's connection lost under the window system's
    /// event loop, or a bug) unwinds through here: the unsaved work is autosaved then, whatever
    /// the interval, so that the next start offers it.
    fn drop(&mut self) {
        if !std::thread::panicking()
            || !self.editor.is_modified()
            || self.autosave.written_revision == self.editor.revision()
        {
            return;
        }
        let Some(path) = self.autosave.path.clone() else {
            eprintln!("wlsub: the editor stopped unexpectedly, and it has no autosave folder");
            return;
        };
        match self.write_autosave_now() {
            Ok(()) => eprintln!(
                "wlsub: the editor stopped unexpectedly; its unsaved work is autosaved in {} \
                 and will be offered at the next start",
                crate::files::shown_path(&path)
            ),
            Err(e) => eprintln!(
                "wlsub: the editor stopped unexpectedly, and its unsaved work could not be \
                 autosaved: {e}"
            ),
        }
    }
}
