//! The arm's joint sensors as the executor sees them, for any physics engine: the true joint
//! state goes in, encoder readings come out.
//!
//! Two models, chosen by the scene:
//! - the ideal plant's: the true position plus optional Gaussian noise, rounded to the encoder
//!   resolution; the true velocity plus optional noise;
//! - a realistic plant's ([`PlantSensing`]): the true positions of `latency` ticks ago plus the
//!   scene's noise, each motor's angle `j2mp q` rounded to whole counts and mapped back to the
//!   joints; the velocity is the difference of successive readings over the period through a
//!   first-order low-pass. The engine's joint velocity is never read.
//!
//! Noise is drawn in a fixed order from a ChaCha8 stream seeded with the sensor's seed, so a
//! run is reproducible bit for bit, and two engines fed the same true states read the same.

use crate::plant::{j2mp_inverse, PlantSensing};
use crate::scene::{Scene, SceneFault, SensorModel};
use nalgebra::SMatrix;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Normal};
use std::collections::VecDeque;
use touchfit::math::{Joints, DOF};
use touchfit::robot::RobotState;

/// The joint sensors of one run.
#[derive(Debug, Clone)]
pub struct Encoders {
    sensor: SensorModel,
    rng: ChaCha8Rng,
    period: f64,
    motor: Option<MotorEncoders>,
    /// Injected jumps: from `time` (s) on, joint index `.1` (0-based) reads `.2` rad off.
    jumps: Vec<(f64, usize, f64)>,
}

/// A realistic plant's motor encoders behind the transmission, the delay line and the
/// velocity filter.
#[derive(Debug, Clone)]
struct MotorEncoders {
    j2mp: SMatrix<f64, DOF, DOF>,
    mp2j: SMatrix<f64, DOF, DOF>,
    /// One motor count (rad of motor).
    count: f64,
    /// True joint positions, newest last; the front is what the encoders report now.
    history: VecDeque<Joints>,
    latency: usize,
    /// The previous reading and the filtered velocity.
    previous: Option<Joints>,
    velocity: Joints,
    /// Low-pass gain per tick, 1 - exp(-omega_p dt).
    gain: f64,
}

impl MotorEncoders {
    fn new(s: &PlantSensing, period: f64) -> MotorEncoders {
        let j2mp = SMatrix::<f64, DOF, DOF>::from_fn(|r, c| s.j2mp[r][c]);
        MotorEncoders {
            j2mp,
            mp2j: j2mp_inverse(&s.j2mp).expect("checked when the scene was built"),
            count: std::f64::consts::TAU / f64::from(s.encoder_counts_per_motor_rev),
            history: VecDeque::with_capacity(s.latency_ticks as usize + 2),
            latency: s.latency_ticks as usize,
            previous: None,
            velocity: Joints::zeros(),
            // The exact discretisation of the first-order low-pass for a signal held over
            // the period (libbarrett's filter is first order with this corner).
            gain: 1.0 - (-s.velocity_low_pass_rad_s * period).exp(),
        }
    }
}

impl Encoders {
    /// The sensors of `sensor` (noise, resolution, seed), through a realistic plant's motor
    /// encoders when `plant` is given; `period` is the control period (s). `plant`'s
    /// transmission must be invertible (a scene's plant is checked when it is built).
    #[must_use]
    pub fn new(sensor: &SensorModel, plant: Option<&PlantSensing>, period: f64) -> Encoders {
        Encoders {
            sensor: *sensor,
            rng: ChaCha8Rng::seed_from_u64(sensor.seed),
            period,
            motor: plant.map(|s| MotorEncoders::new(s, period)),
            jumps: Vec::new(),
        }
    }

