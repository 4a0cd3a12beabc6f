//! The sweep's draws of B's true pose.
//!
//! Trial `i` draws from its own random stream (ChaCha8 seeded by the sweep's seed, stream
//! `i`), so a trial's pose and simulator seed do not depend on which other trials ran, in
//! what order, on how many workers or machines. The offset is uniform in distance from the
//! nominal position (0 to the maximum) and uniform in direction in the table plane; the
//! rotation about the table normal uniform in [-A, A]. Uniform in distance (not in area)
//! puts as many trials in each offset bin, which is what a success curve against offset
//! needs.

use nalgebra::{Translation3, UnitQuaternion, Vector3};
use rand::{Rng, SeedableRng};
use touchfit::math::Pose;

/// What `--draw` documents in sweep.json.
pub const DRAW_DESCRIPTION: &str = "offset uniform in distance [0, max_offset_m] and uniform in direction in the table plane; rotation about the table normal uniform in [-max_angle_deg, max_angle_deg]; trial i from ChaCha8 stream i of the seed";

/// A trial's draw.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Draw {
    /// Trial index.
    pub trial: usize,
    /// Seed of the simulator's sensor noise.
    pub sim_seed: u64,
    /// Offset of B in world x (m).
    pub dx: f64,
    /// Offset of B in world y (m).
    pub dy: f64,
    /// Rotation about the table normal (rad).
    pub angle: f64,
}

/// Trial `trial`'s draw: its own ChaCha8 stream, independent of every other trial.
#[must_use]
pub fn draw(seed: u64, trial: usize, max_offset_m: f64, max_angle_rad: f64) -> Draw {
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
    rng.set_stream(trial as u64);
    let r = max_offset_m * rng.random::<f64>();
    let phi = std::f64::consts::TAU * rng.random::<f64>();
    let angle = max_angle_rad * (2.0 * rng.random::<f64>() - 1.0);
    Draw {
        trial,
        sim_seed: rng.random::<u64>() >> 1,
        dx: r * phi.cos(),
        dy: r * phi.sin(),
        angle,
    }
}

/// The true pose of B for a draw: the nominal pose turned by `angle` about the table normal
/// through B's origin and shifted by (dx, dy) in the table plane.
#[must_use]
pub fn true_pose(nominal: &Pose, d: &Draw) -> Pose {
    let rot = UnitQuaternion::from_axis_angle(&Vector3::z_axis(), d.angle);
    let mut x = *nominal;
    x.rotation = rot * nominal.rotation;
    x.translation = Translation3::from(nominal.translation.vector + Vector3::new(d.dx, d.dy, 0.0));
    x
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn draws_are_per_trial_streams_within_range() {
        let a = draw(7, 3, 0.07, 0.5);
        assert_eq!(a, draw(7, 3, 0.07, 0.5));
        assert_ne!(a, draw(7, 4, 0.07, 0.5));
        assert_ne!(a, draw(8, 3, 0.07, 0.5));
        for i in 0..500 {
            let d = draw(1, i, 0.07, 0.5);
            assert!(d.dx.hypot(d.dy) <= 0.07 && d.angle.abs() <= 0.5);
            assert!(d.sim_seed < 1 << 63);
        }
    }

    #[test]
    fn true_pose_turns_about_the_world_z_and_shifts_in_the_plane() {
        let nominal = Pose::from_parts(
            Translation3::new(0.4, 0.0, -0.01),
            UnitQuaternion::from_axis_angle(&Vector3::x_axis(), std::f64::consts::FRAC_PI_2),
        );
        let d = Draw {
            trial: 0,
            sim_seed: 0,
            dx: 0.01,
            dy: -0.02,
            angle: 0.3,
        };
        let x = true_pose(&nominal, &d);
        assert!((x.translation.vector - Vector3::new(0.41, -0.02, -0.01)).norm() < 1e-15);
        let turn = x.rotation * nominal.rotation.inverse();
        assert!((turn.scaled_axis() - Vector3::new(0.0, 0.0, 0.3)).norm() < 1e-12);
    }
}
