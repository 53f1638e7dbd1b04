//! Files: projects, autosave, imports and exports. Every file is written with
//! [`wlsub_core::io::write_atomic`], so a failed write leaves the old file intact.

pub mod autosave;
pub mod dialog;
pub mod export;
pub mod project;
pub mod recent;

pub use autosave::*;
pub use export::*;
pub use project::*;
pub use recent::*;
