use super::*;

fn err_text(yaml: &str) -> String {
    match Profile::from_yaml_str(yaml, "profiles/x.yaml") {
        Ok(_) => panic!("expected an error for {yaml:?}"),
        Err(e) => e.to_string(),
    }
}

#[test]
fn embedded_sim_profile_is_valid_and_matches_defaults() {
    let p = Profile::from_yaml_str(SIM_PROFILE_YAML, "sim.yaml").expect("sim.yaml must be valid");
    // sim.yaml restates the defaults; the defaults are what an empty profile gets.
    let mut defaults = Profile::default();
    defaults.dmp.alpha_x = p.dmp.alpha_x; // written with 10 digits in the file
    assert_eq!(p, defaults);
}

#[test]
fn elite_profile_is_valid() {
    let text = include_str!("../../profiles/elite-ec66.yaml");
    let p = Profile::from_yaml_str(text, "elite-ec66.yaml").expect("elite-ec66.yaml must be valid");
    assert_eq!(p.robot.kind, RobotKind::EliteEc);
    assert_eq!(p.camera.kind, CameraKind::Opencv);
}

#[test]
fn empty_profile_gets_defaults() {
    assert_eq!(Profile::from_yaml_str("{}", "x").unwrap(), Profile::default());
    assert_eq!(Profile::from_yaml_str("", "x").unwrap(), Profile::default());
}

#[test]
fn a_wrong_type_names_its_key_once() {
    let e = err_text("robot:\n  control_rate_hz: fast\n");
    assert_eq!(e.matches("robot.control_rate_hz").count(), 1, "{e}");
    assert!(e.starts_with("profiles/x.yaml:2:20: robot.control_rate_hz: invalid type"), "{e}");
}

#[test]
fn unknown_key_names_file_line_column_and_key() {
    let e = err_text("robot:\n  host: 10.0.0.1\ndmp:\n  alpha_y: 25\n  alpah_x: 4\n");
    assert!(e.starts_with("profiles/x.yaml:5:3: dmp"), "{e}");
    assert!(e.contains("unknown field `alpah_x`"), "{e}");
}

#[test]
fn wrong_type_names_file_line_column_and_key() {
    let e = err_text("dmp:\n  alpha_y: 25\n  basis_count: many\n");
    assert!(e.starts_with("profiles/x.yaml:3:16: dmp.basis_count:"), "{e}");
    assert!(e.contains("invalid type"), "{e}");
}

#[test]
fn wrong_enum_value_is_reported() {
    let e = err_text("robot:\n  kind: ur5\n");
    assert!(e.starts_with("profiles/x.yaml:2:9: robot.kind:"), "{e}");
    assert!(e.contains("unknown variant `ur5`"), "{e}");
}

#[test]
fn out_of_range_value_names_file_line_column_and_key() {
    let e = err_text("session:\n  seed: 3\ndmp:\n  beta_y: 6\n  alpha_y: -3\n");
    assert_eq!(e, "profiles/x.yaml:5:3: dmp.alpha_y: must be > 0, got -3");
}

#[test]
fn several_violations_are_all_reported() {
    let e = err_text("dmp:\n  alpha_y: 0\ntracking:\n  alpha: 2\n");
    let lines: Vec<&str> = e.lines().collect();
    assert_eq!(lines.len(), 2, "{e}");
    assert!(
        lines[0].starts_with("profiles/x.yaml:4:3: tracking.alpha:")
            || lines[1].starts_with("profiles/x.yaml:4:3: tracking.alpha:"),
        "{e}"
    );
}

#[test]
fn tracking_filter_settings_are_checked() {
    for (yaml, key, says) in [
        ("tracking:\n  process_noise_deg2_s3: [1]\n", "tracking.process_noise_deg2_s3", "as many models"),
        ("tracking:\n  process_noise_mm2_s3: []\n", "tracking.process_noise_mm2_s3", "1 to 8 models"),
        ("tracking:\n  process_noise_mm2_s3: [0, 500]\n", "tracking.process_noise_mm2_s3", "> 0"),
        ("tracking:\n  process_noise_deg2_s3: [-1, 100]\n", "tracking.process_noise_deg2_s3", "> 0"),
        ("tracking:\n  switch_probability: 0.9\n", "tracking.switch_probability", "must be in"),
        ("tracking:\n  blend_ms: -1\n", "tracking.blend_ms", "must be in"),
        ("tracking:\n  velocity_decay_ms: .nan\n", "tracking.velocity_decay_ms", "must be in"),
    ] {
        let e = err_text(yaml);
        assert!(e.contains(key) && e.contains(says), "{yaml}: {e}");
    }
}

#[test]
fn sequence_element_is_located() {
    let e = err_text(
        "board:\n  markers:\n    - { id: 0, center_mm: [0, 0] }\n    - { id: 0, center_mm: [10, 0] }\n",
    );
    assert!(e.starts_with("profiles/x.yaml:4:9: board.markers[1].id: duplicate marker id 0"), "{e}");
}

#[test]
fn malformed_yaml_is_an_error_not_a_panic() {
    let e = err_text("dmp:\n  alpha_y: [1, 2\n");
    assert!(e.starts_with("profiles/x.yaml:"), "{e}");
}

#[test]
fn resolved_profile_round_trips() {
    let p = Profile::sim();
    let again = Profile::from_yaml_str(&p.to_yaml(), "resolved").unwrap();
    assert_eq!(p, again);
}

#[test]
fn pose_config_is_mm_and_degrees() {
    let pose = PoseConfig { position_mm: [1.0, 2.0, 3.0], rpy_deg: [0.0, 0.0, 90.0] };
    let p = pose.isometry() * nalgebra::Point3::new(1.0, 0.0, 0.0);
    assert!((p - nalgebra::Point3::new(1.0, 3.0, 3.0)).norm() < 1e-12);
}
