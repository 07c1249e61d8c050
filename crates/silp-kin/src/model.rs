//! The robot model loaded from a URDF: a serial chain of link frames with primitive
//! collision shapes, and forward kinematics of every frame.

use std::path::Path;

use nalgebra::{Isometry3, Point3, Translation3, UnitQuaternion, Vector3};

use crate::error::{check_finite, KinError, Result};
use crate::gripper_down::full_joints;

/// The URDF shipped with the project (UR5e + 2F-140-sized gripper, primitive shapes).
pub const UR5E_URDF: &str = include_str!("../urdf/ur5e_silp.urdf");

/// A primitive collision shape attached to a link frame.
#[derive(Clone, Debug, PartialEq)]
pub enum LinkShape {
    /// Capsule: segment from `a` to `b` (link frame) swept by `radius`.
    Capsule {
        /// First segment end.
        a: Point3<f64>,
        /// Second segment end.
        b: Point3<f64>,
        /// Radius (m).
        radius: f64,
    },
    /// Box centred at `origin` (link frame) with half extents `half`.
    Cuboid {
        /// Pose of the box centre in the link frame.
        origin: Isometry3<f64>,
        /// Half extents along the box axes (m).
        half: Vector3<f64>,
    },
}

/// One collision shape and the link frame it rides on.
#[derive(Clone, Debug, PartialEq)]
pub struct Collider {
    /// Index into [`RobotModel::link_names`].
    pub link: usize,
    /// The link's name, for messages and visualisation.
    pub link_name: String,
    /// The shape in the link frame.
    pub shape: LinkShape,
}

/// A revolute joint's limits (rad).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct JointLimit {
    /// Lower bound.
    pub lower: f64,
    /// Upper bound.
    pub upper: f64,
}

/// Planar parameters of a UR-type arm with the gripper down (metres), read off the chain.
/// Names follow the DH table: `d1, a2, a3, d4, d5, d6`, and `tool` from flange to TCP.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ArmGeometry {
    /// Shoulder height.
    pub d1: f64,
    /// Upper arm length (negative, as in UR's table).
    pub a2: f64,
    /// Forearm length (negative).
    pub a3: f64,
    /// Wrist-1 lateral offset.
    pub d4: f64,
    /// Wrist-2 offset.
    pub d5: f64,
    /// Wrist-3 offset to the flange.
    pub d6: f64,
    /// Flange to tool centre point along the tool axis.
    pub tool: f64,
}

/// A serial-chain robot from a URDF: six revolute joints about their local z axes, then
/// fixed frames ending at the link named `tcp`.
#[derive(Clone, Debug)]
pub struct RobotModel {
    link_names: Vec<String>,
    /// For link `k > 0`: the fixed transform from link `k−1` to the joint frame, and the
    /// index of the revolute joint (0..6) that turns it, if any.
    parents: Vec<(Isometry3<f64>, Option<usize>)>,
    /// For link `k > 0`: the name of the URDF joint (revolute or fixed) that ends at it.
    chain_joints: Vec<String>,
    joint_names: Vec<String>,
    limits: [JointLimit; 6],
    colliders: Vec<Collider>,
    geometry: ArmGeometry,
    tcp: usize,
}

fn urdf_pose(p: &urdf_rs::Pose) -> Isometry3<f64> {
    let [r, pi, y] = *p.rpy;
    let [x, yy, z] = *p.xyz;
    // URDF: rotation = Rz(yaw) Ry(pitch) Rx(roll), applied after the translation.
    Isometry3::from_parts(
        Translation3::new(x, yy, z),
        UnitQuaternion::from_euler_angles(r, pi, y),
    )
}

impl Default for RobotModel {
    fn default() -> Self {
        // The embedded URDF is checked by the tests; failing here is a build defect.
        #[allow(clippy::expect_used)]
        Self::from_urdf_str(UR5E_URDF, "<embedded ur5e_silp.urdf>").expect("embedded URDF is valid")
    }
}

impl RobotModel {
    /// Loads a model from a URDF file. Errors name the file and the element at fault.
    pub fn from_urdf_file(path: impl AsRef<Path>) -> Result<Self> {
        let path = path.as_ref();
        let text = std::fs::read_to_string(path).map_err(|source| KinError::UrdfIo {
            path: path.to_path_buf(),
            source,
        })?;
        Self::from_urdf_str(&text, &path.display().to_string())
    }

