//! The writing board: timestamped poses (`base_from_board`), the simulated board and camera,
//! and (feature `opencv`) the real camera tracker and rendered camera images.

#[cfg(feature = "opencv")]
pub mod calibrate;
#[cfg(feature = "opencv")]
pub mod camera;
pub mod multi_model;
pub mod pose;
#[cfg(feature = "opencv")]
pub mod render;
pub mod sim;

pub use pose::{BoardEstimate, PoseFilter, PoseMeasurement};
