//! Integration tests of silp-kin: one binary, one module per concept.
#![allow(clippy::unwrap_used, reason = "tests fail loudly on errors")]
mod display_urdf;
mod fk;
mod ik;
mod jacobian;
mod transition;
mod urdf;

use rand::{Rng, SeedableRng};
use silp_kin::RobotModel;

/// Random active joints within the model's limits.
pub fn random_active(rng: &mut rand_chacha::ChaCha8Rng, robot: &RobotModel) -> [f64; 3] {
    let l = robot.active_limits();
    std::array::from_fn(|k| rng.random_range(l[k].lower..=l[k].upper))
}

/// Seeded test RNG.
pub fn rng(seed: u64) -> rand_chacha::ChaCha8Rng {
    rand_chacha::ChaCha8Rng::seed_from_u64(seed)
}
