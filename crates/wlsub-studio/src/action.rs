//! What the UI asks the app to do.

use crate::document::Command;

/// What the UI asks the app to do; applied after the frame's UI, in order.
#[derive(Clone, Debug, PartialEq)]
pub enum Action {
    /// Apply a command to the document.
    Apply(Command),
    /// Start a gesture (one undo step until [`Action::EndGesture`]).
    BeginGesture,
    /// End the gesture.
    EndGesture,
    /// Undo the gesture's changes and end it.
    CancelGesture,
    /// Fit every view to the data.
    FitViews,
}
