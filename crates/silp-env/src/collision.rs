//! Collision checking of an arm configuration against the table and the obstacle box.
//!
//! The fast path ([`ArmCollision::check`]) prunes each arm shape with its bounding box
//! before calling parry's exact test, and checks the table (the plane z = 0) by hand
//! (`min z − r < 0` for a capsule). [`ArmCollision::check_parry`] runs parry's generic
//! `intersection_test` on every pair with no pruning; the tests hold the two equal.
//! Self-collision is not checked (the paper does not either). The base and shoulder
//! stand on the table and are exempt from the table test.

use nalgebra::{Isometry3, Point3, Vector3};
use parry3d_f64::math::{Pose, Vector as PVector};
use parry3d_f64::query::{contact, intersection_test};
use parry3d_f64::shape::{Capsule, Cuboid, HalfSpace};
use silp_kin::{full_joints, LinkShape, RobotModel};

use crate::workspace::Aabb;

/// Most link frames a model may have (the shipped UR5e has 11).
pub const MAX_FRAMES: usize = 16;
/// Links that stand on the table and are not checked against it.
pub const TABLE_EXEMPT_LINKS: [&str; 2] = ["base_link", "shoulder_link"];

/// What a configuration touches first.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Contact {
    /// Nothing.
    Free,
    /// Arm shape `shape` (index into [`ArmCollision::shape_names`]) touches the table.
    Table {
        /// Shape index.
        shape: usize,
    },
    /// Arm shape `shape` touches the obstacle box.
    Obstacle {
        /// Shape index.
        shape: usize,
    },
}

impl Contact {
    /// `true` unless [`Contact::Free`].
    pub fn is_collision(&self) -> bool {
        !matches!(self, Contact::Free)
    }
}

#[derive(Clone, Debug)]
enum Shape {
    Capsule {
        a: Point3<f64>,
        b: Point3<f64>,
        r: f64,
    },
    Cuboid {
        origin: Isometry3<f64>,
        half: Vector3<f64>,
    },
}

#[derive(Clone, Debug)]
struct ShapeSpec {
    link: usize,
    table: bool,
    shape: Shape,
}

/// A shape of the arm placed in the world, for visualisation and reference checks.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum PlacedShape {
    /// Capsule segment ends (world) and radius.
    Capsule {
        /// First end.
        a: [f64; 3],
        /// Second end.
        b: [f64; 3],
        /// Radius.
        radius: f64,
    },
    /// Oriented box: centre pose and half extents.
    Cuboid {
        /// Centre pose in the world.
        pose: Isometry3<f64>,
        /// Half extents.
        half: [f64; 3],
    },
}

/// An arm shape near the table or the obstacle (see [`ArmCollision::proximities`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Proximity {
    /// Shape index (into [`ArmCollision::shape_names`]).
    pub shape: usize,
    /// Link frame the shape rides on.
    pub link: usize,
    /// `true` for the table, `false` for the obstacle box.
    pub table: bool,
    /// Signed distance (m): negative when penetrating.
    pub distance: f64,
    /// Witness point on the arm shape (world).
    pub point: [f64; 3],
    /// Unit normal pointing from the table/obstacle towards the arm.
    pub normal: [f64; 3],
}

/// The arm's collision shapes, prepared for fast checks.
#[derive(Clone, Debug)]
pub struct ArmCollision {
    robot: RobotModel,
    shapes: Vec<ShapeSpec>,
    names: Vec<String>,
}

fn to_pose(iso: &Isometry3<f64>) -> Pose {
    Pose::from(*iso)
}

/// parry's exact test; an unsupported pair counts as touching (never happens for the
/// capsule/cuboid/half-space pairs used here).
fn touches(
    p1: &Pose,
    g1: &dyn parry3d_f64::shape::Shape,
    p2: &Pose,
    g2: &dyn parry3d_f64::shape::Shape,
) -> bool {
    intersection_test(p1, g1, p2, g2)
        .map(|h| h.intersecting)
        .unwrap_or(true)
}

/// World bounding box of a capsule with segment ends `a`, `b` and radius `r`.
#[inline]
fn capsule_bbox(a: &Point3<f64>, b: &Point3<f64>, r: f64) -> Aabb {
    Aabb {
        min: [a.x.min(b.x) - r, a.y.min(b.y) - r, a.z.min(b.z) - r],
        max: [a.x.max(b.x) + r, a.y.max(b.y) + r, a.z.max(b.z) + r],
    }
}

/// World bounding box of an oriented box (centre `pose`, half extents `half`).
#[inline]
fn cuboid_bbox(pose: &Isometry3<f64>, half: &Vector3<f64>) -> Aabb {
    let m = pose.rotation.to_rotation_matrix();
    let m = m.matrix();
    let ext: [f64; 3] =
        std::array::from_fn(|row| (0..3).map(|col| m[(row, col)].abs() * half[col]).sum());
    let c = pose.translation.vector;
    Aabb {
        min: [c.x - ext[0], c.y - ext[1], c.z - ext[2]],
        max: [c.x + ext[0], c.y + ext[1], c.z + ext[2]],
    }
}

