//! Keyboard focus on an X server without a window manager.
//!
//! On X11 a window manager gives a window the keyboard when it is clicked. Without one (a bare
//! Xvfb, a kiosk, a minimal remote session) the X server's focus stays `PointerRoot`, and winit
//! hands keys only to a window that was given the focus, so every shortcut and every text field
//! (the built-in file dialog's name field among them) would be dead. When the pointer is over the
//! editor's unfocused window and the X focus belongs to no window at all, the editor takes it,
//! as a window manager would, and gives it back (to `PointerRoot`) when the pointer leaves, so
//! that the other windows of such a session get their keys as before. With a window manager the
//! focus always belongs to some window, so the editor never takes it from anyone.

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
        #[cfg(target_os = "linux")]
        if self.taken && !hovered {
            self.taken = false;
            if let Some(x) = &self.x
                && x.give_back().is_err()
            {
                self.x = None;
            }
            return;
        }
        if !(unfocused && hovered) || self.last_try.is_some_and(|t| t.elapsed() < RETRY) {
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
    use x11rb::protocol::xproto::{ConnectionExt, InputFocus};
    use x11rb::rust_connection::RustConnection;

    /// The focus value `PointerRoot` (keys go to the window under the pointer).
    const POINTER_ROOT: u32 = 1;

    pub(super) struct XWindow {
        conn: RustConnection,
        window: u32,
    }

    impl XWindow {
        /// The X11 window of the editor and a connection to its display, if it has one.
        pub(super) fn of(cc: &eframe::CreationContext<'_>) -> Option<Self> {
            let window = match cc.window_handle().ok()?.as_raw() {
                RawWindowHandle::Xlib(h) => u32::try_from(h.window).ok()?,
                RawWindowHandle::Xcb(h) => h.window.get(),
                _ => return None,
            };
            let (conn, _) = x11rb::connect(None).ok()?;
            Some(XWindow { conn, window })
        }

        /// Gives the window the focus if no window has it; `Ok(true)` if it did.
        pub(super) fn take_if_unowned(&self) -> Result<bool, Box<dyn std::error::Error>> {
            let focus = self.conn.get_input_focus()?.reply()?.focus;
            if focus != x11rb::NONE && focus != POINTER_ROOT {
                return Ok(false);
            }
            self.conn
                .set_input_focus(InputFocus::POINTER_ROOT, self.window, x11rb::CURRENT_TIME)?
                .check()?;
            self.conn.flush()?;
            Ok(true)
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
