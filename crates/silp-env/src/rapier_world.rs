//! A second, independent collision backend: the scene as a rapier collider world.
//!
//! The arm shapes are sensor colliders moved to each configuration; the table (a
//! half-space) and the obstacle are fixed colliders. Rapier's broad phase and narrow phase
//! ([`CollisionPipeline`]) then report which sensors intersect what. Collision groups keep
//! the base and shoulder off the table and the arm shapes off each other, as in the fast
//! path. Slower than [`crate::ArmCollision::check`]; used to cross-check it and by
//! `silp-env check --backend rapier`.

use rapier3d_f64::prelude::*;

use crate::collision::{ArmCollision, Contact, PlacedShape};
use crate::workspace::Aabb;

const ARM: Group = Group::GROUP_1;
const OBSTACLE: Group = Group::GROUP_2;
const TABLE: Group = Group::GROUP_3;
const ARM_TABLE: Group = Group::GROUP_4;

/// The scene as a rapier world.
pub struct RapierScene {
    arm: ArmCollision,
    colliders: ColliderSet,
    bodies: RigidBodySet,
    islands: IslandManager,
    broad: BroadPhaseBvh,
    narrow: NarrowPhase,
    pipeline: CollisionPipeline,
    arm_handles: Vec<ColliderHandle>,
    obstacle: ColliderHandle,
    table: ColliderHandle,
}

impl RapierScene {
    /// Builds the world for `arm`'s shapes with an obstacle `obstacle`.
    pub fn new(arm: &ArmCollision, obstacle: &Aabb) -> Self {
        let mut colliders = ColliderSet::new();
        let all = ActiveCollisionTypes::all();
        let table = colliders.insert(
            ColliderBuilder::new(SharedShape::halfspace(Vector::Z))
                .collision_groups(InteractionGroups::new(
                    TABLE,
                    ARM_TABLE,
                    InteractionTestMode::And,
                ))
                .active_collision_types(all),
        );
        let obstacle_h = colliders.insert(Self::obstacle_builder(obstacle));
        let mut arm_handles = Vec::new();
        let placed = arm.placed_shapes(&[0.0, -1.5, 1.5]);
        for (shape, table_checked) in placed.iter().zip(arm.table_checked()) {
            let builder = match shape {
                PlacedShape::Capsule { a, b, radius } => ColliderBuilder::capsule_from_endpoints(
                    Vector::new(a[0], a[1], a[2]),
                    Vector::new(b[0], b[1], b[2]),
                    *radius,
                ),
                PlacedShape::Cuboid { pose, half } => {
                    ColliderBuilder::cuboid(half[0], half[1], half[2]).position(Pose::from(*pose))
                }
            };
            let (member, filter) = if table_checked {
                (ARM | ARM_TABLE, OBSTACLE | TABLE)
            } else {
                (ARM, OBSTACLE)
            };
            arm_handles.push(
                colliders.insert(
                    builder
                        .sensor(true)
                        .active_collision_types(all)
                        .collision_groups(InteractionGroups::new(
                            member,
                            filter,
                            InteractionTestMode::And,
                        )),
                ),
            );
        }
        Self {
            arm: arm.clone(),
            colliders,
            bodies: RigidBodySet::new(),
            islands: IslandManager::new(),
            broad: BroadPhaseBvh::new(),
            narrow: NarrowPhase::new(),
            pipeline: CollisionPipeline::new(),
            arm_handles,
            obstacle: obstacle_h,
            table,
        }
    }

    fn obstacle_builder(ob: &Aabb) -> ColliderBuilder {
        let h = ob.half_extents();
        let c = ob.center();
        ColliderBuilder::cuboid(h[0], h[1], h[2])
            .translation(Vector::new(c[0], c[1], c[2]))
            .collision_groups(InteractionGroups::new(
                OBSTACLE,
                ARM,
                InteractionTestMode::And,
            ))
            .active_collision_types(ActiveCollisionTypes::all())
    }

    /// Moves the obstacle.
    pub fn set_obstacle(&mut self, ob: &Aabb) {
        if let Some(c) = self.colliders.get_mut(self.obstacle) {
            let (h, m) = (ob.half_extents(), ob.center());
            c.set_shape(SharedShape::cuboid(h[0], h[1], h[2]));
            c.set_translation(Vector::new(m[0], m[1], m[2]));
        }
    }

    /// Places the arm at `active` and reports the first contact (lowest shape index;
    /// the table before the obstacle for the same shape, as the fast path does).
    pub fn check(&mut self, active: &[f64; 3]) -> Contact {
        for (h, shape) in self.arm_handles.iter().zip(self.arm.placed_shapes(active)) {
            let Some(c) = self.colliders.get_mut(*h) else {
                continue;
            };
            match shape {
                PlacedShape::Capsule { a, b, radius } => {
                    c.set_shape(SharedShape::capsule(
                        Vector::new(a[0], a[1], a[2]),
                        Vector::new(b[0], b[1], b[2]),
                        radius,
                    ));
                    c.set_position(Pose::identity());
                }
                PlacedShape::Cuboid { pose, .. } => c.set_position(Pose::from(pose)),
            }
        }
        self.pipeline.step(
            0.0,
            &mut self.islands,
            &mut self.broad,
            &mut self.narrow,
            &mut self.bodies,
            &mut self.colliders,
            &(),
            &(),
        );
        for (i, h) in self.arm_handles.iter().enumerate() {
            if self.narrow.intersection_pair(*h, self.table) == Some(true) {
                return Contact::Table { shape: i };
            }
            if self.narrow.intersection_pair(*h, self.obstacle) == Some(true) {
                return Contact::Obstacle { shape: i };
            }
        }
        Contact::Free
    }
}