    /// The sensors of `scene` at control period `period`: its sensor model, its plant's
    /// motor encoders if it has a realistic plant, and its injected encoder jumps.
    #[must_use]
    pub fn of_scene(scene: &Scene, period: f64) -> Encoders {
        let mut e = Encoders::new(
            &scene.sensor,
            scene.plant.as_ref().and_then(|d| d.sensing.as_ref()),
            period,
        );
        for f in &scene.faults {
            if let SceneFault::EncoderJump {
                time,
                joint,
                offset_rad,
            } = *f
            {
                e = e.with_jump(time, joint.wrapping_sub(1), offset_rad);
            }
        }
        e
    }

    /// These sensors with a jump injected: from `time` (s) on, joint `joint` (0-based)
    /// reads `offset_rad` off its truth (a realistic plant's velocity filter sees the jump
    /// as the motion it is not).
    #[must_use]
    pub fn with_jump(mut self, time: f64, joint: usize, offset_rad: f64) -> Encoders {
        self.jumps.push((time, joint, offset_rad));
        self
    }

    /// The injected offsets in force at `time`.
    fn offsets(&self, time: f64) -> Joints {
        let mut o = Joints::zeros();
        // Half a period of slack: a jump at a tick's time applies to that tick's reading.
        for &(t, j, off) in &self.jumps {
            if time >= t - 0.5 * self.period && j < DOF {
                o[j] += off;
            }
        }
        o
    }

    /// The readings at control tick `tick` of the true joint positions `q` and velocities
    /// `qd` (the latter unused by a realistic plant's sensors).
    pub fn read(&mut self, tick: u64, q: &Joints, qd: &Joints) -> RobotState {
        let time = tick as f64 * self.period;
        if self.motor.is_some() {
            return self.read_motors(time, q);
        }
        let s = self.sensor;
        let mut qs = *q;
        let mut qds = *qd;
        if s.position_noise > 0.0 {
            let n = Normal::new(0.0, s.position_noise).expect("checked non-negative");
            for v in qs.iter_mut() {
                *v += n.sample(&mut self.rng);
            }
        }
        if s.velocity_noise > 0.0 {
            let n = Normal::new(0.0, s.velocity_noise).expect("checked non-negative");
            for v in qds.iter_mut() {
                *v += n.sample(&mut self.rng);
            }
        }
        if s.quantum > 0.0 {
            for v in qs.iter_mut() {
                *v = (*v / s.quantum).round() * s.quantum;
            }
        }
        if !self.jumps.is_empty() {
            qs += self.offsets(time);
        }
        RobotState {
            time,
            q: qs,
            qd: qds,
        }
    }

