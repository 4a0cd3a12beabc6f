//! Closest-IK search over the free shoulder angle theta3 (dissertation 2.3.1, 3.2.1):
//! the solution nearest (Manhattan distance) to a reference configuration.

use super::dh::Frame;
use super::ik::WamIk;
use crate::math::{Joints, Pose, DOF};

/// Which search over theta3.
///
/// Two families: the dissertation's algorithms as printed ([`SearchMethod::Exhaustive`],
/// [`SearchMethod::LocalFig6`], [`SearchMethod::RefinedFig8`]), kept for comparison, and this
/// crate's fast searches ([`SearchMethod::Local`], [`SearchMethod::Refined`]), which are what
/// the path conversion uses. The fast searches work on the same theta3 grid as the
/// exhaustive search (`lo + i * step`), so "at the same step" compares like with like: when the
/// grid minimum lies in the basin around the reference's theta3 (as it does along a densely
/// sampled path), `Local` returns a solution at least as close as `Exhaustive`, and `Refined`
/// one at least as close as `Local`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum SearchMethod {
    /// Fixed increments over the whole range of theta3 (Fig. 3, the ROS routine).
    Exhaustive,
    /// Fast local search on the exhaustive grid: start at the grid point nearest the
    /// reference's theta3 (the previous knot's, along a path), descend with doubling strides
    /// to bracket the minimum, golden-section steps inside the bracket, then the ERRATA's
    /// epsilon look past the minimum. Usually 3-4 IK evaluations along a dense path.
    Local,
    /// [`SearchMethod::Local`], then refinement of theta3 between the neighbouring grid points
    /// by minimising the piecewise-linear model of the Manhattan distance (the joint angles
    /// interpolated linearly between evaluated points; its minimum lies at a kink where some
    /// joint meets its reference value). The continuous counterpart of Fig. 8.
    Refined,
    /// The local search of Fig. 6 as printed: outward from the reference's theta3 in steps
    /// of `step` (an off-grid sequence), each side stopping once the distance exceeds the
    /// best so far by more than `epsilon` (ERRATA).
    LocalFig6,
    /// [`SearchMethod::LocalFig6`] followed by the contracting-step refinement of Fig. 8 as
    /// printed (`refine_iterations` halvings of `step`).
    RefinedFig8,
}

impl SearchMethod {
    /// Every method, the dissertation's first.
    pub const ALL: [SearchMethod; 5] = [
        SearchMethod::Exhaustive,
        SearchMethod::LocalFig6,
        SearchMethod::RefinedFig8,
        SearchMethod::Local,
        SearchMethod::Refined,
    ];

    /// Short name, as on the command line (`exhaustive`, `local`, `refined`, `local-fig6`,
    /// `refined-fig8`).
    #[must_use]
    pub fn name(self) -> &'static str {
        match self {
            SearchMethod::Exhaustive => "exhaustive",
            SearchMethod::Local => "local",
            SearchMethod::Refined => "refined",
            SearchMethod::LocalFig6 => "local-fig6",
            SearchMethod::RefinedFig8 => "refined-fig8",
        }
    }
}

/// Parameters of the searches.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SearchOptions {
    /// Grid step over theta3 (rad). The dissertation used 0.01 rad.
    pub step: f64,
    /// Slack before the local search gives up on a direction (rad of Manhattan distance);
    /// the "search a limited range after the first local minimum" of 3.2.1 (ERRATA).
    pub epsilon: f64,
    /// Halvings of the step in the refinement of Fig. 8; also the cap on model steps of
    /// [`SearchMethod::Refined`] (which usually converges in 2-3).
    pub refine_iterations: usize,
}

impl Default for SearchOptions {
    fn default() -> Self {
        SearchOptions {
            step: 0.01,
            epsilon: 1e-3,
            refine_iterations: 10,
        }
    }
}

/// The closest solution found, and what it cost.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ClosestIk {
    /// The joint configuration.
    pub joints: Joints,
    /// Its theta3 (equal to `joints[2]`).
    pub theta3: f64,
    /// Manhattan distance to the reference (rad).
    pub manhattan: f64,
    /// Number of analytic IK evaluations (calls for one theta3) used.
    pub evaluations: usize,
}

