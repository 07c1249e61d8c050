//! The end-effector workspace and the axis-aligned boxes of the scene.

/// An axis-aligned box `[min, max]` (m).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Aabb {
    /// Lower corner.
    pub min: [f64; 3],
    /// Upper corner.
    pub max: [f64; 3],
}

impl Aabb {
    /// The box centred at `c` with full sizes `size`.
    pub fn from_center_size(c: [f64; 3], size: [f64; 3]) -> Self {
        Self {
            min: std::array::from_fn(|k| c[k] - size[k] / 2.0),
            max: std::array::from_fn(|k| c[k] + size[k] / 2.0),
        }
    }
    /// Centre point.
    pub fn center(&self) -> [f64; 3] {
        std::array::from_fn(|k| 0.5 * (self.min[k] + self.max[k]))
    }
    /// Half extents.
    pub fn half_extents(&self) -> [f64; 3] {
        std::array::from_fn(|k| 0.5 * (self.max[k] - self.min[k]))
    }
    /// Whether `p` lies inside or on the boundary.
    #[inline]
    pub fn contains(&self, p: &[f64; 3]) -> bool {
        (0..3).all(|k| p[k] >= self.min[k] && p[k] <= self.max[k])
    }
    /// Whether two boxes overlap (touching counts as overlapping).
    #[inline]
    pub fn overlaps(&self, o: &Aabb) -> bool {
        (0..3).all(|k| self.min[k] <= o.max[k] && o.min[k] <= self.max[k])
    }
    /// Checks the box can serve as a workspace: finite, with min < max on every axis.
    pub fn validate_workspace(&self) -> crate::Result<()> {
        if (0..3).any(|k| {
            !(self.min[k].is_finite() && self.max[k].is_finite() && self.min[k] < self.max[k])
        }) {
            return Err(crate::EnvError::InvalidConfig {
                field: "workspace",
                value: format!("{self:?}"),
                reason: "needs finite min < max on every axis",
            });
        }
        Ok(())
    }
    /// The paper's obstacle encoding `(xmin, xmax, ymin, ymax, zmin, zmax)`.
    pub fn to_paper(&self) -> [f64; 6] {
        [
            self.min[0],
            self.max[0],
            self.min[1],
            self.max[1],
            self.min[2],
            self.max[2],
        ]
    }
    /// Inverse of [`Self::to_paper`].
    pub fn from_paper(b: &[f64]) -> Self {
        Self {
            min: [b[0], b[2], b[4]],
            max: [b[1], b[3], b[5]],
        }
    }
    /// A point drawn uniformly inside the box.
    pub fn sample(&self, rng: &mut impl rand::Rng) -> [f64; 3] {
        std::array::from_fn(|k| {
            if self.max[k] > self.min[k] {
                rng.random_range(self.min[k]..=self.max[k])
            } else {
                self.min[k]
            }
        })
    }
}

/// The paper's end-effector workspace, in the robot base frame (Sec. V-A):
/// x ∈ [0, 0.8], y ∈ [−0.3, 0.8], z ∈ [0, 0.6] m. The table top is the plane z = 0.
pub const WORKSPACE: Aabb = Aabb {
    min: [0.0, -0.3, 0.0],
    max: [0.8, 0.8, 0.6],
};
