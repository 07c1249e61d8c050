//! A URDF of the loaded model for viewers (Foxglove's URDF layer, RViz): the same chain and
//! limits, every collision shape written in URDF's standard geometry only, as `<visual>`
//! and `<collision>`. A capsule becomes a cylinder and two spheres (URDF has no capsule), a
//! box stays a box, and a model made `with_tool_length` shows that tool.

use std::fmt::Write;

use nalgebra::{Isometry3, Translation3, UnitQuaternion, Vector3};

use crate::model::{LinkShape, RobotModel};

/// Colour of the arm in viewers (RGBA), the orange of the MCAP `/arm` entity.
pub const DISPLAY_RGBA: [f64; 4] = [0.95, 0.6, 0.1, 0.85];

fn escape(s: &str) -> String {
    let mut out = String::with_capacity(s.len());
    for c in s.chars() {
        match c {
            '&' => out.push_str("&amp;"),
            '<' => out.push_str("&lt;"),
            '>' => out.push_str("&gt;"),
            '"' => out.push_str("&quot;"),
            '\'' => out.push_str("&apos;"),
            c => out.push(c),
        }
    }
    out
}

/// `<origin xyz=".." rpy=".."/>` of a pose (URDF's roll-pitch-yaw, as the loader reads it).
fn origin(p: &Isometry3<f64>) -> String {
    let t = p.translation.vector;
    let (r, pi, y) = p.rotation.euler_angles();
    format!(
        r#"<origin xyz="{} {} {}" rpy="{} {} {}"/>"#,
        t.x, t.y, t.z, r, pi, y
    )
}

/// The standard-geometry pieces of one shape, each as (pose in the link frame, geometry).
fn pieces(shape: &LinkShape) -> Vec<(Isometry3<f64>, String)> {
    match shape {
        LinkShape::Capsule { a, b, radius } => {
            let axis = b - a;
            let len = axis.norm();
            let at = |p: &nalgebra::Point3<f64>| {
                Isometry3::from_parts(Translation3::from(p.coords), UnitQuaternion::identity())
            };
            let ball = format!(r#"<sphere radius="{radius}"/>"#);
            let mut out = vec![(at(a), ball.clone())];
            if len > 0.0 {
                let rot =
                    UnitQuaternion::rotation_between(&Vector3::z(), &axis).unwrap_or_else(|| {
                        UnitQuaternion::from_axis_angle(&Vector3::x_axis(), std::f64::consts::PI)
                    });
                let mid = nalgebra::center(a, b);
                out.push((
                    Isometry3::from_parts(Translation3::from(mid.coords), rot),
                    format!(r#"<cylinder radius="{radius}" length="{len}"/>"#),
                ));
                out.push((at(b), ball));
            }
            out
        }
        LinkShape::Cuboid { origin, half } => vec![(
            *origin,
            format!(
                r#"<box size="{} {} {}"/>"#,
                2.0 * half.x,
                2.0 * half.y,
                2.0 * half.z
            ),
        )],
    }
}

impl RobotModel {
    /// This model as URDF text in standard geometry (see the [module docs](self)); link and
    /// joint names are the model's, so `/tf` frames and `/joint_states` names drive it.
    pub fn display_urdf(&self) -> String {
        let names = self.link_names();
        let [r, g, b, a] = DISPLAY_RGBA;
        let mut x = String::new();
        // Writing to a String cannot fail.
        let _ = writeln!(x, r#"<?xml version="1.0"?>"#);
        let _ = writeln!(x, r#"<robot name="silp_display">"#);
        let _ = writeln!(
            x,
            r#"  <material name="silp_arm"><color rgba="{r} {g} {b} {a}"/></material>"#
        );
        for (k, name) in names.iter().enumerate() {
            let _ = writeln!(x, r#"  <link name="{}">"#, escape(name));
            for c in self.colliders().iter().filter(|c| c.link == k) {
                for (pose, geometry) in pieces(&c.shape) {
                    let o = origin(&pose);
                    let _ = writeln!(
                        x,
                        r#"    <visual>{o}<geometry>{geometry}</geometry><material name="silp_arm"/></visual>"#
                    );
                    let _ = writeln!(
                        x,
                        "    <collision>{o}<geometry>{geometry}</geometry></collision>"
                    );
                }
            }
            let _ = writeln!(x, "  </link>");
        }
        for k in 1..names.len() {
            let Some((joint, pose, rev)) = self.chain_joint(k) else {
                continue;
            };
            let (kind, extra) = match rev {
                Some(j) => {
                    let l = self.limits()[j];
                    (
                        "revolute",
                        format!(
                            r#"<axis xyz="0 0 1"/><limit lower="{}" upper="{}" effort="0" velocity="0"/>"#,
                            l.lower, l.upper
                        ),
                    )
                }
                None => ("fixed", String::new()),
            };
            let _ = writeln!(
                x,
                r#"  <joint name="{}" type="{kind}"><parent link="{}"/><child link="{}"/>{}{extra}</joint>"#,
                escape(joint),
                escape(&names[k - 1]),
                escape(&names[k]),
                origin(pose),
            );
        }
        let _ = writeln!(x, "</robot>");
        x
    }
}