/// Closest-IK solution to `reference` for the tool-plate pose `x_we`, by the given method.
///
/// `None` when the search found no theta3 with a solution: for the exhaustive search the
/// pose is then out of reach on the grid; for the local searches nothing was found near the
/// reference's theta3, and a caller may fall back to [`SearchMethod::Exhaustive`] (the path
/// conversion does). A local search can also return a local minimum when the reference is
/// far from every solution; it is meant for references near the answer.
#[must_use]
pub fn closest_ik(
    ik: &WamIk,
    x_we: &Pose,
    reference: &Joints,
    method: SearchMethod,
    opts: &SearchOptions,
) -> Option<ClosestIk> {
    if method == SearchMethod::Exhaustive {
        return closest_ik_exhaustive(ik, x_we, reference, opts.step);
    }
    let (lo, hi) = ik.theta3_range();
    if !(opts.step.is_finite() && opts.step > 0.0 && reference.iter().all(|v| v.is_finite())) {
        return None;
    }
    let keep = matches!(method, SearchMethod::Local | SearchMethod::Refined);
    let mut ev = Evaluator::new(ik, x_we, reference, keep);
    let grid = Grid::new(lo, hi, opts.step);
    match method {
        SearchMethod::Exhaustive => unreachable!("handled above"),
        SearchMethod::Local => {
            local_on_grid(&mut ev, &grid, opts.epsilon);
        }
        SearchMethod::Refined => {
            local_on_grid(&mut ev, &grid, opts.epsilon);
            refine_model(&mut ev, &grid, opts.refine_iterations);
        }
        SearchMethod::LocalFig6 => local_fig6(&mut ev, &grid, opts.epsilon),
        SearchMethod::RefinedFig8 => {
            local_fig6(&mut ev, &grid, opts.epsilon);
            refine_fig8(&mut ev, opts.step, opts.refine_iterations);
        }
    }
    ev.finish()
}

/// Exhaustive search (Fig. 3): every theta3 = lo + i * step inside the range.
#[must_use]
pub fn closest_ik_exhaustive(
    ik: &WamIk,
    x_we: &Pose,
    reference: &Joints,
    step: f64,
) -> Option<ClosestIk> {
    let (lo, hi) = ik.theta3_range();
    if !(step.is_finite() && step > 0.0 && reference.iter().all(|v| v.is_finite())) {
        return None;
    }
    let grid = Grid::new(lo, hi, step);
    let mut ev = Evaluator::new(ik, x_we, reference, false);
    for i in 0..grid.n {
        ev.eval(grid.at(i));
    }
    ev.finish()
}

/// The theta3 grid shared by the exhaustive and the fast local searches.
struct Grid {
    lo: f64,
    hi: f64,
    step: f64,
    n: usize,
}

impl Grid {
    fn new(lo: f64, hi: f64, step: f64) -> Grid {
        Grid {
            lo,
            hi,
            step,
            n: ((hi - lo) / step).floor() as usize + 1,
        }
    }
    /// Grid point `i`, computed exactly as the exhaustive loop does (bitwise the same).
    #[inline]
    fn at(&self, i: usize) -> f64 {
        self.lo + self.step * i as f64
    }
    /// Index of the grid point nearest `t`, clamped into the grid.
    fn nearest(&self, t: f64) -> usize {
        let x = ((t - self.lo) / self.step).round();
        if x <= 0.0 {
            0
        } else {
            (x as usize).min(self.n - 1)
        }
    }
    fn contains(&self, t: f64) -> bool {
        t >= self.lo && t <= self.hi
    }
}

/// One evaluated theta3: the closest branch to the reference and its distance.
#[derive(Clone, Copy)]
struct Sample {
    t3: f64,
    q: Joints,
    d: f64,
}

/// Counts IK evaluations and keeps every feasible sample (the best is the answer).
struct Evaluator<'a> {
    ik: &'a WamIk,
    frame: Frame,
    reference: &'a Joints,
    evaluations: usize,
    best: Option<Sample>,
    /// Feasible samples of the local searches (not filled by the exhaustive loop).
    samples: Vec<Sample>,
    keep: bool,
}

impl<'a> Evaluator<'a> {
    fn new(ik: &'a WamIk, x_we: &Pose, reference: &'a Joints, keep: bool) -> Self {
        Evaluator {
            ik,
            frame: Frame::from_pose(x_we),
            reference,
            evaluations: 0,
            best: None,
            samples: Vec::new(),
            keep,
        }
    }