fn pv(p: &Point3<f64>) -> PVector {
    PVector::new(p.x, p.y, p.z)
}

impl ArmCollision {
    /// Prepares the shapes of `robot`. Errors if the model has more than [`MAX_FRAMES`]
    /// link frames.
    pub fn new(robot: &RobotModel) -> crate::Result<Self> {
        if robot.link_names().len() > MAX_FRAMES {
            return Err(crate::EnvError::InvalidConfig {
                field: "urdf links",
                value: robot.link_names().len().to_string(),
                reason: "more link frames than the collision checker supports (16)",
            });
        }
        let mut shapes = Vec::new();
        let mut names = Vec::new();
        for (i, c) in robot.colliders().iter().enumerate() {
            let table = !TABLE_EXEMPT_LINKS.contains(&c.link_name.as_str());
            let shape = match &c.shape {
                LinkShape::Capsule { a, b, radius } => Shape::Capsule {
                    a: *a,
                    b: *b,
                    r: *radius,
                },
                LinkShape::Cuboid { origin, half } => Shape::Cuboid {
                    origin: *origin,
                    half: *half,
                },
            };
            shapes.push(ShapeSpec {
                link: c.link,
                table,
                shape,
            });
            names.push(format!("{}#{}", c.link_name, i));
        }
        Ok(Self {
            robot: robot.clone(),
            shapes,
            names,
        })
    }

    /// The robot model the shapes belong to.
    pub fn robot(&self) -> &RobotModel {
        &self.robot
    }

    /// Names of the shapes (`link#index`), indexed like [`Contact`]'s `shape`.
    pub fn shape_names(&self) -> &[String] {
        &self.names
    }

    fn frames(&self, active: &[f64; 3]) -> [Isometry3<f64>; MAX_FRAMES] {
        let mut frames = [Isometry3::identity(); MAX_FRAMES];
        let n = self.robot.link_names().len();
        self.robot
            .fk_frames_into(&full_joints(active), &mut frames[..n]);
        frames
    }

    /// Every arm shape placed in the world for the active joints.
    pub fn placed_shapes(&self, active: &[f64; 3]) -> Vec<PlacedShape> {
        let frames = self.frames(active);
        self.shapes
            .iter()
            .map(|s| match &s.shape {
                Shape::Capsule { a, b, r } => {
                    let (a, b) = (frames[s.link] * a, frames[s.link] * b);
                    PlacedShape::Capsule {
                        a: [a.x, a.y, a.z],
                        b: [b.x, b.y, b.z],
                        radius: *r,
                    }
                }
                Shape::Cuboid { origin, half } => PlacedShape::Cuboid {
                    pose: frames[s.link] * origin,
                    half: [half.x, half.y, half.z],
                },
            })
            .collect()
    }

    /// Whether each shape is tested against the table.
    pub fn table_checked(&self) -> Vec<bool> {
        self.shapes.iter().map(|s| s.table).collect()
    }

    /// Fast check: the first contact of the arm at `active` with the table or `obstacle`.
    pub fn check(&self, active: &[f64; 3], obstacle: &Aabb) -> Contact {
        let frames = self.frames(active);
        let (ob_half, ob_c) = (obstacle.half_extents(), obstacle.center());
        let ob_shape = Cuboid::new(PVector::new(ob_half[0], ob_half[1], ob_half[2]));
        let ob_pose = Pose::translation(ob_c[0], ob_c[1], ob_c[2]);
        for (i, s) in self.shapes.iter().enumerate() {
            let f = &frames[s.link];
            match &s.shape {
                Shape::Capsule { a, b, r } => {
                    let (a, b) = (f * a, f * b);
                    let bb = capsule_bbox(&a, &b, *r);
                    if s.table && bb.min[2] < 0.0 {
                        return Contact::Table { shape: i };
                    }
                    if !bb.overlaps(obstacle) {
                        continue;
                    }
                    if touches(
                        &Pose::identity(),
                        &Capsule::new(pv(&a), pv(&b), *r),
                        &ob_pose,
                        &ob_shape,
                    ) {
                        return Contact::Obstacle { shape: i };
                    }
                }
                Shape::Cuboid { origin, half } => {
                    let pose = f * origin;
                    let bb = cuboid_bbox(&pose, half);
                    if s.table && bb.min[2] < 0.0 {
                        return Contact::Table { shape: i };
                    }
                    if !bb.overlaps(obstacle) {
                        continue;
                    }
                    if touches(
                        &to_pose(&pose),
                        &Cuboid::new(PVector::new(half.x, half.y, half.z)),
                        &ob_pose,
                        &ob_shape,
                    ) {
                        return Contact::Obstacle { shape: i };
                    }
                }
            }
        }
        Contact::Free
    }

