//! Conversion of a Cartesian path into joint knots, backwards from the goal (3.2.1), with
//! the singularity check of 3.2.2 (Eqs. 26-29).

use super::cartesian::CartesianPath;
use super::PathError;
use crate::kinematics::{
    closest_ik, fk, grasp_posture, DhChain, Frame, SearchMethod, SearchOptions, WamIk,
};
use crate::math::{rotation_angle_between, rotation_cos_angle, Joints, Pose, DOF};
use crate::model::ArmModel;

/// Where the goal configuration Theta_G comes from (3.2.1).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Goal {
    /// The caller's configuration, used exactly. Its FK must reproduce the goal knot within
    /// [`ConvertOptions::goal_tolerance`] and it must lie inside the joint limits.
    Joints(Joints),
    /// The closest-IK solution of the goal knot to this reference configuration.
    Closest(Joints),
    /// The grasp-posture heuristic of 3.2.1 ([`grasp_posture`]): links pushed away from the
    /// held part. The reference only resolves free angles at singular poses.
    GraspPosture(Joints),
}

/// Parameters of the singularity check (3.2.2).
///
/// Eq. 26 samples the joint-space segment `Theta(j) = Theta_i + j/n (Theta_{i-1} - Theta_i)`;
/// here `n = clamp(ceil(samples_per_rad * max_k |dTheta_k|), min_samples, max_samples)`, so a
/// smooth step of 0.01 rad gets `min_samples` while a flip of a wrist joint by pi gets a
/// sample every 0.01 rad of its motion, enough to see the end-effector swing away.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SingularityOptions {
    /// Rounding allowance of Eqs. 27 and 29 (1e-8 for f64, as the dissertation suggests).
    pub epsilon: f64,
    /// Samples per radian of the largest joint change of a segment.
    pub samples_per_rad: f64,
    /// Fewest samples per segment.
    pub min_samples: usize,
    /// Most samples per segment.
    pub max_samples: usize,
    /// Dead band (m) around the earlier knot's position inside which Eq. 27 is not applied.
    ///
    /// Why: on a pure rotation about the tool-plate origin `P_{i-1} = P_i`, and linear
    /// joint interpolation moves the origin off it by a second-order amount (about
    /// `|dTheta|^2 * 0.5 m`, 1e-5 m for a 0.005 rad step) that rises and falls again;
    /// Eq. 27 would flag that as a singularity although no step of the arm goes the wrong
    /// way. 1e-4 m is far below any swing a branch flip causes (centimetres).
    pub position_floor: f64,
    /// Dead band (rad) around the earlier knot's orientation for Eq. 29, for the same
    /// reason on pure translations (the second-order wobble there is ~1e-5 rad).
    pub angle_floor: f64,
}

impl Default for SingularityOptions {
    fn default() -> Self {
        SingularityOptions {
            epsilon: 1e-8,
            samples_per_rad: 100.0,
            min_samples: 8,
            max_samples: 4096,
            position_floor: 1e-4,
            angle_floor: 1e-4,
        }
    }
}

/// Parameters of [`convert_path`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ConvertOptions {
    /// The closest-IK search for each earlier knot (3.2.1). Local search with refinement by
    /// default: at the wrist singularity the grid-only local search can jump between grid
    /// values of theta3 that the singularity check then flags, while the refined search
    /// follows the continuous optimum. When it finds nothing the exhaustive search is tried
    /// before the knot is called unreachable.
    pub method: SearchMethod,
    /// Parameters of the closest-IK searches.
    pub search: SearchOptions,
    /// Parameters of the singularity check.
    pub singularity: SingularityOptions,
    /// Tolerance (m and rad) for a caller's goal configuration ([`Goal::Joints`]).
    pub goal_tolerance: f64,
}

impl Default for ConvertOptions {
    fn default() -> Self {
        ConvertOptions {
            method: SearchMethod::Refined,
            search: SearchOptions::default(),
            singularity: SingularityOptions::default(),
            goal_tolerance: 1e-6,
        }
    }
}

/// Why the backwards conversion stopped.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum SingularityReason {
    /// The earlier knot has no IK solution inside the joint limits.
    Unreachable,
    /// Eq. 27: the position moved away from the earlier knot along the segment.
    Position,
    /// Eq. 29: the orientation turned away from the earlier knot along the segment.
    Orientation,
}