    /// One analytic IK call; the Manhattan distance of the closest branch, or infinity.
    fn eval(&mut self, t3: f64) -> f64 {
        self.evaluations += 1;
        let sols = self.ik.solve_frame(&self.frame, t3, self.reference);
        let Some((q, d)) = sols.closest_to(self.reference) else {
            return f64::INFINITY;
        };
        let s = Sample { t3, q, d };
        if self.best.is_none_or(|b| d < b.d) {
            self.best = Some(s);
        }
        if self.keep {
            self.samples.push(s);
        }
        d
    }

    fn finish(self) -> Option<ClosestIk> {
        let n = self.evaluations;
        self.best.map(|b| ClosestIk {
            joints: b.q,
            theta3: b.t3,
            manhattan: b.d,
            evaluations: n,
        })
    }
}

/// Grid values evaluated so far by the fast local search (a handful, so a linear scan).
struct GridCache {
    vals: Vec<(usize, f64)>,
}

impl GridCache {
    fn get(&mut self, ev: &mut Evaluator<'_>, grid: &Grid, i: usize) -> f64 {
        if let Some(&(_, v)) = self.vals.iter().find(|(j, _)| *j == i) {
            return v;
        }
        let v = ev.eval(grid.at(i));
        self.vals.push((i, v));
        v
    }
}

/// The fast local search on the grid ([`SearchMethod::Local`]).
///
/// Along a densely sampled path the Manhattan distance as a function of theta3 is convex in
/// a neighbourhood of the previous knot's theta3 (Fig. 7), and its minimum is within a step or
/// two of it. So: evaluate the reference's own theta3 (Fig. 6, line 5) and the nearest grid
/// point; if a neighbour is lower, move downhill with doubling strides until the distance
/// rises (a bracket), then golden-section steps on the grid indices inside the bracket. Finally
/// look past the minimum on both sides while the distance stays within `epsilon` of it (the
/// ERRATA's reading of Fig. 6), restarting the descent if something lower turns up. When the
/// start has no solution, probe outward with growing offsets (1, 2, 3, 5, 8, ... steps) for
/// the first feasible grid point (Fig. 6 likewise steps on through points without one).
fn local_on_grid(ev: &mut Evaluator<'_>, grid: &Grid, epsilon: f64) {
    let t_ref = ev.reference[2];
    let i0 = grid.nearest(t_ref);
    if grid.contains(t_ref) && (grid.at(i0) - t_ref).abs() > 1e-12 {
        ev.eval(t_ref);
    }
    let mut cache = GridCache { vals: Vec::new() };
    let n = grid.n;
    let mut b = i0;
    let mut fb = cache.get(ev, grid, b);
    if fb.is_infinite() {
        // No solution at the start (the reference's theta3 lies outside the window in which
        // this pose is reachable, e.g. near a joint limit): probe outward with growing
        // offsets, both sides, and descend from the first feasible grid point.
        let mut off = 1usize;
        while fb.is_infinite() && (off <= i0 || i0 + off < n) {
            let l = if off <= i0 {
                cache.get(ev, grid, i0 - off)
            } else {
                f64::INFINITY
            };
            let r = if i0 + off < n {
                cache.get(ev, grid, i0 + off)
            } else {
                f64::INFINITY
            };
            if l.is_finite() || r.is_finite() {
                (b, fb) = if l <= r { (i0 - off, l) } else { (i0 + off, r) };
            }
            off = (off * 3).div_ceil(2).max(off + 1);
        }
    }
    'descent: loop {
        // Descend to a grid local minimum.
        loop {
            let fl = if b > 0 {
                cache.get(ev, grid, b - 1)
            } else {
                f64::INFINITY
            };
            let fr = if b + 1 < n {
                cache.get(ev, grid, b + 1)
            } else {
                f64::INFINITY
            };
            if fb <= fl && fb <= fr {
                break;
            }
            let dir: isize = if fl < fr { -1 } else { 1 };
            // Bracket a < b < c (in the direction of descent) with f(b) below both ends.
            let mut a = b;
            b = (b as isize + dir) as usize;
            fb = fl.min(fr);
            let mut stride: isize = 2;
            let mut c;
            loop {
                let cc = (b as isize + dir * stride).clamp(0, n as isize - 1) as usize;
                if cc == b {
                    c = b; // reached the end of the range
                    break;
                }
                c = cc;
                let fc = cache.get(ev, grid, c);
                if fc < fb {
                    a = b;
                    b = c;
                    fb = fc;
                    stride *= 2;
                } else {
                    break;
                }
            }
            // Golden-section steps on the indices between a and c (in index order).
            let (mut lo_i, mut hi_i) = if a < c { (a, c) } else { (c, a) };
            while hi_i - lo_i > 2 {
                let (left, right) = (b - lo_i, hi_i - b);
                let x = if left > right {
                    b - ((left as f64 * 0.381_966).round() as usize).max(1)
                } else {
                    b + ((right as f64 * 0.381_966).round() as usize).max(1)
                };
                let fx = cache.get(ev, grid, x);
                if fx < fb {
                    if x < b {
                        hi_i = b;
                    } else {
                        lo_i = b;
                    }
                    b = x;
                    fb = fx;
                } else if x < b {
                    lo_i = x;
                } else {
                    hi_i = x;
                }
            }
        }
        // Look past the minimum while within epsilon of it (ERRATA, Fig. 6).
        for dir in [-1isize, 1] {
            let mut j = b as isize;
            loop {
                j += dir;
                if j < 0 || j >= n as isize {
                    break;
                }
                let fj = cache.get(ev, grid, j as usize);
                if fj < fb {
                    b = j as usize;
                    fb = fj;
                    continue 'descent;
                }
                // fj is finite or infinite, never NaN (a NaN distance is impossible: finite inputs).
                if fj > fb + epsilon || fj.is_infinite() {
                    break;
                }
            }
        }
        break;
    }
}