    /// Every arm shape whose signed distance to the obstacle or the table is below
    /// `within` (m), with parry's witness points and normals (`query::contact`).
    pub fn proximities(&self, active: &[f64; 3], obstacle: &Aabb, within: f64) -> Vec<Proximity> {
        let frames = self.frames(active);
        let (h, c) = (obstacle.half_extents(), obstacle.center());
        let ob = Cuboid::new(PVector::new(h[0], h[1], h[2]));
        let ob_pose = Pose::translation(c[0], c[1], c[2]);
        let grown = Aabb {
            min: std::array::from_fn(|k| obstacle.min[k] - within),
            max: std::array::from_fn(|k| obstacle.max[k] + within),
        };
        let table = HalfSpace::new(PVector::Z);
        let mut out = Vec::new();
        for (i, s) in self.shapes.iter().enumerate() {
            let f = &frames[s.link];
            let (pose, shape, bb): (Pose, Box<dyn parry3d_f64::shape::Shape>, Aabb) = match &s.shape
            {
                Shape::Capsule { a, b, r } => {
                    let (a, b) = (f * a, f * b);
                    let bb = capsule_bbox(&a, &b, *r);
                    (
                        Pose::identity(),
                        Box::new(Capsule::new(pv(&a), pv(&b), *r)),
                        bb,
                    )
                }
                Shape::Cuboid { origin, half } => {
                    let pose = f * origin;
                    let bb = cuboid_bbox(&pose, half);
                    (
                        to_pose(&pose),
                        Box::new(Cuboid::new(PVector::new(half.x, half.y, half.z))),
                        bb,
                    )
                }
            };
            let mut near =
                |other_pose: &Pose, other: &dyn parry3d_f64::shape::Shape, is_table: bool| {
                    if let Ok(Some(k)) = contact(&pose, shape.as_ref(), other_pose, other, within) {
                        out.push(Proximity {
                            shape: i,
                            link: s.link,
                            table: is_table,
                            distance: k.dist,
                            point: [k.point1.x, k.point1.y, k.point1.z],
                            normal: [k.normal2.x, k.normal2.y, k.normal2.z],
                        });
                    }
                };
            if s.table && bb.min[2] < within {
                near(&Pose::identity(), &table, true);
            }
            if bb.overlaps(&grown) {
                near(&ob_pose, &ob, false);
            }
        }
        out
    }

    /// `J[i][k] = ∂p_i/∂j_k` for points fixed to link frames (world coordinates at
    /// `active`), by central differences of the chain FK (step 1e-6 rad; error ~1e-9).
    /// The gripper-down wrist follows the active joints, so its coupling is included.
    pub fn point_jacobians(
        &self,
        active: &[f64; 3],
        points: &[(usize, [f64; 3])],
    ) -> Vec<[[f64; 3]; 3]> {
        const H: f64 = 1e-6;
        if points.is_empty() {
            return Vec::new(); // far from everything: skip the seven FK evaluations
        }
        let frames = self.frames(active);
        let local: Vec<Point3<f64>> = points
            .iter()
            .map(|(link, p)| frames[*link].inverse_transform_point(&Point3::new(p[0], p[1], p[2])))
            .collect();
        let mut jac = vec![[[0.0; 3]; 3]; points.len()];
        for k in 0..3 {
            let (mut hi, mut lo) = (*active, *active);
            hi[k] += H;
            lo[k] -= H;
            let (fh, fl) = (self.frames(&hi), self.frames(&lo));
            for (n, ((link, _), pl)) in points.iter().zip(&local).enumerate() {
                let d = (fh[*link] * pl - fl[*link] * pl) / (2.0 * H);
                for i in 0..3 {
                    jac[n][i][k] = d[i];
                }
            }
        }
        jac
    }

    /// Reference check: parry's generic `intersection_test` of every arm shape against
    /// the obstacle cuboid and the table half-space, without pruning.
    pub fn check_parry(&self, active: &[f64; 3], obstacle: &Aabb) -> Contact {
        let frames = self.frames(active);
        let h = obstacle.half_extents();
        let c = obstacle.center();
        let ob = Cuboid::new(PVector::new(h[0], h[1], h[2]));
        let ob_pose = Pose::translation(c[0], c[1], c[2]);
        let table = HalfSpace::new(PVector::Z);
        let table_pose = Pose::identity();
        for (i, s) in self.shapes.iter().enumerate() {
            let f = &frames[s.link];
            let (pose, shape): (Pose, Box<dyn parry3d_f64::shape::Shape>) = match &s.shape {
                Shape::Capsule { a, b, r } => (
                    Pose::identity(),
                    Box::new(Capsule::new(pv(&(f * a)), pv(&(f * b)), *r)),
                ),
                Shape::Cuboid { origin, half } => (
                    to_pose(&(f * origin)),
                    Box::new(Cuboid::new(PVector::new(half.x, half.y, half.z))),
                ),
            };
            let hit = |p2: &Pose, g2: &dyn parry3d_f64::shape::Shape| {
                touches(&pose, shape.as_ref(), p2, g2)
            };
            if s.table && hit(&table_pose, &table) {
                return Contact::Table { shape: i };
            }
            if hit(&ob_pose, &ob) {
                return Contact::Obstacle { shape: i };
            }
        }
        Contact::Free
    }
}
