//! The writing board: timestamped poses (`base_from_board`), the simulated board and camera,
//! and (feature `opencv`) the real camera tracker and rendered camera images.

pub mod pose;
pub mod sim;

pub use pose::{BoardEstimate, PoseFilter, PoseMeasurement};
