//! The viewer URDF: standard geometry only, the model's chain, and the model's kinematics.

use nalgebra::{Isometry3, Translation3, UnitQuaternion, Vector3};
use rand::Rng;
use silp_kin::{LinkShape, RobotModel};

fn pose(p: &urdf_rs::Pose) -> Isometry3<f64> {
    Isometry3::from_parts(
        Translation3::new(p.xyz[0], p.xyz[1], p.xyz[2]),
        UnitQuaternion::from_euler_angles(p.rpy[0], p.rpy[1], p.rpy[2]),
    )
}

/// FK of every link of a parsed URDF chain (joints in chain order), root first.
fn chain_fk(robot: &urdf_rs::Robot, names: &[String], q: &[f64; 6]) -> Vec<Isometry3<f64>> {
    let mut acc = Isometry3::identity();
    let mut out = vec![acc];
    let mut rev = 0;
    for child in &names[1..] {
        let j = robot
            .joints
            .iter()
            .find(|j| &j.child.link == child)
            .unwrap();
        acc *= pose(&j.origin);
        if matches!(j.joint_type, urdf_rs::JointType::Revolute) {
            acc *= UnitQuaternion::from_axis_angle(&Vector3::z_axis(), q[rev]);
            rev += 1;
        }
        out.push(acc);
    }
    assert_eq!(rev, 6);
    out
}

#[test]
fn display_urdf_has_the_models_chain_kinematics_and_standard_shapes() {
    let model = RobotModel::default();
    let text = model.display_urdf();
    assert!(!text.contains("capsule"));
    let parsed = urdf_rs::read_from_string(&text).unwrap();
    let links: Vec<&str> = parsed.links.iter().map(|l| l.name.as_str()).collect();
    assert_eq!(
        links,
        model
            .link_names()
            .iter()
            .map(String::as_str)
            .collect::<Vec<_>>()
    );
    let revolute: Vec<&urdf_rs::Joint> = parsed
        .joints
        .iter()
        .filter(|j| matches!(j.joint_type, urdf_rs::JointType::Revolute))
        .collect();
    let names: Vec<&str> = revolute.iter().map(|j| j.name.as_str()).collect();
    assert_eq!(
        names,
        model
            .joint_names()
            .iter()
            .map(String::as_str)
            .collect::<Vec<_>>()
    );
    for (j, limit) in revolute.iter().zip(model.limits()) {
        assert_eq!((j.limit.lower, j.limit.upper), (limit.lower, limit.upper));
    }
    // Three pieces (two spheres and a cylinder) per capsule, one box per cuboid.
    let want: usize = model
        .colliders()
        .iter()
        .map(|c| match c.shape {
            LinkShape::Capsule { .. } => 3,
            LinkShape::Cuboid { .. } => 1,
        })
        .sum();
    assert_eq!(
        parsed.links.iter().map(|l| l.visual.len()).sum::<usize>(),
        want
    );
    assert_eq!(
        parsed
            .links
            .iter()
            .map(|l| l.collision.len())
            .sum::<usize>(),
        want
    );

    let mut rng = crate::rng(7);
    for _ in 0..50 {
        let q: [f64; 6] = std::array::from_fn(|_| rng.random_range(-3.0..3.0));
        let ours = model.fk_frames(&q);
        let theirs = chain_fk(&parsed, model.link_names(), &q);
        let local = model.link_transforms(&q);
        let mut acc = Isometry3::identity();
        for k in 0..ours.len() {
            acc *= local[k];
            assert!((ours[k].translation.vector - theirs[k].translation.vector).norm() < 1e-12);
            assert!(ours[k].rotation.angle_to(&theirs[k].rotation) < 1e-9);
            assert!((ours[k].translation.vector - acc.translation.vector).norm() < 1e-12);
        }
    }
}

#[test]
fn capsule_pieces_cover_the_capsule_ends_and_axis() {
    let model = RobotModel::default();
    let parsed = urdf_rs::read_from_string(&model.display_urdf()).unwrap();
    // The upper arm's long capsule: from the shoulder (0,0,0.138) to the elbow (-0.425,0,0.138).
    let upper = parsed
        .links
        .iter()
        .find(|l| l.name == "upper_arm_link")
        .unwrap();
    let cylinder = upper
        .visual
        .iter()
        .find(|v| matches!(v.geometry, urdf_rs::Geometry::Cylinder { length, .. } if (length - 0.425).abs() < 1e-9))
        .unwrap();
    let p = pose(&cylinder.origin);
    assert!((p.translation.vector - Vector3::new(-0.2125, 0.0, 0.138)).norm() < 1e-12);
    let axis = p.rotation * Vector3::z();
    assert!(
        axis.x.abs() > 1.0 - 1e-12,
        "cylinder axis along x, got {axis:?}"
    );
    let spheres: Vec<Vector3<f64>> = upper
        .visual
        .iter()
        .filter(|v| matches!(v.geometry, urdf_rs::Geometry::Sphere { radius } if (radius - 0.06).abs() < 1e-12))
        .map(|v| pose(&v.origin).translation.vector)
        .collect();
    assert_eq!(spheres.len(), 2);
    assert!(spheres
        .iter()
        .any(|s| (s - Vector3::new(0.0, 0.0, 0.138)).norm() < 1e-12));
    assert!(spheres
        .iter()
        .any(|s| (s - Vector3::new(-0.425, 0.0, 0.138)).norm() < 1e-12));
}

#[test]
fn tool_length_and_odd_names_reach_the_display_urdf() {
    let model = RobotModel::default().with_tool_length(0.3).unwrap();
    let parsed = urdf_rs::read_from_string(&model.display_urdf()).unwrap();
    let tcp = parsed
        .joints
        .iter()
        .find(|j| j.child.link == "tcp")
        .unwrap();
    assert!((tcp.origin.xyz[2] - 0.3).abs() < 1e-12);
    let gripper = parsed.links.iter().find(|l| l.name == "gripper").unwrap();
    assert!(
        matches!(gripper.visual[0].geometry, urdf_rs::Geometry::Box { size } if (size[2] - 0.3).abs() < 1e-12)
    );

    let odd = silp_kin::UR5E_URDF.replace("\"elbow_joint\"", "\"elbow &lt;1&gt;\"");
    let model = RobotModel::from_urdf_str(&odd, "odd").unwrap();
    let parsed = urdf_rs::read_from_string(&model.display_urdf()).unwrap();
    assert!(parsed.joints.iter().any(|j| j.name == "elbow <1>"));
}