    /// Loads a model from URDF text; `origin` names it in errors.
    pub fn from_urdf_str(text: &str, origin: &str) -> Result<Self> {
        let robot = urdf_rs::read_from_string(text).map_err(|e| KinError::UrdfParse {
            origin: origin.into(),
            message: e.to_string(),
        })?;
        let bad = |element: String, message: String| KinError::UrdfModel {
            origin: origin.into(),
            element,
            message,
        };
        // Root: the link that is nobody's child.
        let children: std::collections::HashSet<&str> =
            robot.joints.iter().map(|j| j.child.link.as_str()).collect();
        let roots: Vec<&str> = robot
            .links
            .iter()
            .map(|l| l.name.as_str())
            .filter(|n| !children.contains(n))
            .collect();
        if roots.len() != 1 {
            return Err(bad(
                "robot".into(),
                format!("expected one root link, found {roots:?}"),
            ));
        }
        let mut link_names = vec![roots[0].to_string()];
        let mut parents = vec![(Isometry3::identity(), None)];
        let mut chain_joints = vec![String::new()];
        let mut joint_names = Vec::new();
        let mut limits = Vec::new();
        let mut joint_origins = Vec::new();
        loop {
            let cur = link_names.last().map(String::as_str).unwrap_or_default();
            let next: Vec<&urdf_rs::Joint> = robot
                .joints
                .iter()
                .filter(|j| j.parent.link == cur)
                .collect();
            match next.len() {
                0 => break,
                1 => {}
                _ => {
                    return Err(bad(
                        format!("link '{cur}'"),
                        "branches; SILP needs a serial chain".into(),
                    ))
                }
            }
            let j = next[0];
            let origin = urdf_pose(&j.origin);
            let rev = match j.joint_type {
                urdf_rs::JointType::Fixed => None,
                urdf_rs::JointType::Revolute => {
                    let axis = *j.axis.xyz;
                    if (axis[0].abs() + axis[1].abs() + (axis[2] - 1.0).abs()) > 1e-12 {
                        return Err(bad(
                            format!("joint '{}'", j.name),
                            format!("axis {axis:?}; expected 0 0 1"),
                        ));
                    }
                    if j.limit.lower.partial_cmp(&j.limit.upper) != Some(std::cmp::Ordering::Less) {
                        return Err(bad(
                            format!("joint '{}'", j.name),
                            format!(
                                "limit lower {} is not below upper {}",
                                j.limit.lower, j.limit.upper
                            ),
                        ));
                    }
                    joint_names.push(j.name.clone());
                    limits.push(JointLimit {
                        lower: j.limit.lower,
                        upper: j.limit.upper,
                    });
                    joint_origins.push(origin);
                    Some(joint_names.len() - 1)
                }
                ref other => {
                    return Err(bad(
                        format!("joint '{}'", j.name),
                        format!("type {other:?}; only revolute and fixed"),
                    ))
                }
            };
            parents.push((origin, rev));
            chain_joints.push(j.name.clone());
            link_names.push(j.child.link.clone());
        }
        if joint_names.len() != 6 {
            return Err(bad(
                "robot".into(),
                format!(
                    "{} revolute joints in the chain; expected 6",
                    joint_names.len()
                ),
            ));
        }
        let tcp = link_names.iter().position(|n| n == "tcp").ok_or_else(|| {
            bad(
                "link 'tcp'".into(),
                "missing: the chain must end in a link named 'tcp'".into(),
            )
        })?;
        let flange = link_names
            .iter()
            .position(|n| n == "flange")
            .ok_or_else(|| bad("link 'flange'".into(), "missing".into()))?;

        let mut colliders = Vec::new();
        for (k, name) in link_names.iter().enumerate() {
            let link = robot
                .links
                .iter()
                .find(|l| &l.name == name)
                .ok_or_else(|| {
                    bad(
                        format!("link '{name}'"),
                        "referenced by a joint but not defined".into(),
                    )
                })?;
            for c in &link.collision {
                let o = urdf_pose(&c.origin);
                let shape = match &c.geometry {
                    urdf_rs::Geometry::Capsule { radius, length } => LinkShape::Capsule {
                        a: o * Point3::new(0.0, 0.0, -length / 2.0),
                        b: o * Point3::new(0.0, 0.0, length / 2.0),
                        radius: *radius,
                    },
                    urdf_rs::Geometry::Sphere { radius } => LinkShape::Capsule {
                        a: o * Point3::origin(),
                        b: o * Point3::origin(),
                        radius: *radius,
                    },
                    urdf_rs::Geometry::Box { size } => LinkShape::Cuboid {
                        origin: o,
                        half: Vector3::new(size[0], size[1], size[2]) / 2.0,
                    },
                    other => {
                        return Err(bad(
                            format!("link '{name}' collision"),
                            format!(
                                "geometry {other:?} is not supported; use capsule, sphere or box"
                            ),
                        ))
                    }
                };
                colliders.push(Collider {
                    link: k,
                    link_name: name.clone(),
                    shape,
                });
            }
        }

        // Planar parameters, checked against the UR structure the analytic IK assumes.
        let expect_rot = |i: usize, roll: f64| -> Result<()> {
            let want = UnitQuaternion::from_euler_angles(roll, 0.0, 0.0);
            if joint_origins[i].rotation.angle_to(&want) > 1e-9 {
                return Err(bad(
                    format!("joint '{}'", joint_names[i]),
                    format!("origin rotation must be roll {roll} (UR DH structure)"),
                ));
            }
            Ok(())
        };
        let half_pi = std::f64::consts::FRAC_PI_2;
        for (i, roll) in [
            (0, 0.0),
            (1, half_pi),
            (2, 0.0),
            (3, 0.0),
            (4, half_pi),
            (5, -half_pi),
        ] {
            expect_rot(i, roll)?;
        }
        let t = |i: usize| joint_origins[i].translation.vector;
        let chain_after = |from: usize, to: usize| -> Isometry3<f64> {
            (from + 1..=to).fold(Isometry3::identity(), |acc, k| acc * parents[k].0)
        };
        let wrist3 = parents.iter().position(|p| p.1 == Some(5)).unwrap_or(0);
        let to_flange = chain_after(wrist3, flange);
        let to_tcp = chain_after(flange, tcp);
        let geometry = ArmGeometry {
            d1: t(1).z,
            a2: t(2).x,
            a3: t(3).x,
            d4: t(4).z,
            d5: t(5).z,
            d6: to_flange.translation.vector.z,
            tool: to_tcp.translation.vector.z,
        };
        let lateral = [
            t(1).x,
            t(1).y,
            t(2).y,
            t(2).z,
            t(3).y,
            t(3).z,
            t(4).x,
            t(4).y,
            t(5).x,
            t(5).y,
        ];
        let offaxis = to_flange.translation.vector.xy().norm()
            + to_tcp.translation.vector.xy().norm()
            + to_flange.rotation.angle()
            + to_tcp.rotation.angle()
            + t(0).norm();
        if lateral.iter().any(|v| v.abs() > 1e-12) || offaxis > 1e-12 {
            return Err(bad(
                "robot".into(),
                "joint offsets do not follow UR's DH structure".into(),
            ));
        }
        let limits: [JointLimit; 6] = [
            limits[0], limits[1], limits[2], limits[3], limits[4], limits[5],
        ];
        Ok(Self {
            link_names,
            parents,
            chain_joints,
            joint_names,
            limits,
            colliders,
            geometry,
            tcp,
        })
    }

