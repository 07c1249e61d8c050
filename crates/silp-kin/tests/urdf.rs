use silp_kin::{KinError, LinkShape, RobotModel, UR5E_URDF};

#[test]
fn embedded_model_has_six_joints_and_a_collider_per_moving_link() {
    let robot = RobotModel::default();
    assert_eq!(robot.joint_names().len(), 6);
    assert_eq!(robot.link_names().last().map(String::as_str), Some("tcp"));
    let g = robot.geometry();
    assert_eq!(
        (g.d1, g.a2, g.a3, g.d4, g.d5, g.d6, g.tool),
        (0.1625, -0.425, -0.3922, 0.1333, 0.0997, 0.0996, 0.235)
    );
    for link in [
        "base_link",
        "shoulder_link",
        "upper_arm_link",
        "forearm_link",
        "wrist_1_link",
        "wrist_2_link",
        "wrist_3_link",
        "gripper",
    ] {
        assert!(
            robot.colliders().iter().any(|c| c.link_name == link),
            "{link} has no collider"
        );
    }
}

#[test]
fn missing_file_names_the_path() {
    let e = RobotModel::from_urdf_file("/nonexistent/robot.urdf").unwrap_err();
    assert!(matches!(e, KinError::UrdfIo { .. }));
    assert!(e.to_string().contains("/nonexistent/robot.urdf"), "{e}");
}

#[test]
fn malformed_xml_is_a_parse_error_naming_the_origin() {
    let e =
        RobotModel::from_urdf_str("<robot name='x'><link name='a'>", "broken.urdf").unwrap_err();
    assert!(matches!(e, KinError::UrdfParse { .. }), "{e}");
    assert!(e.to_string().contains("broken.urdf"));
}

#[test]
fn missing_tcp_link_names_the_element() {
    let text = UR5E_URDF.replace("\"tcp\"", "\"tip\"");
    let e = RobotModel::from_urdf_str(&text, "mine.urdf").unwrap_err();
    assert!(e.to_string().contains("link 'tcp'"), "{e}");
}

#[test]
fn mesh_geometry_is_rejected_with_the_link_name() {
    let text = UR5E_URDF.replacen(
        "<capsule radius=\"0.065\" length=\"0.1225\"/>",
        "<mesh filename=\"a.stl\"/>",
        1,
    );
    let e = RobotModel::from_urdf_str(&text, "mine.urdf").unwrap_err();
    assert!(e.to_string().contains("shoulder_link"), "{e}");
}

#[test]
fn wrong_joint_count_is_rejected() {
    let text = UR5E_URDF.replace(
        r#"<joint name="wrist_3_joint" type="revolute">"#,
        r#"<joint name="wrist_3_joint" type="fixed">"#,
    );
    let e = RobotModel::from_urdf_str(&text, "mine.urdf").unwrap_err();
    assert!(e.to_string().contains("5 revolute"), "{e}");
}

#[test]
fn tool_length_setting_moves_tcp_and_stretches_gripper() {
    let robot = RobotModel::default().with_tool_length(0.20).unwrap();
    let j = [0.2, -1.0, 1.2];
    let base = RobotModel::default();
    let (a, b) = (robot.tcp_position_chain(&j), base.tcp_position_chain(&j));
    assert!((b[2] - a[2] + 0.035).abs() < 1e-12);
    assert!((robot.tcp_position(&j)[2] - a[2]).abs() < 1e-12);
    let half = robot
        .colliders()
        .iter()
        .find_map(|c| match (&c.link_name[..], &c.shape) {
            ("gripper", LinkShape::Cuboid { half, .. }) => Some(half.z),
            _ => None,
        });
    assert_eq!(half, Some(0.10));
    assert!(RobotModel::default().with_tool_length(-1.0).is_err());
    assert!(RobotModel::default().with_tool_length(f64::NAN).is_err());
}

mod fuzz {
    //! The URDF loader on mutated copies of the embedded model and on arbitrary text: an
    //! error or a model whose kinematics are finite, never a panic.
    use proptest::prelude::*;
    use silp_kin::{RobotModel, UR5E_URDF};

    /// Replacement tokens that stress the number and attribute parsers.
    const TOKENS: &[&str] = &[
        "nan",
        "inf",
        "-inf",
        "1e999",
        "-0",
        "",
        "\"",
        "<",
        "/>",
        "0 0",
        "1 2 3 4",
        "é",
        "\u{0}",
        "<link name=\"tcp\"/>",
        "<joint",
        "revolute",
        "fixed",
        "continuous",
    ];

    /// The largest char boundary of `s` at or below `i` (`str::floor_char_boundary` needs
    /// Rust 1.91; the MSRV is 1.85).
    fn floor_boundary(s: &str, i: usize) -> usize {
        (0..=i.min(s.len()))
            .rev()
            .find(|&k| s.is_char_boundary(k))
            .unwrap_or(0)
    }

    fn mutate(text: &str, edits: &[(usize, usize, usize)]) -> String {
        let mut s = text.to_string();
        for &(at, len, token) in edits {
            let start = floor_boundary(&s, at % (s.len() + 1));
            let end = floor_boundary(&s, (start + len % 40).min(s.len()));
            s.replace_range(start..end, TOKENS[token % TOKENS.len()]);
        }
        s
    }

    fn check(model: Result<RobotModel, silp_kin::KinError>) -> Result<(), TestCaseError> {
        if let Ok(robot) = model {
            for q in [[0.0; 3], [0.3, -1.2, 0.8]] {
                let p = robot.tcp_position(&q);
                prop_assert!(p.iter().all(|v| v.is_finite()), "{p:?}");
            }
        }
        Ok(())
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(300))]
        #[test]
        fn mutated_urdfs_load_or_fail_cleanly(edits in prop::collection::vec((0usize..20_000, 0usize..40, 0usize..64), 1..6)) {
            check(RobotModel::from_urdf_str(&mutate(UR5E_URDF, &edits), "fuzz.urdf"))?;
        }

        #[test]
        fn arbitrary_text_loads_or_fails_cleanly(text in "(?s).{0,400}") {
            check(RobotModel::from_urdf_str(&text, "fuzz.urdf"))?;
        }
    }
}