impl SingularityReason {
    /// The name used in files: "unreachable", "position", "orientation".
    #[must_use]
    pub fn as_str(&self) -> &'static str {
        match self {
            SingularityReason::Unreachable => "unreachable",
            SingularityReason::Position => "position",
            SingularityReason::Orientation => "orientation",
        }
    }
}

impl std::fmt::Display for SingularityReason {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.as_str())
    }
}

/// Where a segment failed the check of Eqs. 27/29.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SegmentFault {
    /// Eq. 27 (position) or Eq. 29 (orientation).
    pub reason: SingularityReason,
    /// The sample `j` of Eq. 26 where the condition held (1..=n).
    pub sample: usize,
    /// The number of samples `n`.
    pub samples: usize,
    /// Position distance (m) to the earlier knot at samples j-1 and j.
    pub distance: (f64, f64),
    /// Orientation angle (rad) to the earlier knot at samples j-1 and j.
    pub angle: (f64, f64),
}

/// Where and why the backwards conversion stopped.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Singularity {
    /// The segment `(i-1, i)`: knot `i` is the first valid knot, `i-1` could not be joined.
    pub between: (usize, usize),
    /// Why.
    pub reason: SingularityReason,
    /// The failing sample for Eqs. 27/29; `None` for an unreachable knot.
    pub fault: Option<SegmentFault>,
}

/// The result of [`convert_path`]: the valid tail Theta_s..Theta_G (3.2.2) and how the
/// conversion went.
#[derive(Debug, Clone, PartialEq)]
pub struct Conversion {
    /// s: index of the first knot of the valid tail (0 when the whole path converted).
    pub valid_from: usize,
    /// Joint knots for path knots `valid_from..=G`, in path order.
    pub joints: Vec<Joints>,
    /// Why the tail starts at `valid_from > 0`; `None` when the whole path converted.
    pub singularity: Option<Singularity>,
    /// Analytic IK evaluations (one theta3 each) over all searches, the goal's included.
    pub ik_evaluations: usize,
    /// Knots for which the local search found nothing and the exhaustive search was run.
    pub fallbacks: usize,
}

impl Conversion {
    /// Whether the whole path converted (no singularity, `valid_from == 0`).
    #[must_use]
    pub fn is_complete(&self) -> bool {
        self.singularity.is_none()
    }

    /// The joint knot of path knot `index`, if it is in the valid tail.
    #[must_use]
    pub fn knot_joints(&self, index: usize) -> Option<&Joints> {
        index
            .checked_sub(self.valid_from)
            .and_then(|k| self.joints.get(k))
    }
}

/// The singularity check of one segment (Eqs. 26-29): interpolate linearly in joint space
/// from `q_later` (Theta_i) to `q_earlier` (Theta_{i-1}), FK every sample and return the
/// first sample where the position distance (Eq. 27) or the orientation angle (Eqs. 28-29)
/// to the earlier knot `x_earlier` (T_{i-1}) grows by more than epsilon, outside the dead
/// bands of [`SingularityOptions`]. `None`: the segment is free of singularities.
#[must_use]
pub fn check_segment(
    model: &ArmModel,
    q_later: &Joints,
    q_earlier: &Joints,
    x_earlier: &Pose,
    opts: &SingularityOptions,
) -> Option<SegmentFault> {
    let dq = q_earlier - q_later;
    let span = dq.abs().max();
    let n = ((span * opts.samples_per_rad).ceil() as usize)
        .clamp(opts.min_samples.max(1), opts.max_samples.max(1));
    let p_target = x_earlier.translation.vector;
    let r_target = x_earlier.rotation.to_rotation_matrix().into_inner();
    let cos_floor = opts.angle_floor.cos();
    let measure = |f: &Frame| ((f.p - p_target).norm(), rotation_cos_angle(&f.r, &r_target));
    // The samples' DH angles step by a constant dTheta/n, so their sines and cosines follow by
    // the angle-sum rule, recomputed afresh every REANCHOR samples so that rounding cannot build
    // up (each FK then costs its products only, not seven sin_cos).
    const REANCHOR: usize = 16;
    let chain = DhChain::new(&model.dh);
    let th0 = chain.angles(q_later);
    let step: [(f64, f64); DOF] = std::array::from_fn(|i| (dq[i] / n as f64).sin_cos());
    let mut sc: [(f64, f64); DOF] = std::array::from_fn(|i| th0[i].sin_cos());
    let (mut d_prev, mut c_prev) = measure(&chain.frame_sin_cos(&sc));
    for j in 1..=n {
        if j % REANCHOR == 0 {
            let th = chain.angles(&(q_later + dq * (j as f64 / n as f64)));
            sc = std::array::from_fn(|i| th[i].sin_cos());
        } else {
            for (v, &(sd, cd)) in sc.iter_mut().zip(&step) {
                let (s0, c0) = *v;
                *v = (s0 * cd + c0 * sd, c0 * cd - s0 * sd);
            }
        }
        let (d, c) = measure(&chain.frame_sin_cos(&sc));
        let reason = if d > d_prev + opts.epsilon && d > opts.position_floor {
            Some(SingularityReason::Position) // Eq. 27
        } else if c < c_prev - opts.epsilon && c < cos_floor {
            Some(SingularityReason::Orientation) // Eq. 29
        } else {
            None
        };
        if let Some(reason) = reason {
            return Some(SegmentFault {
                reason,
                sample: j,
                samples: n,
                distance: (d_prev, d),
                angle: (c_prev.clamp(-1.0, 1.0).acos(), c.clamp(-1.0, 1.0).acos()),
            });
        }
        d_prev = d;
        c_prev = c;
    }
    None
}

