//! `scribe capture -o glyph.png`: take a camera frame (or read an image), find the board by its
//! markers, and save the writing box rectified to a head-on image for stroke extraction.

use std::path::PathBuf;

use clap::Args;

use crate::board::camera::{BoardDetector, Detection, grab_frame, rectify_writing_box};
use crate::board::render::gray_to_mat;
use crate::command::{CommandError, CommandResult};

use super::Context;

/// Arguments of `scribe capture`.
#[derive(Debug, Args)]
pub struct CaptureArgs {
    /// Where to save the rectified writing box (PNG).
    #[arg(short, long, value_name = "FILE")]
    pub output: PathBuf,
    /// Read this image instead of grabbing from `camera.device`.
    #[arg(long, value_name = "FILE")]
    pub image: Option<PathBuf>,
    /// Resolution of the rectified image, px per board mm.
    #[arg(long, default_value_t = 4.0)]
    pub px_per_mm: f64,
    /// Also save the camera frame itself.
    #[arg(long, value_name = "FILE")]
    pub save_frame: Option<PathBuf>,
}

/// Runs `scribe capture`.
pub fn run(args: &CaptureArgs, ctx: &Context) -> CommandResult {
    let p = &ctx.profile;
    if !(args.px_per_mm.is_finite() && args.px_per_mm > 0.0 && args.px_per_mm <= 50.0) {
        return Err(CommandError::input(format!("--px-per-mm {} must be in (0, 50]", args.px_per_mm)));
    }
    let frame = match &args.image {
        Some(path) => {
            let img = image::open(path)
                .map_err(|e| CommandError::input(format!("cannot read image {}: {e}", path.display())))?
                .to_luma8();
            gray_to_mat(&img).map_err(CommandError::runtime)?
        }
        None => grab_frame(&p.camera).map_err(CommandError::runtime)?,
    };
    if let Some(path) = &args.save_frame {
        let gray = crate::board::camera::to_gray(&frame)
            .and_then(|m| crate::board::render::mat_to_gray(&m))
            .map_err(CommandError::runtime)?;
        gray.save(path)
            .map_err(|e| CommandError::runtime(format!("cannot write {}: {e}", path.display())))?;
    }
    let detector =
        BoardDetector::new(&p.board, &p.camera.intrinsics, &p.tracking).map_err(CommandError::input)?;
    let obs = match detector.detect(&frame).map_err(CommandError::runtime)? {
        Detection::Tracked(obs) => obs,
        Detection::NotTracked(why) => {
            return Err(CommandError::runtime(format!("board not found in the frame: {why}")));
        }
    };
    let out =
        rectify_writing_box(&frame, &p.camera.intrinsics, &obs.camera_from_board, &p.board, args.px_per_mm)
            .map_err(CommandError::runtime)?;
    out.save(&args.output)
        .map_err(|e| CommandError::runtime(format!("cannot write {}: {e}", args.output.display())))?;
    let t = obs.camera_from_board.translation.vector;
    println!(
        "board found: markers {:?}, reprojection {:.3} px, camera_from_board t = [{:.1}, {:.1}, {:.1}] mm; writing box saved to {} ({}x{} px, {} px/mm)",
        obs.markers,
        obs.reprojection_px,
        t.x,
        t.y,
        t.z,
        args.output.display(),
        out.width(),
        out.height(),
        args.px_per_mm
    );
    Ok(())
}
