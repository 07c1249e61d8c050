//! The paper's dense reward (Sec. III-B "Rewards").

/// The default success radius `err` (m): SILP+ (RAS 2023) uses 0.05; the paper leaves it
/// open. Every default of the success radius (Python, the trainer, the CLI) is this one.
pub const DEFAULT_SUCCESS_RADIUS: f64 = 0.05;

/// Reward settings. Defaults: collision −10, success +1 within [`DEFAULT_SUCCESS_RADIUS`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RewardConfig {
    /// Success radius `err` (m). The paper leaves it open; SILP+ (RAS 2023) uses 0.05.
    pub success_radius: f64,
    /// Reward of a colliding transition.
    pub collision: f64,
    /// Reward of a transition that reaches the goal.
    pub success: f64,
}

impl Default for RewardConfig {
    fn default() -> Self {
        Self {
            success_radius: DEFAULT_SUCCESS_RADIUS,
            collision: -10.0,
            success: 1.0,
        }
    }
}

/// Euclidean distance between two points.
#[inline]
pub fn distance(a: &[f64], b: &[f64]) -> f64 {
    let (x, y, z) = (a[0] - b[0], a[1] - b[1], a[2] - b[2]);
    let d = (x * x + y * y + z * z).sqrt();
    if d.is_finite() {
        d
    } else {
        // The squares overflowed (coordinates beyond ~1e154): the same distance, scaled.
        x.hypot(y).hypot(z)
    }
}

impl RewardConfig {
    /// Checks the success radius is positive and the rewards finite; errors name the setting.
    pub fn validate(&self) -> crate::Result<()> {
        if !(self.success_radius.is_finite() && self.success_radius > 0.0) {
            return Err(crate::EnvError::InvalidConfig {
                field: "success_radius",
                value: self.success_radius.to_string(),
                reason: "must be positive and finite",
            });
        }
        if !(self.collision.is_finite() && self.success.is_finite()) {
            return Err(crate::EnvError::InvalidConfig {
                field: "reward",
                value: format!("{self:?}"),
                reason: "rewards must be finite",
            });
        }
        Ok(())
    }

    /// `r(s, a, s')`: `collision` if `s'` collides; `success` if `|ee' − g| < err`;
    /// otherwise `−|ee' − g|`.
    #[inline]
    pub fn reward(&self, ee_next: &[f64], goal: &[f64], collided: bool) -> f64 {
        if collided {
            return self.collision;
        }
        let d = distance(ee_next, goal);
        if d < self.success_radius {
            self.success
        } else {
            -d
        }
    }

    /// Whether `ee` is within the success radius of `goal`.
    #[inline]
    pub fn is_success(&self, ee: &[f64], goal: &[f64]) -> bool {
        distance(ee, goal) < self.success_radius
    }
}