/// Converts `path` backwards from its goal (3.2.1-3.2.2): Theta_G from `goal`, then each
/// earlier knot by closest-IK search seeded with the later knot's solution (the configured
/// method, exhaustive when it finds nothing), checking every segment by [`check_segment`].
/// Stops at the first unreachable knot or singular segment and returns the valid tail.
///
/// Errors only when the goal itself has no usable configuration or the options are bad.
///
/// # Example
/// ```
/// use nalgebra::Vector3;
/// use touchfit::kinematics::{fk, WamIk};
/// use touchfit::math::Joints;
/// use touchfit::model::ArmModel;
/// use touchfit::path::{convert_path, CartesianPath, ConvertOptions, Goal, StepLimits};
/// let wam = ArmModel::wam();
/// let ik = WamIk::new(&wam).unwrap();
/// let q = Joints::from([0.0, 0.9, 0.0, 1.8, 0.0, 0.4, 0.0]);
/// // 2 cm along world x, ending at FK(q): q is the goal configuration.
/// let x_g = fk(&wam, &q);
/// let mut x_0 = x_g;
/// x_0.translation.vector.x -= 0.02;
/// let path = CartesianPath::straight(&x_0, &Vector3::new(0.02, 0.0, 0.0), &StepLimits::default())
///     .unwrap();
/// let conv = convert_path(&wam, &ik, &path, &Goal::Joints(q), &ConvertOptions::default()).unwrap();
/// assert!(conv.is_complete());
/// assert_eq!(conv.joints.len(), 5);
/// assert_eq!(conv.joints[4], q);
/// ```
pub fn convert_path(
    model: &ArmModel,
    ik: &WamIk,
    path: &CartesianPath,
    goal: &Goal,
    opts: &ConvertOptions,
) -> Result<Conversion, PathError> {
    check_walk_options(opts)?;
    super::positive("goal tolerance", opts.goal_tolerance)?;
    let knots = path.knots();
    let g = knots.len() - 1;
    let x_g = &knots[g];
    let (q_goal, evaluations) = goal_joints(model, ik, x_g, g, goal, opts)?;

    // Walk backwards: rev[0] = Theta_G, rev[1] = Theta_{G-1}, ...
    let mut rev = vec![q_goal];
    let mut singularity = None;
    let mut walk = Walk {
        model,
        ik,
        opts,
        knots,
        evaluations,
        fallbacks: 0,
    };
    for i in (1..=g).rev() {
        let q_i = rev[rev.len() - 1];
        match walk.step((i - 1, i), false, &q_i) {
            Ok(q) => rev.push(q),
            Err(s) => {
                singularity = Some(s);
                break;
            }
        }
    }
    let (evaluations, fallbacks) = (walk.evaluations, walk.fallbacks);
    rev.reverse();
    Ok(Conversion {
        valid_from: knots.len() - rev.len(),
        joints: rev,
        singularity,
        ik_evaluations: evaluations,
        fallbacks,
    })
}

/// The options every conversion walk checks: a positive, finite search step and a usable
/// singularity threshold.
pub(super) fn check_walk_options(opts: &ConvertOptions) -> Result<(), PathError> {
    super::positive("search step", opts.search.step)?;
    if !(opts.singularity.epsilon >= 0.0 && opts.singularity.samples_per_rad.is_finite()) {
        return Err(PathError::BadParameter {
            name: "singularity epsilon",
            value: opts.singularity.epsilon,
        });
    }
    Ok(())
}