/// Refinement of [`SearchMethod::Refined`]: between the grid neighbours of the best sample,
/// the joint angles are interpolated linearly between evaluated samples; the Manhattan
/// distance of that model is piecewise linear, so its minimum is at a sample or at a kink
/// where one joint meets its reference value. Evaluate the true distance there and repeat with
/// the new sample until the model agrees with the truth or `max_steps` is reached.
///
/// When the best sample has no feasible sample on one side (the edge of the theta3 window in
/// which the pose is reachable, where the angles change steeply and the distance often dips),
/// the linear model cannot see that side; then the contracting steps of Fig. 8 follow. Only
/// improvements are kept, so the result is never farther than the local search's.
fn refine_model(ev: &mut Evaluator<'_>, grid: &Grid, max_steps: usize) {
    let Some(best) = ev.best else { return };
    let (a, c) = (
        (best.t3 - grid.step).max(grid.lo),
        (best.t3 + grid.step).min(grid.hi),
    );
    let mut pts: Vec<Sample> = ev
        .samples
        .iter()
        .copied()
        .filter(|s| s.t3 >= a - 1e-12 && s.t3 <= c + 1e-12)
        .collect();
    let r = *ev.reference;
    for _ in 0..max_steps {
        pts.sort_by(|x, y| x.t3.total_cmp(&y.t3));
        let mut cand: Option<(f64, f64)> = None; // (t3, model distance)
        for w in pts.windows(2) {
            let (s0, s1) = (&w[0], &w[1]);
            if !same_branch(s0, s1) {
                continue;
            }
            let dq = s1.q - s0.q;
            let mut consider = |s: f64| {
                let m = crate::math::manhattan(&(s0.q + dq * s), &r);
                if cand.is_none_or(|(_, cm)| m < cm) {
                    cand = Some((s0.t3 + s * (s1.t3 - s0.t3), m));
                }
            };
            consider(0.0);
            consider(1.0);
            for j in 0..DOF {
                if dq[j] != 0.0 {
                    let s = (r[j] - s0.q[j]) / dq[j];
                    if s > 0.0 && s < 1.0 {
                        consider(s);
                    }
                }
            }
        }
        let Some((t, m)) = cand else { break };
        if pts.iter().any(|p| (p.t3 - t).abs() < 1e-13) {
            break; // the model's minimum is a sample already: converged
        }
        let d = ev.eval(t);
        if !d.is_finite() {
            break;
        }
        if let Some(s) = ev.samples.last() {
            pts.push(*s);
        }
        if (d - m).abs() < 1e-12 {
            break; // the model is exact there: the kink is found
        }
    }
    let Some(best) = ev.best else { return };
    let left = pts.iter().any(|p| p.t3 < best.t3 && same_branch(p, &best));
    let right = pts.iter().any(|p| p.t3 > best.t3 && same_branch(p, &best));
    if !(left && right) {
        refine_fig8(ev, grid.step, max_steps);
    }
}