    /// Names of every link frame, root first, in chain order.
    pub fn link_names(&self) -> &[String] {
        &self.link_names
    }
    /// Names of the six revolute joints in order.
    pub fn joint_names(&self) -> &[String] {
        &self.joint_names
    }
    /// Limits of the six revolute joints.
    pub fn limits(&self) -> &[JointLimit; 6] {
        &self.limits
    }
    /// Limits of the three active joints (shoulder pan, shoulder lift, elbow).
    pub fn active_limits(&self) -> [JointLimit; 3] {
        [self.limits[0], self.limits[1], self.limits[2]]
    }
    /// Collision shapes of every link.
    pub fn colliders(&self) -> &[Collider] {
        &self.colliders
    }
    /// Index of the `tcp` frame in [`Self::link_names`].
    pub fn tcp_index(&self) -> usize {
        self.tcp
    }
    /// Planar UR parameters read off the chain (used by IK and the Jacobian).
    pub fn geometry(&self) -> &ArmGeometry {
        &self.geometry
    }

    /// Returns a copy with the flange→TCP distance set to `tool` (m); the gripper box is
    /// stretched to span flange to TCP. `tool` must be positive and finite.
    pub fn with_tool_length(&self, tool: f64) -> Result<Self> {
        check_finite("tool", &[tool])?;
        if tool <= 0.0 {
            return Err(KinError::UrdfModel {
                origin: "<setting>".into(),
                element: "tool length".into(),
                message: format!("{tool} m; must be positive"),
            });
        }
        let mut m = self.clone();
        let scale = tool / self.geometry.tool;
        m.parents[self.tcp].0.translation.vector.z *= scale;
        m.geometry.tool = tool;
        let gripper = self.tcp - 1;
        for c in m.colliders.iter_mut().filter(|c| c.link == gripper) {
            if let LinkShape::Cuboid { origin, half } = &mut c.shape {
                origin.translation.vector.z *= scale;
                half.z *= scale;
            }
        }
        Ok(m)
    }