/// A conversion walk over a path's knots, backwards ([`convert_path`]) or forwards
/// ([`convert_path_forward`](super::convert_path_forward)), with its IK cost so far.
pub(super) struct Walk<'a> {
    pub(super) model: &'a ArmModel,
    pub(super) ik: &'a WamIk,
    pub(super) opts: &'a ConvertOptions,
    pub(super) knots: &'a [Pose],
    /// Analytic IK evaluations so far.
    pub(super) evaluations: usize,
    /// Knots for which the configured search found nothing and the exhaustive one ran.
    pub(super) fallbacks: usize,
}

impl Walk<'_> {
    /// The closest solution at `knot` to `reference` (the configured search, the
    /// exhaustive one when that finds nothing); `None` when out of reach.
    pub(super) fn closest(&mut self, knot: usize, reference: &Joints) -> Option<Joints> {
        super::chain::closest_with_fallback(
            self.ik,
            &self.knots[knot],
            reference,
            self.opts.method,
            &self.opts.search,
            &mut self.evaluations,
            &mut self.fallbacks,
        )
        .map(|s| s.joints)
    }

    /// One step across the segment `between = (i - 1, i)`: the new knot is `i` when walking
    /// `forwards`, else `i - 1`, solved closest to `q_from` (the other end's joints), and the
    /// segment checked by [`check_segment`] from the later knot towards the earlier. A knot
    /// out of reach or a singular segment ends the walk with its [`Singularity`].
    pub(super) fn step(
        &mut self,
        between: (usize, usize),
        forwards: bool,
        q_from: &Joints,
    ) -> Result<Joints, Singularity> {
        let (earlier, later) = between;
        let new = if forwards { later } else { earlier };
        let q_new = self.closest(new, q_from).ok_or(Singularity {
            between,
            reason: SingularityReason::Unreachable,
            fault: None,
        })?;
        let (q_later, q_earlier) = if forwards {
            (&q_new, q_from)
        } else {
            (q_from, &q_new)
        };
        match check_segment(
            self.model,
            q_later,
            q_earlier,
            &self.knots[earlier],
            &self.opts.singularity,
        ) {
            None => Ok(q_new),
            Some(fault) => Err(Singularity {
                between,
                reason: fault.reason,
                fault: Some(fault),
            }),
        }
    }
}

