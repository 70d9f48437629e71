//! Range and consistency checks of a parsed profile.

use super::Profile;

/// One problem found in a profile, located in its file.
#[derive(Debug, Clone, PartialEq)]
pub struct Violation {
    /// File name as given.
    pub file: String,
    /// One-based line of the key.
    pub line: usize,
    /// One-based column of the key.
    pub column: usize,
    /// Dotted key path, e.g. `dmp.alpha_y`.
    pub key: String,
    /// What is wrong, with the value found.
    pub message: String,
}

impl std::fmt::Display for Violation {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}:{}:{}: {}: {}", self.file, self.line, self.column, self.key, self.message)
    }
}

struct Checker {
    out: Vec<Violation>,
}

impl Checker {
    fn fail(&mut self, key: impl Into<String>, message: String) {
        self.out.push(Violation { file: String::new(), line: 1, column: 1, key: key.into(), message });
    }

    fn positive(&mut self, key: &str, v: f64) {
        if !(v.is_finite() && v > 0.0) {
            self.fail(key, format!("must be > 0, got {v}"));
        }
    }

    fn non_negative(&mut self, key: &str, v: f64) {
        if !(v.is_finite() && v >= 0.0) {
            self.fail(key, format!("must be >= 0, got {v}"));
        }
    }

    fn range(&mut self, key: &str, v: f64, lo: f64, hi: f64) {
        if !(v.is_finite() && v >= lo && v <= hi) {
            self.fail(key, format!("must be in [{lo}, {hi}], got {v}"));
        }
    }

    fn finite(&mut self, key: &str, values: &[f64]) {
        for (i, v) in values.iter().enumerate() {
            if !v.is_finite() {
                self.fail(format!("{key}[{i}]"), format!("must be a finite number, got {v}"));
            }
        }
    }
}

