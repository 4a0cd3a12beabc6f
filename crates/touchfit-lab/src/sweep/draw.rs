//! The sweep's draws of B's true pose.
//!
//! Trial `i` draws from its own random stream (ChaCha8 seeded by the sweep's seed, stream
//! `i`), so a trial's pose and simulator seed do not depend on which other trials ran, in
//! what order, on how many workers or machines. The offset is uniform in distance from the
//! nominal position (0 to the maximum) and uniform in direction in the table plane; the
//! rotation about the table normal uniform in [-A, A]. Uniform in distance (not in area)
//! puts as many trials in each offset bin, which is what a success curve against offset
//! needs. Six-DOF tasks (the peg board) also draw B's height, uniform in [-H, H], and a
//! tilt, uniform in angle [0, T] about a direction uniform in the table plane; these come
//! after the planar draw in the stream, so that a sweep without them draws exactly as
//! before.

use nalgebra::{Translation3, UnitQuaternion, Vector3};
use rand::{Rng, SeedableRng};
use touchfit::math::Pose;

/// What `--draw` documents in sweep.json.
pub const DRAW_DESCRIPTION: &str = "offset uniform in distance [0, max_offset_m] and uniform in direction in the table plane; rotation about the table normal uniform in [-max_angle_deg, max_angle_deg]; height uniform in [-max_height_m, max_height_m]; tilt uniform in angle [0, max_tilt_deg] about a direction uniform in the table plane; trial i from ChaCha8 stream i of the seed";

/// The ranges of the draws.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DrawRange {
    /// Largest offset in the table plane (m).
    pub max_offset_m: f64,
    /// Largest turn about the table normal (rad).
    pub max_angle_rad: f64,
    /// Largest height change (m).
    pub max_height_m: f64,
    /// Largest tilt (rad).
    pub max_tilt_rad: f64,
}

impl DrawRange {
    /// The ranges as a sweep's arguments give them, the angles in degrees.
    #[must_use]
    pub fn of_degrees(
        max_offset_m: f64,
        max_angle_deg: f64,
        max_height_m: f64,
        max_tilt_deg: f64,
    ) -> DrawRange {
        DrawRange {
            max_offset_m,
            max_angle_rad: max_angle_deg.to_radians(),
            max_height_m,
            max_tilt_rad: max_tilt_deg.to_radians(),
        }
    }
}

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
    /// Offset of B in world z (m).
    pub dz: f64,
    /// The tilt as a rotation vector in the table plane (world x, y; rad), applied after
    /// the turn, about B's origin.
    pub tilt: [f64; 2],
}

/// Trial `trial`'s draw: its own ChaCha8 stream, independent of every other trial.
#[must_use]
pub fn draw(seed: u64, trial: usize, max_offset_m: f64, max_angle_rad: f64) -> Draw {
    draw_in(
        seed,
        trial,
        &DrawRange {
            max_offset_m,
            max_angle_rad,
            max_height_m: 0.0,
            max_tilt_rad: 0.0,
        },
    )
}

/// Trial `trial`'s draw within `range`, six DOFs.
#[must_use]
pub fn draw_in(seed: u64, trial: usize, range: &DrawRange) -> Draw {
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
    rng.set_stream(trial as u64);
    let r = range.max_offset_m * rng.random::<f64>();
    let phi = std::f64::consts::TAU * rng.random::<f64>();
    let angle = range.max_angle_rad * (2.0 * rng.random::<f64>() - 1.0);
    let sim_seed = rng.random::<u64>() >> 1;
    let dz = range.max_height_m * (2.0 * rng.random::<f64>() - 1.0);
    let tilt = range.max_tilt_rad * rng.random::<f64>();
    let psi = std::f64::consts::TAU * rng.random::<f64>();
    Draw {
        trial,
        sim_seed,
        dx: r * phi.cos(),
        dy: r * phi.sin(),
        angle,
        dz,
        tilt: [tilt * psi.cos(), tilt * psi.sin()],
    }
}

/// The true pose of B for a draw: the nominal pose turned by `angle` about the table normal
/// through B's origin, then tilted by `tilt` about B's origin, and shifted by (dx, dy, dz).
#[must_use]
pub fn true_pose(nominal: &Pose, d: &Draw) -> Pose {
    let turn = UnitQuaternion::from_axis_angle(&Vector3::z_axis(), d.angle);
    let tilt = UnitQuaternion::from_scaled_axis(Vector3::new(d.tilt[0], d.tilt[1], 0.0));
    let mut x = *nominal;
    x.rotation = tilt * turn * nominal.rotation;
    x.translation = Translation3::from(nominal.translation.vector + Vector3::new(d.dx, d.dy, d.dz));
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
    fn six_dof_draws_stay_in_range_and_leave_the_planar_draw_alone() {
        let range = DrawRange {
            max_offset_m: 0.03,
            max_angle_rad: 0.35,
            max_height_m: 0.01,
            max_tilt_rad: 0.087,
        };
        for i in 0..500 {
            let d = draw_in(5, i, &range);
            let planar = draw(5, i, 0.03, 0.35);
            assert_eq!(
                (d.sim_seed, d.dx, d.dy, d.angle),
                (planar.sim_seed, planar.dx, planar.dy, planar.angle)
            );
            assert!(d.dz.abs() <= 0.01 && d.tilt[0].hypot(d.tilt[1]) <= 0.087);
            assert_eq!((planar.dz, planar.tilt), (0.0, [0.0, 0.0]));
        }
        // The tilt turns B's normal by its angle, the turn does not.
        let d = Draw {
            trial: 0,
            sim_seed: 0,
            dx: 0.0,
            dy: 0.0,
            angle: 0.3,
            dz: 0.004,
            tilt: [0.03, -0.04],
        };
        let x = true_pose(&Pose::identity(), &d);
        let normal = x.rotation * Vector3::z();
        assert!((normal.angle(&Vector3::z()) - 0.05).abs() < 1e-12);
        assert!((x.translation.vector.z - 0.004).abs() < 1e-15);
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
            dz: 0.0,
            tilt: [0.0, 0.0],
        };
        let x = true_pose(&nominal, &d);
        assert!((x.translation.vector - Vector3::new(0.41, -0.02, -0.01)).norm() < 1e-15);
        let turn = x.rotation * nominal.rotation.inverse();
        assert!((turn.scaled_axis() - Vector3::new(0.0, 0.0, 0.3)).norm() < 1e-12);
    }
}