    /// The joint that ends at link `k` (`0 < k <` number of links): its URDF name, its
    /// fixed origin in link `k − 1`, and the index (0..6) of the revolute joint that turns
    /// link `k` about its z axis, `None` for a fixed joint. `None` for the root and past
    /// the end.
    pub fn chain_joint(&self, k: usize) -> Option<(&str, &Isometry3<f64>, Option<usize>)> {
        if k == 0 {
            return None;
        }
        let (origin, rev) = self.parents.get(k)?;
        Some((self.chain_joints[k].as_str(), origin, *rev))
    }

    /// The pose of every link frame in its parent's (link `k − 1`; identity for the root)
    /// for six joint angles, as `/tf` publishes them: `fk_frames` is their running product.
    pub fn link_transforms(&self, q: &[f64; 6]) -> Vec<Isometry3<f64>> {
        self.parents
            .iter()
            .map(|(origin, rev)| match rev {
                Some(j) => origin * UnitQuaternion::from_axis_angle(&Vector3::z_axis(), q[*j]),
                None => *origin,
            })
            .collect()
    }

    /// Forward kinematics of every link frame for six joint angles, into `out`
    /// (length = number of links). No limit check: callers validate.
    pub fn fk_frames_into(&self, q: &[f64; 6], out: &mut [Isometry3<f64>]) {
        let mut acc = Isometry3::identity();
        for (k, (origin, rev)) in self.parents.iter().enumerate() {
            acc *= origin;
            if let Some(j) = rev {
                acc *= UnitQuaternion::from_axis_angle(&Vector3::z_axis(), q[*j]);
            }
            out[k] = acc;
        }
    }

    /// Forward kinematics of every link frame for six joint angles.
    pub fn fk_frames(&self, q: &[f64; 6]) -> Vec<Isometry3<f64>> {
        let mut out = vec![Isometry3::identity(); self.link_names.len()];
        self.fk_frames_into(q, &mut out);
        out
    }

    /// TCP position with the gripper down, for the three active joints, in closed form
    /// (the planar reduction of the DH chain; agrees with [`Self::fk_frames`]).
    #[inline]
    pub fn tcp_position(&self, active: &[f64; 3]) -> [f64; 3] {
        let g = &self.geometry;
        let (s1, c1) = active[0].sin_cos();
        let (s2, c2) = active[1].sin_cos();
        let (s23, c23) = (active[1] + active[2]).sin_cos();
        let x = g.a2 * c2 + g.a3 * c23 - g.d5;
        let y = g.a2 * s2 + g.a3 * s23 - g.d6 - g.tool;
        [c1 * x + s1 * g.d4, s1 * x - c1 * g.d4, g.d1 + y]
    }

    /// TCP position with the gripper down by the full URDF chain.
    pub fn tcp_position_chain(&self, active: &[f64; 3]) -> [f64; 3] {
        let frames = self.fk_frames(&full_joints(active));
        let p = frames[self.tcp].translation.vector;
        [p.x, p.y, p.z]
    }

    /// Checks the active joints are finite and within limits.
    pub fn check_active(&self, active: &[f64; 3]) -> Result<()> {
        check_finite("joints", active)?;
        for (joint, (&value, lim)) in active.iter().zip(self.active_limits().iter()).enumerate() {
            if value < lim.lower || value > lim.upper {
                return Err(KinError::OutOfLimits {
                    joint,
                    value,
                    lower: lim.lower,
                    upper: lim.upper,
                });
            }
        }
        Ok(())
    }
}
