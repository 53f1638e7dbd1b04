//! Keyboard focus on an X server without a window manager.
//!
//! On X11 a window manager gives a window the keyboard when it is clicked. Without one (a bare
//! Xvfb, a kiosk, a minimal remote session) the X server's focus stays `PointerRoot`, and winit
//! hands keys only to a window that was given the focus, so every shortcut and every text field
//! (the built-in file dialog's name field among them) would be dead. When the pointer is over the
//! editor's unfocused window (the top one under it, not one it covers) and the X focus belongs
//! to no window at all, or no window manager runs and another window has it, the editor takes
//! it, as a window manager would, and gives it back (to `PointerRoot`) when the pointer leaves or
//! another window covers it, so that the other windows of such a session get their keys as
//! before: the keys follow the pointer (an editor covered by another kept them, and Ctrl+A,
//! Delete deleted its points unseen). With a window manager (one that names itself on the root
//! window) the editor never takes the focus from anyone.

use std::time::{Duration, Instant};

/// How often an unfocused, hovered window asks the X server who has the focus.
const RETRY: Duration = Duration::from_millis(300);

/// The editor's X window and a connection to its server, when it runs on X11.
pub(super) struct BareXFocus {
    #[cfg(target_os = "linux")]
    x: Option<linux::XWindow>,
    last_try: Option<Instant>,
    /// The editor holds the focus it took.
    #[cfg(target_os = "linux")]
    taken: bool,
}

impl BareXFocus {
    /// For the window eframe made (nothing to do unless it is an X11 window).
    pub(super) fn new(cc: &eframe::CreationContext<'_>) -> Self {
        #[cfg(not(target_os = "linux"))]
        let _ = cc;
        BareXFocus {
            #[cfg(target_os = "linux")]
            x: linux::XWindow::of(cc),
            last_try: None,
            #[cfg(target_os = "linux")]
            taken: false,
        }
    }

    /// Called once a frame: takes the keyboard focus if the window lacks it while the pointer
    /// is over it and no window has it; gives back what it took when the pointer has left.
    pub(super) fn frame(&mut self, ctx: &egui::Context) {
        let (unfocused, hovered) = ctx.input(|i| {
            (
                i.viewport().focused == Some(false),
                i.pointer.hover_pos().is_some(),
            )
        });
        // Taken, but the window has lost the focus since: a window that covered this one took
        // it and, closed, left it to `PointerRoot` (a covered window draws no frames to see
        // it covered and give the focus back). Taken again below if it is free.
        #[cfg(target_os = "linux")]
        if self.taken
            && unfocused
            && self.last_try.is_none_or(|t| t.elapsed() >= RETRY)
            && self
                .x
                .as_ref()
                .is_some_and(|x| x.holds_focus().is_ok_and(|held| !held))
        {
            self.taken = false;
            self.last_try = None;
        }
        #[cfg(target_os = "linux")]
        if self.taken {
            // Given back when the pointer has left, or when another window covers this one
            // under it (no window manager raises or lowers: egui still sees the pointer over a
            // covered window, whose keys Ctrl+A and Delete would then go to unseen).
            let covered = || {
                self.last_try.is_none_or(|t| t.elapsed() >= RETRY)
                    && self
                        .x
                        .as_ref()
                        .is_some_and(|x| x.pointer_is_over().is_ok_and(|over| !over))
            };
            if !hovered || covered() {
                self.taken = false;
                if let Some(x) = &self.x
                    && x.give_back().is_err()
                {
                    self.x = None;
                }
                return;
            }
            if self.last_try.is_none_or(|t| t.elapsed() >= RETRY) {
                self.last_try = Some(Instant::now());
            }
            // Frames to look again, even idle and covered (a covered window gets no events).
            if self.x.as_ref().is_some_and(|x| !x.managed) {
                ctx.request_repaint_after(RETRY);
            }
            return;
        }
        if !(unfocused && hovered) {
            return;
        }
        // Asked again until the focus is free (another editor gives it back when covered).
        #[cfg(target_os = "linux")]
        if self.x.as_ref().is_some_and(|x| !x.managed) {
            ctx.request_repaint_after(RETRY);
        }
        if self.last_try.is_some_and(|t| t.elapsed() < RETRY) {
            return;
        }
        self.last_try = Some(Instant::now());
        #[cfg(target_os = "linux")]
        if let Some(x) = &self.x {
            match x.take_if_unowned() {
                Ok(taken) => self.taken = taken,
                // The server went away or refused: leave focus to whoever manages it.
                Err(_) => self.x = None,
            }
        }
    }
}

