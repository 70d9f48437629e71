//! Reusable pieces of the console: status bar, help overlay, dialogs, canvases and plots.

pub mod canvas;
pub mod dialog;
pub mod status;
