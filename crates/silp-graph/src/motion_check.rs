//! Validity of configurations and of straight joint-space motions between them, by the
//! environment's own rules (table, obstacle box, TCP inside the workspace).

use silp_env::{Aabb, ArmCollision};
use silp_kin::ACTION_SCALE;

use crate::error::{GraphError, Result};

/// Default interpolation resolution (rad): the largest joint change between two checked
/// configurations of a motion. At the UR5e's ~0.9 m reach 0.02 rad moves the TCP by at most
/// ~2 cm, well under the 5 cm link radii and 20 cm obstacle.
pub const DEFAULT_RESOLUTION: f64 = 0.02;

/// Checks configurations and straight joint-space segments against one scene.
///
/// A configuration is valid when its TCP lies inside the workspace and no arm shape
/// touches the table or the obstacle ([`ArmCollision::check`]): the same test the env's
/// step makes, so a checked motion never collides when executed.
///
/// A segment `a → b` is checked at `M` evenly spaced interior configurations `a + (k/M)(b −
/// a)`, `k = 1..M−1` (the ends are the caller's nodes, valid already). `M` is the smallest
/// multiple of `n_act = ceil(max|b − a| / 0.125)` (the action steps [`crate::prm_actions`]
/// splits the segment into) that is at least `ceil(max|b − a| / resolution)`, so every
/// configuration the scripted expert stops at is one of the checked ones, and no two checked
/// configurations are more than `resolution` apart in any joint.
#[derive(Clone, Debug)]
pub struct MotionChecker {
    arm: ArmCollision,
    workspace: Aabb,
    resolution: f64,
}

/// Number of action steps of at most `ACTION_SCALE` per joint covering a joint change of
/// `max_delta` (0 for no change). A tolerance of 1e-9 keeps an exact multiple of 0.125 from
/// rounding up to one extra step.
pub(crate) fn action_steps(max_delta: f64) -> usize {
    if max_delta <= 0.0 {
        return 0;
    }
    ((max_delta / ACTION_SCALE - 1e-9).ceil().max(1.0)) as usize
}

impl MotionChecker {
    /// A checker for `arm` in `workspace` at `resolution` rad. Errors unless `resolution` is
    /// positive and finite.
    pub fn new(arm: ArmCollision, workspace: Aabb, resolution: f64) -> Result<Self> {
        if !(resolution.is_finite() && resolution > 0.0) {
            return Err(GraphError::InvalidConfig {
                field: "resolution",
                value: resolution.to_string(),
                reason: "must be positive and finite (rad)",
            });
        }
        Ok(Self {
            arm,
            workspace,
            resolution,
        })
    }

    /// The collision shapes.
    pub fn arm(&self) -> &ArmCollision {
        &self.arm
    }
    /// The TCP workspace.
    pub fn workspace(&self) -> &Aabb {
        &self.workspace
    }
    /// The interpolation resolution (rad).
    pub fn resolution(&self) -> f64 {
        self.resolution
    }

    /// Whether `q` is valid: TCP inside the workspace and no contact with table or obstacle.
    #[inline]
    pub fn config_free(&self, q: &[f64; 3], obstacle: &Aabb) -> bool {
        self.workspace.contains(&self.arm.robot().tcp_position(q))
            && !self.arm.check(q, obstacle).is_collision()
    }

    /// `M`, the number of sub-segments [`Self::segment_free`] splits `a → b` into (0 when
    /// `a == b`).
    pub fn subdivisions(&self, a: &[f64; 3], b: &[f64; 3]) -> usize {
        let m = (0..3).map(|k| (b[k] - a[k]).abs()).fold(0.0, f64::max);
        let n_act = action_steps(m);
        if n_act == 0 {
            return 0;
        }
        let n_res = (m / self.resolution).ceil() as usize;
        n_act * n_res.div_ceil(n_act).max(1)
    }

    /// Whether every interior checked configuration of the straight joint-space segment
    /// `a → b` is valid (see the type's docs for which are checked). The ends are not
    /// checked. Returns the number of configurations checked in `checks`.
    pub fn segment_free_counted(
        &self,
        a: &[f64; 3],
        b: &[f64; 3],
        obstacle: &Aabb,
        checks: &mut usize,
    ) -> bool {
        let m = self.subdivisions(a, b);
        for k in 1..m {
            let t = k as f64 / m as f64;
            let q: [f64; 3] = std::array::from_fn(|j| a[j] + t * (b[j] - a[j]));
            *checks += 1;
            if !self.config_free(&q, obstacle) {
                return false;
            }
        }
        true
    }

    /// [`Self::segment_free_counted`] without the count.
    pub fn segment_free(&self, a: &[f64; 3], b: &[f64; 3], obstacle: &Aabb) -> bool {
        let mut n = 0;
        self.segment_free_counted(a, b, obstacle, &mut n)
    }
}