/// Whether two samples lie on one continuous IK branch, so that interpolating their joint
/// angles means something. Along a branch the angles move at a few rad per rad of theta3
/// (steeper only right at the edge of the reachable window, where two theta1 branches merge
/// anyway); a change of branch flips theta4's root, theta1 by about pi or theta5/theta7 by pi.
fn same_branch(a: &Sample, b: &Sample) -> bool {
    crate::math::manhattan(&a.q, &b.q) <= 100.0 * (a.t3 - b.t3).abs() + 1e-9
}

/// Fig. 6 as printed (with the ERRATA's epsilon): outward from theta3_ref in steps of
/// `step`, both sides at once, each side stopping when its distance exceeds the best so far
/// by more than `epsilon`; points without a solution do not stop a side.
fn local_fig6(ev: &mut Evaluator<'_>, grid: &Grid, epsilon: f64) {
    let t_ref = ev.reference[2];
    let mut min_dist = f64::INFINITY;
    if grid.contains(t_ref) {
        min_dist = ev.eval(t_ref);
    }
    let (mut flag_l, mut flag_r) = (true, true);
    let mut k = 1usize;
    loop {
        let delta = grid.step * k as f64;
        let t_r = flag_r && t_ref + delta <= grid.hi;
        let t_l = flag_l && t_ref - delta >= grid.lo;
        if !(t_r || t_l) {
            break;
        }
        if t_r {
            let d = ev.eval(t_ref + delta);
            if d.is_finite() {
                if d < min_dist {
                    min_dist = d;
                } else if d > min_dist + epsilon {
                    flag_r = false;
                }
            }
        }
        if t_l {
            let d = ev.eval(t_ref - delta);
            if d.is_finite() {
                if d < min_dist {
                    min_dist = d;
                } else if d > min_dist + epsilon {
                    flag_l = false;
                }
            }
        }
        k += 1;
    }
}

/// Fig. 8 as printed: `iterations` halvings of the step from the best theta3, trying the
/// + side first and the - side only when + did not improve.
fn refine_fig8(ev: &mut Evaluator<'_>, step: f64, iterations: usize) {
    let Some(best) = ev.best else { return };
    let mut t3 = best.t3;
    let mut min_dist = best.d;
    let mut s = step;
    for _ in 0..iterations {
        s /= 2.0;
        let d = ev.eval(t3 + s);
        if d < min_dist {
            t3 += s;
            min_dist = d;
        } else {
            let d = ev.eval(t3 - s);
            if d < min_dist {
                t3 -= s;
                min_dist = d;
            }
        }
    }
}

/// Score of the grasp-posture heuristic (3.2.1) for a configuration: how far the
/// intermediate joint origins lie behind the tool plate along its z axis,
/// `sum_i (p_e - p_i) . z_e` over frames 1-6. With the tool plate fixed only the elbow's
/// position changes with theta3, so maximising the score pushes the elbow (and with it the
/// links) away from the held part, which lies in front of the plate along +z_e.
#[must_use]
pub fn grasp_posture_score(model: &crate::model::ArmModel, q: &Joints) -> f64 {
    let frames = super::fk::link_frames(model, q);
    let e = &frames[crate::math::DOF - 1];
    let z = e.r.column(2);
    frames[..crate::math::DOF - 1]
        .iter()
        .map(|f| (e.p - f.p).dot(&z))
        .sum()
}

/// A goal configuration by the grasp-posture heuristic of 3.2.1: over the theta3 grid and
/// all branches, the solution with the largest [`grasp_posture_score`]. `reference` only
/// resolves the free angles at singularities. `evaluations` counts IK calls; `manhattan` is
/// the distance to `reference`.
#[must_use]
pub fn grasp_posture(
    model: &crate::model::ArmModel,
    ik: &WamIk,
    x_we: &Pose,
    reference: &Joints,
    step: f64,
) -> Option<ClosestIk> {
    best_over_theta3(ik, x_we, reference, step, |q| grasp_posture_score(model, q))
}

/// The solution of maximum manipulability `sqrt(det(J J^T))` over the theta3 grid and all
/// branches (Yoshikawa; the alternative criterion of 3.2.1).
#[must_use]
pub fn max_manipulability(
    model: &crate::model::ArmModel,
    ik: &WamIk,
    x_we: &Pose,
    reference: &Joints,
    step: f64,
) -> Option<ClosestIk> {
    best_over_theta3(ik, x_we, reference, step, |q| {
        super::fk::manipulability(model, q)
    })
}