/// The goal configuration `Theta_G` for the last knot `x_g` (knot `g`) and the IK
/// evaluations it took: a given configuration (checked against the limits and against
/// `x_g`), the closest exhaustive solution to a reference, or the grasp posture of 3.2.1.
fn goal_joints(
    model: &ArmModel,
    ik: &WamIk,
    x_g: &Pose,
    g: usize,
    goal: &Goal,
    opts: &ConvertOptions,
) -> Result<(Joints, usize), PathError> {
    match goal {
        Goal::Joints(q) => {
            for i in 0..DOF {
                if !(q[i] >= model.joint_min[i] && q[i] <= model.joint_max[i]) {
                    return Err(PathError::GoalOutsideLimits {
                        joint: i + 1,
                        value: q[i],
                        min: model.joint_min[i],
                        max: model.joint_max[i],
                    });
                }
            }
            let x = fk(model, q);
            let dp = (x.translation.vector - x_g.translation.vector).norm();
            let da = rotation_angle_between(
                x.rotation.to_rotation_matrix().matrix(),
                x_g.rotation.to_rotation_matrix().matrix(),
            );
            if dp > opts.goal_tolerance || da > opts.goal_tolerance {
                return Err(PathError::GoalMismatch {
                    position_error: dp,
                    angle_error: da,
                    tolerance: opts.goal_tolerance,
                });
            }
            Ok((*q, 0))
        }
        Goal::Closest(reference) => {
            let r = closest_ik(ik, x_g, reference, SearchMethod::Exhaustive, &opts.search)
                .ok_or(PathError::GoalUnreachable { knot: g })?;
            Ok((r.joints, r.evaluations))
        }
        Goal::GraspPosture(reference) => {
            let r = grasp_posture(model, ik, x_g, reference, opts.search.step)
                .ok_or(PathError::GoalUnreachable { knot: g })?;
            Ok((r.joints, r.evaluations))
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::kinematics::fk_frame;
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    /// Eqs. 26-29 evaluated directly: every sample's joints interpolated and put through the
    /// forward kinematics afresh (the reference for the stepped sines and cosines).
    fn check_segment_direct(
        model: &ArmModel,
        q_later: &Joints,
        q_earlier: &Joints,
        x_earlier: &Pose,
        opts: &SingularityOptions,
    ) -> Option<(SingularityReason, usize, f64)> {
        let dq = q_earlier - q_later;
        let n = ((dq.abs().max() * opts.samples_per_rad).ceil() as usize)
            .clamp(opts.min_samples.max(1), opts.max_samples.max(1));
        let r_target = x_earlier.rotation.to_rotation_matrix().into_inner();
        let measure = |q: &Joints| {
            let f = fk_frame(model, q);
            (
                (f.p - x_earlier.translation.vector).norm(),
                rotation_cos_angle(&f.r, &r_target),
            )
        };
        let (mut d_prev, mut c_prev) = measure(q_later);
        for j in 1..=n {
            let (d, c) = measure(&(q_later + dq * (j as f64 / n as f64)));
            if d > d_prev + opts.epsilon && d > opts.position_floor {
                return Some((SingularityReason::Position, j, d));
            }
            if c < c_prev - opts.epsilon && c < opts.angle_floor.cos() {
                return Some((SingularityReason::Orientation, j, d));
            }
            d_prev = d;
            c_prev = c;
        }
        None
    }

    #[test]
    fn the_stepped_check_finds_what_the_direct_one_finds() {
        // Segments from a small step (the common case) to a wrist flip (hundreds of samples,
        // re-anchored every 16), toward a neighbour's FK (a smooth segment) or a far pose.
        let m = ArmModel::wam();
        let opts = SingularityOptions::default();
        let mut rng = ChaCha8Rng::seed_from_u64(26);
        let (mut faults, mut free) = (0, 0);
        for k in 0..3000 {
            let q = Joints::from_fn(|i, _| rng.random_range(m.joint_min[i]..m.joint_max[i]));
            let scale = [0.002, 0.02, 0.3, 3.0][k % 4];
            let q2 = q + Joints::from_fn(|_, _| rng.random_range(-scale..scale));
            let target = if k % 3 == 0 { fk(&m, &q) } else { fk(&m, &q2) };
            let stepped = check_segment(&m, &q, &q2, &target, &opts);
            let direct = check_segment_direct(&m, &q, &q2, &target, &opts);
            match (stepped, direct) {
                (None, None) => free += 1,
                (Some(f), Some((reason, sample, d))) => {
                    assert_eq!((f.reason, f.sample), (reason, sample), "segment {k}");
                    assert!((f.distance.1 - d).abs() < 1e-12, "segment {k}");
                    faults += 1;
                }
                (a, b) => panic!("segment {k}: stepped {a:?}, direct {b:?}"),
            }
        }
        assert!(faults > 300 && free > 300, "{faults} faults, {free} free");
    }

    #[test]
    fn sample_count_follows_the_largest_joint_change() {
        let m = ArmModel::wam();
        let opts = SingularityOptions::default();
        let q = Joints::from([0.1, 0.8, 0.2, 1.6, -0.6, 1.0, 0.5]);
        let mut far = q;
        far[4] += std::f64::consts::PI;
        far[5] = -1.0;
        far[6] -= std::f64::consts::PI;
        // The mirrored wrist: pi on joints 5 and 7 -> ceil(100 pi) = 315 samples.
        let f = check_segment(&m, &q, &far, &fk(&m, &far), &opts).unwrap();
        assert_eq!(f.samples, 315);
        // A standstill is never a singularity, and small steps get min_samples.
        assert!(check_segment(&m, &q, &q, &fk(&m, &q), &opts).is_none());
        let mut near = q;
        near[0] += 0.01;
        assert!(check_segment(&m, &q, &near, &fk(&m, &near), &opts).is_none());
    }

    #[test]
    fn knot_joints_index_the_path() {
        let c = Conversion {
            valid_from: 3,
            joints: vec![Joints::repeat(1.0), Joints::repeat(2.0)],
            singularity: None,
            ik_evaluations: 0,
            fallbacks: 0,
        };
        assert_eq!(c.knot_joints(2), None);
        assert_eq!(c.knot_joints(4), Some(&Joints::repeat(2.0)));
        assert_eq!(c.knot_joints(5), None);
        assert_eq!(SingularityReason::Orientation.to_string(), "orientation");
        assert_eq!(SingularityReason::Unreachable.as_str(), "unreachable");
    }
}