    /// A realistic plant's readings (see the module notes); the scene's noise is drawn in the
    /// same stream and order as the ideal plant's.
    fn read_motors(&mut self, time: f64, q_now: &Joints) -> RobotState {
        let noise = self.sensor.position_noise;
        let mut draws = Joints::zeros();
        if noise > 0.0 {
            let n = Normal::new(0.0, noise).expect("checked non-negative");
            for v in draws.iter_mut() {
                *v = n.sample(&mut self.rng);
            }
        }
        let period = self.period;
        let offsets = self.offsets(time);
        let s = self.motor.as_mut().expect("called with motor encoders");
        s.history.push_back(*q_now);
        while s.history.len() > s.latency + 1 {
            s.history.pop_front();
        }
        let q_lagged = *s.history.front().expect("just pushed");
        let motors = s.j2mp * (q_lagged + draws);
        let counted = motors.map(|m| (m / s.count).round() * s.count);
        let q = s.mp2j * counted + offsets;
        if let Some(prev) = s.previous {
            let raw = (q - prev) / period;
            s.velocity += (raw - s.velocity) * s.gain;
        }
        s.previous = Some(q);
        RobotState {
            time,
            q,
            qd: s.velocity,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sensor(quantum: f64, noise: f64) -> SensorModel {
        SensorModel {
            quantum,
            position_noise: noise,
            velocity_noise: 0.0,
            seed: 7,
        }
    }

    #[test]
    fn ideal_readings_are_rounded_to_the_resolution() {
        let mut e = Encoders::new(&sensor(1e-3, 0.0), None, 0.002);
        let q = Joints::from([0.00049, 0.00051, -0.0012, 1.0, 0.0, 0.25, -0.3337]);
        let r = e.read(5, &q, &Joints::repeat(0.5));
        let want = [0.0, 0.001, -0.001, 1.0, 0.0, 0.25, -0.334];
        for i in 0..DOF {
            assert!((r.q[i] - want[i]).abs() < 1e-12, "joint {i}: {}", r.q[i]);
        }
        assert_eq!(r.qd, Joints::repeat(0.5));
        assert!((r.time - 0.01).abs() < 1e-15);
    }

    #[test]
    fn the_same_seed_reads_the_same_noise() {
        let q = Joints::repeat(0.3);
        let mut a = Encoders::new(&sensor(0.0, 1e-4), None, 0.002);
        let mut b = Encoders::new(&sensor(0.0, 1e-4), None, 0.002);
        for t in 0..10 {
            assert_eq!(a.read(t, &q, &q), b.read(t, &q, &q));
        }
        let r = a.read(10, &q, &q);
        assert!((r.q - q).norm() > 0.0 && (r.q - q).norm() < 1e-3);
    }

    #[test]
    fn a_jump_offsets_one_joint_from_its_time_on() {
        let q = Joints::repeat(0.3);
        let mut e = Encoders::new(&sensor(0.0, 0.0), None, 0.002).with_jump(0.01, 2, 0.05);
        for t in 0..10u64 {
            let r = e.read(t, &q, &q);
            let want = if t >= 5 { 0.35 } else { 0.3 };
            assert!((r.q[2] - want).abs() < 1e-12, "tick {t}: {}", r.q[2]);
            assert!((r.q[1] - 0.3).abs() < 1e-12);
        }
        // Behind a realistic plant's transmission the jump is in the joint reading too.
        let mut j2mp = [[0.0; DOF]; DOF];
        for (i, row) in j2mp.iter_mut().enumerate() {
            row[i] = 1.0;
        }
        let ps = PlantSensing::new(1 << 20, j2mp, 0, 1e9);
        let mut m = Encoders::new(&sensor(0.0, 0.0), Some(&ps), 0.002).with_jump(0.01, 6, -0.02);
        let before = m.read(4, &q, &q).q[6];
        let after = m.read(5, &q, &q);
        assert!(
            (after.q[6] - before + 0.02).abs() < 1e-5,
            "{before} -> {}",
            after.q[6]
        );
        assert!(
            after.qd[6] < -1.0,
            "the filter sees the jump as motion: {}",
            after.qd[6]
        );
    }

    #[test]
    fn motor_encoders_lag_count_and_difference() {
        // A unit transmission of 1000 counts a turn, 2 ticks of latency, a fast filter.
        let mut j2mp = [[0.0; DOF]; DOF];
        for (i, row) in j2mp.iter_mut().enumerate() {
            row[i] = 1.0;
        }
        let ps = PlantSensing::new(1000, j2mp, 2, 1e9);
        let mut e = Encoders::new(&sensor(0.0, 0.0), Some(&ps), 0.002);
        let count = std::f64::consts::TAU / 1000.0;
        let mut out = Vec::new();
        for t in 0..6u64 {
            // The true joint moves 0.1 rad a tick from 0.
            let q = Joints::repeat(0.1 * t as f64);
            out.push(e.read(t, &q, &Joints::repeat(1e6)));
        }
        // Reading t shows the truth of tick t - 2 (tick 0 before that), in whole counts.
        for (t, r) in out.iter().enumerate() {
            let truth = 0.1 * (t.saturating_sub(2)) as f64;
            let counted = (truth / count).round() * count;
            assert!((r.q[0] - counted).abs() < 1e-12, "tick {t}: {}", r.q[0]);
        }
        // With the filter's corner far above the tick rate the velocity is the difference.
        let v = (out[5].q[0] - out[4].q[0]) / 0.002;
        assert!(
            (out[5].qd[0] - v).abs() < 1e-9 * v.abs(),
            "{} vs {v}",
            out[5].qd[0]
        );
    }
}
