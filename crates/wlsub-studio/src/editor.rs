//! The one place where commands change the document: [`Editor`] applies them and keeps the
//! undo history.
//!
//! A single command is one undo step. A gesture (dragging points, scrubbing a slider) is one
//! step too: [`Editor::begin_gesture`] takes a snapshot, the commands of the gesture change the
//! document live, and [`Editor::end_gesture`] records the snapshot once.

use crate::document::{Command, CommandError, Document};

/// How many undo steps are kept.
pub const UNDO_LIMIT: usize = 200;

/// The document with its undo and redo stacks.
#[derive(Clone, Debug)]
pub struct Editor {
    document: Document,
    undo: Vec<Document>,
    redo: Vec<Document>,
    gesture: Option<Document>,
    revision: u64,
    saved_revision: u64,
    /// The document as last saved or opened (None when it is not saved anywhere), so that
    /// undoing back to it makes it saved again.
    saved: Option<Document>,
    /// What the last undo step was, when a command of the same kind joins it (see
    /// [`Merge`]).
    last: Option<Merge>,
}

/// Commands that a run of the same one joins into one undo step: a colour picked by dragging
/// in the colour square sets the colour at every frame of the drag, and the run is one choice.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Merge {
    /// The colour of curve scheme `0`.
    CurveColor(usize),
    /// The colour of surface scheme `0` (a surface scheme's setting that changes it alone).
    SurfaceColor(usize),
}

impl Merge {
    fn of(command: &Command, document: &Document) -> Option<Merge> {
        match command {
            Command::SetSchemeColor { scheme, .. } => Some(Merge::CurveColor(*scheme)),
            Command::SetSurfaceScheme { scheme, value } => {
                let now = document.surfaces.schemes.get(*scheme)?;
                let colour_only = crate::document::ComparedSurfaceScheme {
                    color: value.color,
                    ..now.clone()
                } == *value;
                colour_only.then_some(Merge::SurfaceColor(*scheme))
            }
            _ => None,
        }
    }
}

impl Editor {
    /// An editor on `document`, with empty history.
    pub fn new(document: Document) -> Self {
        Editor {
            saved: Some(document.clone()),
            last: None,
            document,
            undo: Vec::new(),
            redo: Vec::new(),
            gesture: None,
            revision: 1,
            saved_revision: 1,
        }
    }

    /// The current document.
    pub fn document(&self) -> &Document {
        &self.document
    }

    /// A counter that changes whenever the document does (for caches).
    pub fn revision(&self) -> u64 {
        self.revision
    }

    /// Applies a command. Outside a gesture it is one undo step; inside, it joins the gesture.
    /// A refused command changes nothing.
    pub fn apply(&mut self, command: Command) -> Result<(), CommandError> {
        let merge = Merge::of(&command, &self.document);
        let before = self.document.clone();
        self.document.apply(command)?;
        if self.document == before {
            return Ok(());
        }
        if self.gesture.is_none() {
            // A colour chosen over several frames is one step (the first one's).
            if merge.is_none() || merge != self.last || self.undo.is_empty() {
                self.push_undo(before);
            }
            self.last = merge;
        }
        self.redo.clear();
        self.revision += 1;
        Ok(())
    }

    /// Starts a gesture: the commands until [`Editor::end_gesture`] make one undo step.
    pub fn begin_gesture(&mut self) {
        self.last = None;
        if self.gesture.is_none() {
            self.gesture = Some(self.document.clone());
        }
    }

    /// Whether a gesture is under way.
    pub fn in_gesture(&self) -> bool {
        self.gesture.is_some()
    }

    /// Ends a gesture, recording one undo step if the document changed.
    pub fn end_gesture(&mut self) {
        if let Some(before) = self.gesture.take()
            && before != self.document
        {
            self.push_undo(before);
        }
    }

    /// Ends a gesture and puts the document back as it was at its start.
    pub fn cancel_gesture(&mut self) {
        if let Some(before) = self.gesture.take()
            && before != self.document
        {
            self.document = before;
            self.revision += 1;
        }
    }

    fn push_undo(&mut self, before: Document) {
        self.last = None;
        self.undo.push(before);
        if self.undo.len() > UNDO_LIMIT {
            self.undo.remove(0);
        }
    }

    /// Whether there is something to undo.
    pub fn can_undo(&self) -> bool {
        !self.undo.is_empty()
    }

    /// Whether there is something to redo.
    pub fn can_redo(&self) -> bool {
        !self.redo.is_empty()
    }

    /// Undoes the last step (ending any gesture first). Returns whether anything changed.
    pub fn undo(&mut self) -> bool {
        self.last = None;
        self.end_gesture();
        match self.undo.pop() {
            Some(previous) => {
                let current = std::mem::replace(&mut self.document, previous);
                self.redo.push(current);
                self.revision += 1;
                self.saved_again();
                true
            }
            None => false,
        }
    }