/// Checks every range and consistency rule; returns the problems found (without locations).
pub fn validate(p: &Profile) -> Vec<Violation> {
    let mut c = Checker { out: Vec::new() };

    // robot
    let r = &p.robot;
    c.range("robot.control_rate_hz", r.control_rate_hz, 1.0, 1000.0);
    if r.rpc_timeout_ms == 0 {
        c.fail("robot.rpc_timeout_ms", "must be > 0, got 0".into());
    }
    c.range("robot.tt_lookahead_ms", r.tt_lookahead_ms, 10.0, 1000.0);
    c.range("robot.tt_smoothness", r.tt_smoothness, 0.0, 1.0);
    if r.host.trim().is_empty() {
        c.fail("robot.host", "must not be empty".into());
    }
    c.finite("robot.home_joints_deg", &r.home_joints_deg);
    if let Some(dh) = &r.dh {
        c.finite("robot.dh.d_mm", &dh.d_mm);
        c.finite("robot.dh.a_mm", &dh.a_mm);
        c.finite("robot.dh.alpha_deg", &dh.alpha_deg);
    }
    let l = &r.limits;
    c.finite("robot.limits.workspace_min_mm", &l.workspace_min_mm);
    c.finite("robot.limits.workspace_max_mm", &l.workspace_max_mm);
    for i in 0..3 {
        if l.workspace_min_mm[i] >= l.workspace_max_mm[i] {
            c.fail(
                format!("robot.limits.workspace_max_mm[{i}]"),
                format!(
                    "must be greater than workspace_min_mm[{i}] = {}, got {}",
                    l.workspace_min_mm[i], l.workspace_max_mm[i]
                ),
            );
        }
    }
    c.positive("robot.limits.max_tool_speed_mm_s", l.max_tool_speed_mm_s);
    c.positive("robot.limits.max_tool_accel_mm_s2", l.max_tool_accel_mm_s2);
    c.range("robot.limits.max_joint_step_deg", l.max_joint_step_deg, 1e-6, 30.0);
    for i in 0..6 {
        if l.joint_min_deg[i].is_nan()
            || l.joint_max_deg[i].is_nan()
            || l.joint_min_deg[i] >= l.joint_max_deg[i]
        {
            c.fail(
                format!("robot.limits.joint_max_deg[{i}]"),
                format!(
                    "must be greater than joint_min_deg[{i}] = {}, got {}",
                    l.joint_min_deg[i], l.joint_max_deg[i]
                ),
            );
        }
    }

    // pen
    let pen = &p.pen;
    c.finite("pen.tool_offset_mm", &pen.tool_offset_mm);
    c.range("pen.pen_down_depth_mm", pen.pen_down_depth_mm, 0.0, 10.0);
    c.positive("pen.lift_height_mm", pen.lift_height_mm);
    if pen.approach_height_mm < pen.lift_height_mm || !pen.approach_height_mm.is_finite() {
        c.fail(
            "pen.approach_height_mm",
            format!("must be >= pen.lift_height_mm = {}, got {}", pen.lift_height_mm, pen.approach_height_mm),
        );
    }
    c.positive("pen.approach_speed_mm_s", pen.approach_speed_mm_s);
    c.positive("pen.travel_speed_mm_s", pen.travel_speed_mm_s);
    c.positive("pen.lift_time_s", pen.lift_time_s);

    // board
    let b = &p.board;
    c.finite("board.writing_box_origin_mm", &b.writing_box_origin_mm);
    c.positive("board.writing_box_size_mm[0]", b.writing_box_size_mm[0]);
    c.positive("board.writing_box_size_mm[1]", b.writing_box_size_mm[1]);
    c.non_negative("board.glyph_margin_mm", b.glyph_margin_mm);
    if 2.0 * b.glyph_margin_mm >= b.writing_box_size_mm[0].min(b.writing_box_size_mm[1]) {
        c.fail(
            "board.glyph_margin_mm",
            format!(
                "must leave room in the writing box: 2 × {} >= the box's smaller side",
                b.glyph_margin_mm
            ),
        );
    }
    c.finite("board.base_from_board.position_mm", &b.base_from_board.position_mm);
    c.finite("board.base_from_board.rpy_deg", &b.base_from_board.rpy_deg);
    c.positive("board.marker_size_mm", b.marker_size_mm);
    if !b.marker_dictionary.starts_with("DICT_") {
        c.fail(
            "board.marker_dictionary",
            format!("must be an OpenCV dictionary name (DICT_...), got {:?}", b.marker_dictionary),
        );
    }
    for (i, m) in b.markers.iter().enumerate() {
        c.finite(&format!("board.markers[{i}].center_mm"), &m.center_mm);
        if b.markers[..i].iter().any(|o| o.id == m.id) {
            c.fail(format!("board.markers[{i}].id"), format!("duplicate marker id {}", m.id));
        }
    }

    // camera
    let cam = &p.camera;
    if cam.width_px == 0 || cam.height_px == 0 {
        c.fail("camera.width_px", format!("image size must be > 0, got {}x{}", cam.width_px, cam.height_px));
    }
    c.range("camera.fps", cam.fps, 0.1, 1000.0);
    c.range("camera.latency_ms", cam.latency_ms, 0.0, 2000.0);
    c.positive("camera.intrinsics.fx_px", cam.intrinsics.fx_px);
    c.positive("camera.intrinsics.fy_px", cam.intrinsics.fy_px);
    c.finite("camera.intrinsics.distortion", &cam.intrinsics.distortion);
    if !matches!(cam.intrinsics.distortion.len(), 0 | 4 | 5 | 8) {
        c.fail(
            "camera.intrinsics.distortion",
            format!("must have 0, 4, 5 or 8 coefficients, got {}", cam.intrinsics.distortion.len()),
        );
    }
    c.finite("camera.base_from_camera.position_mm", &cam.base_from_camera.position_mm);
    c.finite("camera.base_from_camera.rpy_deg", &cam.base_from_camera.rpy_deg);
    c.non_negative("camera.sim_noise_mm", cam.sim_noise_mm);
    c.non_negative("camera.sim_noise_deg", cam.sim_noise_deg);

    // tracking
    let t = &p.tracking;
    c.range("tracking.alpha", t.alpha, 1e-6, 1.0);
    c.range("tracking.beta", t.beta, 0.0, 2.0);
    c.positive("tracking.loss_timeout_ms", t.loss_timeout_ms);
    c.positive("tracking.max_board_speed_mm_s", t.max_board_speed_mm_s);
    c.positive("tracking.max_board_rate_deg_s", t.max_board_rate_deg_s);
    c.positive("tracking.max_reprojection_px", t.max_reprojection_px);
    if t.still_memory_frames > 10_000 {
        c.fail("tracking.still_memory_frames", format!("must be <= 10000, got {}", t.still_memory_frames));
    }
    c.positive("tracking.maneuver_sigma", t.maneuver_sigma);
    c.positive("tracking.still_speed_mm_s", t.still_speed_mm_s);
    c.range("tracking.smoothing_hz", t.smoothing_hz, 0.1, 1000.0);
    c.positive("tracking.still_rate_deg_s", t.still_rate_deg_s);
    c.positive("tracking.expected_noise_mm", t.expected_noise_mm);
    c.positive("tracking.expected_noise_deg", t.expected_noise_deg);
    let models = t.process_noise_mm2_s3.len();
    if !(1..=8).contains(&models) {
        c.fail("tracking.process_noise_mm2_s3", format!("must list 1 to 8 models, got {models}"));
    }
    if t.process_noise_deg2_s3.len() != models {
        c.fail(
            "tracking.process_noise_deg2_s3",
            format!(
                "must list as many models as process_noise_mm2_s3 ({models}), got {}",
                t.process_noise_deg2_s3.len()
            ),
        );
    }
    for (key, list) in [
        ("tracking.process_noise_mm2_s3", &t.process_noise_mm2_s3),
        ("tracking.process_noise_deg2_s3", &t.process_noise_deg2_s3),
    ] {
        if let Some(bad) = list.iter().find(|q| !(q.is_finite() && **q > 0.0)) {
            c.fail(key, format!("entries must be finite and > 0, got {bad}"));
        }
    }
    c.range("tracking.switch_probability", t.switch_probability, 1e-9, 0.5);
    c.range("tracking.blend_ms", t.blend_ms, 0.0, 1000.0);
    c.range("tracking.velocity_decay_ms", t.velocity_decay_ms, 0.0, 1e6);
    if t.min_markers == 0 {
        c.fail("tracking.min_markers", "must be >= 1, got 0".into());
    }

    // dmp
    let d = &p.dmp;
    c.positive("dmp.alpha_y", d.alpha_y);
    c.positive("dmp.beta_y", d.beta_y);
    c.positive("dmp.alpha_x", d.alpha_x);
    if d.basis_count == 0 || d.basis_count > 1000 {
        c.fail("dmp.basis_count", format!("must be in [1, 1000], got {}", d.basis_count));
    }
    if !(d.width_overlap.is_finite() && d.width_overlap > 0.0 && d.width_overlap < 1.0) {
        c.fail("dmp.width_overlap", format!("must be in (0, 1), got {}", d.width_overlap));
    }
    c.non_negative("dmp.ridge", d.ridge);
    c.positive("dmp.writing_speed_mm_s", d.writing_speed_mm_s);
    c.range("dmp.sample_step_mm", d.sample_step_mm, 0.01, 10.0);
    c.non_negative("dmp.phase_stop_gain", d.phase_stop_gain);

    // extraction
    let e = &p.extraction;
    if e.adaptive_window_px < 3 || e.adaptive_window_px.is_multiple_of(2) {
        c.fail(
            "extraction.adaptive_window_px",
            format!("must be odd and >= 3, got {}", e.adaptive_window_px),
        );
    }
    c.finite("extraction.adaptive_offset", &[e.adaptive_offset]);
    if e.max_pixels == 0 {
        c.fail("extraction.max_pixels", "must be > 0, got 0".into());
    }
    if !(32..=4096).contains(&e.work_size_px) {
        c.fail("extraction.work_size_px", format!("must be in [32, 4096], got {}", e.work_size_px));
    }
    c.non_negative("extraction.spur_length_ratio", e.spur_length_ratio);
    c.non_negative("extraction.junction_merge_ratio", e.junction_merge_ratio);
    c.range("extraction.hook_ratio", e.hook_ratio, 0.0, 1.0);
    c.non_negative("extraction.join_distance_ratio", e.join_distance_ratio);
    c.range("extraction.join_max_turn_deg", e.join_max_turn_deg, 0.0, 180.0);

    // session
    let s = &p.session;
    c.non_negative("session.disturbance_max_rate_deg_s", s.disturbance_max_rate_deg_s);
    c.non_negative("session.disturbance_max_speed_mm_s", s.disturbance_max_speed_mm_s);
    c.range("session.sim_arm_lag_ms", s.sim_arm_lag_ms, 0.0, 1000.0);
    if s.disturbance == super::DisturbanceKind::Replay && s.disturbance_file.is_none() {
        c.fail("session.disturbance_file", "is required when session.disturbance is replay".into());
    }
    c.out
}
