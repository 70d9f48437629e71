//! scribe: teach a robot arm to write Chinese characters by observation (Li, Si, Yang, ICCA 2022),
//! and keep the writing right while a person moves the writing board.
//!
//! Data flows down the pipeline: [`glyph`] (image → skeleton) → [`strokes`] (basic strokes,
//! connection, order, edits) → [`dmp`] (one DMP per stroke in board mm) → [`session`] (the live
//! loop: [`board`] pose → DMP step → [`arm`] setpoint), with [`tui`] in front of it all and
//! [`profile`] as the only configuration.
//!
//! Frames and units: `image` px (x right, y down); `board` mm (origin at the writing box's
//! top-left corner, x right, y down, z into the board); `base` mm (robot base); `camera`
//! (OpenCV). Angles are radians in code, degrees in profiles and on screen.

pub mod arm;
pub mod board;
pub mod cli;
pub mod command;
pub mod dmp;
pub mod glyph;
pub mod logging;
pub mod polyline;
pub mod profile;
pub mod session;
pub mod strokes;
pub mod tui;