    /// Redoes the last undone step. Returns whether anything changed.
    pub fn redo(&mut self) -> bool {
        self.last = None;
        self.end_gesture();
        match self.redo.pop() {
            Some(next) => {
                let current = std::mem::replace(&mut self.document, next);
                self.push_undo(current);
                self.revision += 1;
                self.saved_again();
                true
            }
            None => false,
        }
    }

    /// Counts the document as saved when undo or redo brought back the saved one.
    fn saved_again(&mut self) {
        if self.saved.as_ref() == Some(&self.document) {
            self.saved_revision = self.revision;
        }
    }

    /// Replaces the document and forgets the history (File → New / Open).
    pub fn reset(&mut self, document: Document) {
        self.last = None;
        self.document = document;
        self.undo.clear();
        self.redo.clear();
        self.gesture = None;
        self.revision += 1;
        self.mark_saved();
    }

    /// Marks the current document as saved.
    pub fn mark_saved(&mut self) {
        self.last = None;
        self.saved_revision = self.revision;
        self.saved = Some(self.document.clone());
    }

    /// Marks the document as not saved anywhere (recovered work).
    pub fn mark_modified(&mut self) {
        self.saved_revision = 0;
        self.saved = None;
    }

    /// Whether the document changed since it was last saved or opened.
    pub fn is_modified(&self) -> bool {
        self.saved_revision != self.revision
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_gesture_is_one_undo_step() {
        let mut e = Editor::new(Document::example());
        let start = e.document().clone();
        e.begin_gesture();
        for _ in 0..5 {
            e.apply(Command::MovePoints {
                points: vec![(0, 0)],
                delta: [0.1, 0.0],
            })
            .expect("move");
        }
        e.end_gesture();
        assert!((e.document().curves[0].points[0][0] - 0.5).abs() < 1e-12);
        assert!(e.undo());
        assert_eq!(e.document(), &start);
        assert!(!e.undo());
        assert!(e.redo());
        assert!((e.document().curves[0].points[0][0] - 0.5).abs() < 1e-12);
        assert!(e.is_modified());
    }

    #[test]
    fn undoing_back_to_the_saved_document_makes_it_saved_again() {
        let mut e = Editor::new(Document::example());
        let step = |e: &mut Editor, dx: f64| {
            e.apply(Command::MovePoints {
                points: vec![(0, 0)],
                delta: [dx, 0.0],
            })
            .expect("move");
        };
        step(&mut e, 0.1);
        assert!(e.is_modified());
        assert!(e.undo());
        assert!(!e.is_modified(), "back to the opened document");
        assert!(e.redo());
        assert!(e.is_modified());
        // Saved after two steps: one undo is unsaved, the redo back is saved.
        step(&mut e, 0.1);
        e.mark_saved();
        assert!(e.undo());
        assert!(e.is_modified());
        assert!(e.redo());
        assert!(!e.is_modified());
        // Recovered work is saved nowhere, whatever undo brings back.
        e.mark_modified();
        assert!(e.undo());
        assert!(e.redo());
        assert!(e.is_modified());
    }

    #[test]
    fn refused_commands_leave_no_history() {
        let mut e = Editor::new(Document::example());
        assert!(
            e.apply(Command::SetLevels {
                scheme: 0,
                levels: 99
            })
            .is_err()
        );
        assert!(!e.can_undo());
        assert!(!e.is_modified());
    }

    /// A colour chosen by dragging in the colour square sets it at every frame: the run is one
    /// undo step back to the colour before it; another edit between two colours keeps them
    /// two steps; a surface scheme's colour likewise, but not its other settings.
    #[test]
    fn a_run_of_colours_is_one_undo_step() {
        let mut e = Editor::new(Document::example());
        let first = e.document().schemes[0].color;
        for c in [[10, 20, 30, 255], [11, 21, 31, 255], [12, 22, 32, 255]] {
            e.apply(Command::SetSchemeColor {
                scheme: 0,
                color: c,
            })
            .expect("colour");
        }
        assert!(e.undo());
        assert_eq!(e.document().schemes[0].color, first);
        assert!(!e.can_undo());
        // Colour, another edit, colour: three steps.
        let colour = |e: &mut Editor, c: u8| {
            e.apply(Command::SetSchemeColor {
                scheme: 0,
                color: [c, c, c, 255],
            })
            .expect("colour");
        };
        colour(&mut e, 40);
        e.apply(Command::SetClosed {
            curve: 0,
            closed: !e.document().curves[0].closed,
        })
        .expect("closed");
        colour(&mut e, 50);
        assert!(e.undo() && e.undo() && e.undo());
        assert!(!e.can_undo());
        // Surface scheme: its colour merges, its levels do not.
        let mut s = e.document().surfaces.schemes[0].clone();
        for c in [70, 80] {
            s.color = [c, c, c, 255];
            e.apply(Command::SetSurfaceScheme {
                scheme: 0,
                value: s.clone(),
            })
            .expect("colour");
        }
        s.levels = 1;
        e.apply(Command::SetSurfaceScheme {
            scheme: 0,
            value: s.clone(),
        })
        .expect("levels");
        assert!(e.undo() && e.undo());
        assert!(!e.can_undo());
    }
}