fn best_over_theta3(
    ik: &WamIk,
    x_we: &Pose,
    reference: &Joints,
    step: f64,
    score: impl Fn(&Joints) -> f64,
) -> Option<ClosestIk> {
    let (lo, hi) = ik.theta3_range();
    if !(step.is_finite() && step > 0.0) {
        return None;
    }
    let frame = super::dh::Frame::from_pose(x_we);
    let n = ((hi - lo) / step).floor() as usize + 1;
    let mut best: Option<(Joints, f64, f64)> = None;
    for i in 0..n {
        let t3 = lo + step * i as f64;
        for q in ik.solve_frame(&frame, t3, reference).iter() {
            let s = score(q);
            if best.is_none_or(|(_, _, bs)| s > bs) {
                best = Some((*q, t3, s));
            }
        }
    }
    best.map(|(q, t3, _)| ClosestIk {
        joints: q,
        theta3: t3,
        manhattan: crate::math::manhattan(&q, reference),
        evaluations: n,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::kinematics::fk::{fk, fk_frame};
    use crate::model::ArmModel;

    #[test]
    fn grasp_posture_puts_the_elbow_behind_the_plate() {
        let m = ArmModel::wam();
        let ik = WamIk::new(&m).unwrap();
        // Tool plate pointing down (z_e = -z) in front of the robot, as for a part on a table.
        let q = Joints::from([0.0, 1.0, 0.0, 1.8, 0.0, 0.35, 0.0]);
        let x = fk(&m, &q);
        let g = grasp_posture(&m, &ik, &x, &q, 0.01).unwrap();
        let f = fk_frame(&m, &g.joints);
        assert!((f.p - x.translation.vector).norm() < 1e-9);
        // Brute force over a finer grid never beats it by more than the grid effect.
        let s = grasp_posture_score(&m, &g.joints);
        let mut best = f64::NEG_INFINITY;
        for i in 0..=5600 {
            let t3 = -2.8 + 0.001 * f64::from(i);
            for s2 in ik.solve(&x, t3, &q).iter() {
                best = best.max(grasp_posture_score(&m, s2));
            }
        }
        assert!(s >= best - 1e-3, "{s} vs {best}");
        // The elbow (frame 4 origin) lies behind the plate along z_e.
        let frames = crate::kinematics::fk::link_frames(&m, &g.joints);
        assert!((f.p - frames[3].p).dot(&f.r.column(2)) > 0.0);
    }

    #[test]
    fn max_manipulability_beats_every_grid_point() {
        let m = ArmModel::wam();
        let ik = WamIk::new(&m).unwrap();
        let q = Joints::from([0.2, 0.8, -0.3, 1.5, 0.1, 0.6, 0.0]);
        let x = fk(&m, &q);
        let g = max_manipulability(&m, &ik, &x, &q, 0.01).unwrap();
        let w = crate::kinematics::fk::manipulability(&m, &g.joints);
        for i in 0..=560 {
            let t3 = -2.8 + 0.01 * f64::from(i);
            for s2 in ik.solve(&x, t3, &q).iter() {
                assert!(crate::kinematics::fk::manipulability(&m, s2) <= w + 1e-12);
            }
        }
    }

    #[test]
    fn exhaustive_finds_the_grid_minimum() {
        let m = ArmModel::wam();
        let ik = WamIk::new(&m).unwrap();
        let q = Joints::from([0.2, 0.8, -0.3, 1.5, 0.1, 0.6, 0.0]);
        let x = fk(&m, &q);
        let r = closest_ik_exhaustive(&ik, &x, &q, 0.01).unwrap();
        assert_eq!(r.evaluations, 561);
        // q3 = -0.3 lies on the grid -2.8 + 0.01 i (up to rounding), so the distance is ~0.
        assert!(r.manhattan < 1e-6, "{}", r.manhattan);
    }

    /// (pose, reference) pairs near each other, as between neighbouring knots of a densely
    /// sampled path: a random in-limit reference and the pose of a configuration displaced
    /// from it by a random joint step of up to `scale` rad per joint (1.5e-3 moves the tool
    /// plate by about 1 mm).
    fn near_pairs(n: usize, seed: u64, scale: f64) -> Vec<(Pose, Joints)> {
        use rand::{Rng, SeedableRng};
        let m = ArmModel::wam();
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
        let mut out = Vec::with_capacity(n);
        while out.len() < n {
            // Keep a margin to the limits so that the neighbouring knot is in limits too.
            let q = Joints::from_fn(|i, _| {
                let (lo, hi) = (m.joint_min[i] + 0.05, m.joint_max[i] - 0.05);
                rng.random_range(lo..hi)
            });
            let dq = Joints::from_fn(|_, _| rng.random_range(-scale..scale));
            let x = fk(&m, &(q + dq));
            out.push((x, q));
        }
        out
    }

    #[test]
    fn local_searches_never_farther_than_exhaustive_on_near_pairs() {
        let m = ArmModel::wam();
        let ik = WamIk::new(&m).unwrap();
        let opts = SearchOptions::default();
        // Knots about 1 mm apart, and a coarser set about 4 mm apart.
        let mut pairs = near_pairs(800, 77, 1.5e-3);
        pairs.extend(near_pairs(400, 71, 6e-3));
        let mut evals = [0usize; 5];
        let mut fig_farther = [0usize; 2];
        for (x, r) in &pairs {
            let ex = closest_ik(&ik, x, r, SearchMethod::Exhaustive, &opts).unwrap();
            evals[0] += ex.evaluations;
            let lo = closest_ik(&ik, x, r, SearchMethod::Local, &opts).unwrap();
            let re = closest_ik(&ik, x, r, SearchMethod::Refined, &opts).unwrap();
            assert!(
                lo.manhattan <= ex.manhattan + 1e-12,
                "local {} > exhaustive {} for reference {r:?}",
                lo.manhattan,
                ex.manhattan
            );
            assert!(re.manhattan <= lo.manhattan + 1e-12);
            evals[1] += lo.evaluations;
            evals[2] += re.evaluations;
            // Every answer is a solution of the pose.
            for s in [&ex, &lo, &re] {
                let f = fk(&m, &s.joints);
                assert!((f.translation.vector - x.translation.vector).norm() < 1e-9);
                assert!(m.within_limits(&s.joints));
                assert!((s.joints[2] - s.theta3).abs() < 1e-15);
            }
            let f6 = closest_ik(&ik, x, r, SearchMethod::LocalFig6, &opts).unwrap();
            let f8 = closest_ik(&ik, x, r, SearchMethod::RefinedFig8, &opts).unwrap();
            assert!(f8.manhattan <= f6.manhattan + 1e-12);
            evals[3] += f6.evaluations;
            evals[4] += f8.evaluations;
            fig_farther[0] += usize::from(f6.manhattan > ex.manhattan + 1e-12);
            fig_farther[1] += usize::from(f8.manhattan > ex.manhattan + 1e-12);
        }
        let n = pairs.len() as f64;
        eprintln!(
            "mean evaluations over {} pairs: exhaustive {:.1}, local {:.2}, refined {:.2}, \
             fig6 {:.2}, fig8 {:.2}; fig6/fig8 farther than exhaustive in {}/{} pairs",
            pairs.len(),
            evals[0] as f64 / n,
            evals[1] as f64 / n,
            evals[2] as f64 / n,
            evals[3] as f64 / n,
            evals[4] as f64 / n,
            fig_farther[0],
            fig_farther[1]
        );
        // The point of the fast search: at least 20x fewer evaluations than exhaustive.
        assert!(evals[0] >= 20 * evals[1] && evals[0] >= 20 * evals[2]);
    }

    #[test]
    fn refined_reaches_the_continuous_minimum_of_its_basin() {
        // Independent truth: a 1e-5 rad brute-force grid around the answer.
        let m = ArmModel::wam();
        let ik = WamIk::new(&m).unwrap();
        let opts = SearchOptions::default();
        for (x, r) in near_pairs(300, 79, 3e-3) {
            let re = closest_ik(&ik, &x, &r, SearchMethod::Refined, &opts).unwrap();
            let mut fine = f64::INFINITY;
            for i in 0..=2000 {
                let t3 = re.theta3 - 0.01 + 1e-5 * f64::from(i);
                if let Some((_, d)) = ik.solve(&x, t3, &r).closest_to(&r) {
                    fine = fine.min(d);
                }
            }
            // Within 1e-6 rad: where the slopes of the joint terms cancel smoothly the minimum is
            // not at a kink, and the piecewise-linear model approaches it more slowly.
            assert!(re.manhattan <= fine + 1e-6, "{} vs {fine}", re.manhattan);
        }
    }

    #[test]
    fn local_searches_find_nothing_for_an_unreachable_pose() {
        let m = ArmModel::wam();
        let ik = WamIk::new(&m).unwrap();
        let far = Pose::translation(1.5, 0.0, 0.2);
        for method in SearchMethod::ALL {
            let r = closest_ik(&ik, &far, &m.home, method, &SearchOptions::default());
            assert!(r.is_none(), "{method:?}");
        }
        // Bad options or reference: no answer, no panic.
        let x = fk(&m, &Joints::from([0.2, 0.8, -0.3, 1.5, 0.1, 0.6, 0.0]));
        let bad = SearchOptions {
            step: 0.0,
            ..SearchOptions::default()
        };
        let mut nan_ref = m.home;
        nan_ref[2] = f64::NAN;
        for method in SearchMethod::ALL {
            assert!(closest_ik(&ik, &x, &m.home, method, &bad).is_none());
            assert!(closest_ik(&ik, &x, &nan_ref, method, &SearchOptions::default()).is_none());
        }
    }

    #[test]
    fn local_descends_from_a_far_reference_theta3() {
        // The reference's theta3 is 1 rad off: the doubling strides bracket the minimum and
        // the grid answer equals the exhaustive one (same basin), at a fraction of the cost.
        let m = ArmModel::wam();
        let ik = WamIk::new(&m).unwrap();
        let q = Joints::from([0.2, 0.8, -0.3, 1.5, 0.1, 0.6, 0.0]);
        let x = fk(&m, &q);
        let mut r = q;
        r[2] += 1.0;
        let opts = SearchOptions::default();
        let ex = closest_ik(&ik, &x, &r, SearchMethod::Exhaustive, &opts).unwrap();
        let lo = closest_ik(&ik, &x, &r, SearchMethod::Local, &opts).unwrap();
        assert!(lo.manhattan <= ex.manhattan + 1e-12, "{lo:?} vs {ex:?}");
        assert!(lo.evaluations < 40, "{}", lo.evaluations);
    }

    #[test]
    fn local_probes_outward_when_the_reference_theta3_has_no_solution() {
        use rand::{Rng, SeedableRng};
        let m = ArmModel::wam();
        let ik = WamIk::new(&m).unwrap();
        let opts = SearchOptions::default();
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(5);
        let mut cases = 0;
        while cases < 20 {
            let q = Joints::from_fn(|i, _| rng.random_range(m.joint_min[i]..m.joint_max[i]));
            let x = fk(&m, &q);
            // A reference theta3 0.1-0.3 rad from q3 where this pose has no IK solution.
            let off = rng.random_range(0.1..0.3) * if rng.random_bool(0.5) { 1.0 } else { -1.0 };
            let t = q[2] + off;
            if !(-2.8..=2.8).contains(&t) || !ik.solve(&x, t, &q).is_empty() {
                continue;
            }
            cases += 1;
            let mut r = q;
            r[2] = t;
            let lo = closest_ik(&ik, &x, &r, SearchMethod::Local, &opts)
                .expect("the outward probe finds the reachable window");
            let f = fk(&m, &lo.joints);
            assert!((f.translation.vector - x.translation.vector).norm() < 1e-9);
            assert!(lo.evaluations < 60, "{}", lo.evaluations);
        }
    }

    #[test]
    fn never_farther_than_exhaustive_at_other_steps_and_fig6_sees_its_neighbours() {
        let m = ArmModel::wam();
        let ik = WamIk::new(&m).unwrap();
        let pairs = near_pairs(150, 81, 1.5e-3);
        for step in [0.005, 0.02, 0.05] {
            let opts = SearchOptions {
                step,
                ..SearchOptions::default()
            };
            for (x, r) in &pairs {
                let ex = closest_ik(&ik, x, r, SearchMethod::Exhaustive, &opts).unwrap();
                for method in [SearchMethod::Local, SearchMethod::Refined] {
                    let s = closest_ik(&ik, x, r, method, &opts).unwrap();
                    assert!(
                        s.manhattan <= ex.manhattan + 1e-12,
                        "{method:?} step {step}"
                    );
                }
                // Fig. 6 always evaluates theta3_ref and theta3_ref +- step (in range): its
                // answer is at least as close as the best of those three.
                let f6 = closest_ik(&ik, x, r, SearchMethod::LocalFig6, &opts).unwrap();
                let near = [-step, 0.0, step]
                    .iter()
                    .filter_map(|o| ik.solve(x, r[2] + o, r).closest_to(r))
                    .map(|(_, d)| d)
                    .fold(f64::INFINITY, f64::min);
                assert!(f6.manhattan <= near + 1e-12);
            }
        }
    }
}