#[cfg(target_os = "linux")]
mod linux {
    use raw_window_handle::{HasWindowHandle, RawWindowHandle};
    use x11rb::connection::Connection;
    use x11rb::protocol::xproto::{AtomEnum, ConnectionExt, InputFocus};
    use x11rb::rust_connection::RustConnection;

    /// The focus value `PointerRoot` (keys go to the window under the pointer).
    const POINTER_ROOT: u32 = 1;

    pub(super) struct XWindow {
        conn: RustConnection,
        window: u32,
        root: u32,
        /// A window manager runs (read once: it manages the session's focus).
        pub(super) managed: bool,
    }

    /// Whether a window manager runs on the display of `conn` (it names itself on the root
    /// window, EWMH's `_NET_SUPPORTING_WM_CHECK`).
    fn window_manager(
        conn: &RustConnection,
        root: u32,
    ) -> Result<bool, Box<dyn std::error::Error>> {
        let atom = conn
            .intern_atom(true, b"_NET_SUPPORTING_WM_CHECK")?
            .reply()?
            .atom;
        if atom == x11rb::NONE {
            return Ok(false);
        }
        let value = conn
            .get_property(false, root, atom, AtomEnum::WINDOW, 0, 1)?
            .reply()?;
        Ok(value.value_len > 0)
    }

    impl XWindow {
        /// The X11 window of the editor and a connection to its display, if it has one.
        pub(super) fn of(cc: &eframe::CreationContext<'_>) -> Option<Self> {
            let window = match cc.window_handle().ok()?.as_raw() {
                RawWindowHandle::Xlib(h) => u32::try_from(h.window).ok()?,
                RawWindowHandle::Xcb(h) => h.window.get(),
                _ => return None,
            };
            let (conn, screen) = x11rb::connect(None).ok()?;
            let root = conn.setup().roots.get(screen)?.root;
            let managed = window_manager(&conn, root).unwrap_or(true);
            Some(XWindow {
                conn,
                window,
                root,
                managed,
            })
        }

        /// Whether the top-level window under the pointer is this one (not one that covers it).
        pub(super) fn pointer_is_over(&self) -> Result<bool, Box<dyn std::error::Error>> {
            let reply = self.conn.query_pointer(self.root)?.reply()?;
            Ok(reply.child == self.window)
        }

        /// Gives the window the focus if it is the window under the pointer and no window has
        /// the focus, or (no window manager running) another window has it: without a window
        /// manager the keys follow the pointer, as X's `PointerRoot` has them, and an editor
        /// covered by this one must not keep them (Ctrl+A and Delete went to it unseen).
        /// `Ok(true)` if it took it, or holds it already without a window manager.
        pub(super) fn take_if_unowned(&self) -> Result<bool, Box<dyn std::error::Error>> {
            let focus = self.conn.get_input_focus()?.reply()?.focus;
            if !self.pointer_is_over()? {
                return Ok(false);
            }
            if focus == self.window {
                // Held already (set by another client): held as taken without a window
                // manager, to give back when the pointer leaves.
                return Ok(!self.managed);
            }
            let free = focus == x11rb::NONE || focus == POINTER_ROOT;
            if !free && self.managed {
                return Ok(false);
            }
            self.conn
                .set_input_focus(InputFocus::POINTER_ROOT, self.window, x11rb::CURRENT_TIME)?
                .check()?;
            self.conn.flush()?;
            Ok(true)
        }

        /// Whether the X focus is this window.
        pub(super) fn holds_focus(&self) -> Result<bool, Box<dyn std::error::Error>> {
            Ok(self.conn.get_input_focus()?.reply()?.focus == self.window)
        }

        /// Returns the focus to `PointerRoot` if the window still has it (nobody else took it).
        pub(super) fn give_back(&self) -> Result<(), Box<dyn std::error::Error>> {
            if self.conn.get_input_focus()?.reply()?.focus == self.window {
                self.conn
                    .set_input_focus(InputFocus::POINTER_ROOT, POINTER_ROOT, x11rb::CURRENT_TIME)?
                    .check()?;
                self.conn.flush()?;
            }
            Ok(())
        }
    }
}
