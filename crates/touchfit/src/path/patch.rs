//! Patching a new plan onto the joints where the last move ended (4.4).
//!
//! The conversion works backwards from the goal, so the first knot of a replanned path
//! C_S need not equal the configuration C_p where the exploratory move stopped. Either a
//! straight joint-space segment joins C_p to C_S, or the plan is entered at the knot
//! closest to C_p in Manhattan distance, C_min, skipping the knots before it.

use super::timing::TimedKnots;
use super::PathError;
use crate::math::{manhattan, Joints, DOF};

/// How to join the current joints to a new plan.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum PatchMode {
    /// Straight joint-space segment from the current joints to the first knot.
    Straight,
    /// Straight segment to the closest (Manhattan) knot, skipping the knots before it.
    SkipToClosest,
}

/// A patched plan.
#[derive(Debug, Clone, PartialEq)]
pub struct Patched {
    /// The current joints at t = 0, then the plan's knots from `entry` on, shifted in time.
    pub knots: TimedKnots,
    /// Index of the plan's knot the link joins (0 for [`PatchMode::Straight`]).
    pub entry: usize,
    /// Duration of the joint-space link (s): the slowest joint at its speed limit.
    pub link_duration: f64,
}

/// The knot of `joints` closest to `current` in Manhattan distance (the first on ties),
/// with that distance; `None` for no knots.
#[must_use]
pub fn closest_knot(current: &Joints, joints: &[Joints]) -> Option<(usize, f64)> {
    let mut best: Option<(usize, f64)> = None;
    for (k, q) in joints.iter().enumerate() {
        let d = manhattan(current, q);
        if best.is_none_or(|(_, bd)| d < bd) {
            best = Some((k, d));
        }
    }
    best
}

/// Joins `current` (C_p) to the timed plan `plan` (4.4). The link is a straight line in
/// joint space timed so that its fastest joint moves at `joint_speed` (a linear segment's
/// speed is constant; the spline fitted afterwards ([`super::JointSpline::fit`]) slows it
/// where its ends accelerate). When `current` already equals the entry knot no link is
/// added.
pub fn patch(
    current: &Joints,
    plan: &TimedKnots,
    mode: PatchMode,
    joint_speed: &Joints,
) -> Result<Patched, PathError> {
    if !current.iter().all(|v| v.is_finite()) {
        return Err(PathError::NonFiniteJoints { knot: 0 });
    }
    for v in joint_speed.iter() {
        super::positive("max joint speed", *v)?;
    }
    if plan.joints.is_empty() || plan.times.len() != plan.joints.len() {
        return Err(PathError::TooFewKnots {
            found: plan.joints.len().min(plan.times.len()),
            min: 1,
        });
    }
    let entry = match mode {
        PatchMode::Straight => 0,
        PatchMode::SkipToClosest => closest_knot(current, &plan.joints).map_or(0, |(k, _)| k),
    };
    let target = plan.joints[entry];
    let link_duration = (0..DOF)
        .map(|j| (target[j] - current[j]).abs() / joint_speed[j])
        .fold(0.0, f64::max);
    let t0 = plan.times[entry];
    let mut times = Vec::with_capacity(plan.joints.len() - entry + 1);
    let mut joints = Vec::with_capacity(times.capacity());
    if link_duration > 0.0 {
        times.push(0.0);
        joints.push(*current);
    }
    for k in entry..plan.joints.len() {
        times.push(plan.times[k] - t0 + link_duration);
        joints.push(plan.joints[k]);
    }
    Ok(Patched {
        knots: TimedKnots { times, joints },
        entry,
        link_duration,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn plan() -> TimedKnots {
        TimedKnots {
            times: vec![1.0, 1.5, 2.0, 2.5],
            joints: (0..4).map(|k| Joints::repeat(0.1 * k as f64)).collect(),
        }
    }

    #[test]
    fn straight_link_is_timed_by_the_slowest_joint() {
        let mut c = Joints::zeros();
        c[3] = -0.4; // joint 4 is 0.4 rad from the first knot
        let lim = Joints::repeat(0.5);
        let p = patch(&c, &plan(), PatchMode::Straight, &lim).unwrap();
        assert_eq!(p.entry, 0);
        assert!((p.link_duration - 0.8).abs() < 1e-15);
        assert_eq!(p.knots.joints.len(), 5);
        assert_eq!(p.knots.joints[0], c);
        // Times: 0, then the plan's shifted so that its first knot is at the link's end.
        let want = [0.0, 0.8, 1.3, 1.8, 2.3];
        for (t, w) in p.knots.times.iter().zip(want) {
            assert!((t - w).abs() < 1e-12);
        }
        assert!(p.knots.max_speed_ratio(&lim) <= 1.0 + 1e-12);
    }

    #[test]
    fn skip_enters_at_the_manhattan_closest_knot() {
        let c = Joints::repeat(0.21);
        let lim = Joints::repeat(1.0);
        let p = patch(&c, &plan(), PatchMode::SkipToClosest, &lim).unwrap();
        // Brute force: knot 2 (0.2 each) is closest.
        let d: Vec<f64> = plan().joints.iter().map(|q| manhattan(q, &c)).collect();
        let best = (0..4).min_by(|a, b| d[*a].total_cmp(&d[*b])).unwrap();
        assert_eq!(p.entry, best);
        assert_eq!(best, 2);
        assert_eq!(p.knots.joints.len(), 3);
        assert!((p.link_duration - 0.01).abs() < 1e-12);
        // Starting exactly on a knot adds no link.
        let p = patch(
            &Joints::repeat(0.1),
            &plan(),
            PatchMode::SkipToClosest,
            &lim,
        )
        .unwrap();
        assert_eq!(
            (p.entry, p.link_duration, p.knots.joints.len()),
            (1, 0.0, 3)
        );
        assert_eq!(p.knots.times[0], 0.0);
    }
}
