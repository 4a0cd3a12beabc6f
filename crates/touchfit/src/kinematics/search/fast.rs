//! This crate's fast searches on the exhaustive search's theta3 grid:
//! [`SearchMethod::Local`](super::SearchMethod::Local) (bracketing descent, golden section, the ERRATA's epsilon look
//! past the minimum) and [`SearchMethod::Refined`](super::SearchMethod::Refined) (the same, then the piecewise-linear model
//! of the Manhattan distance between grid points, the continuous counterpart of Fig. 8).

use super::baselines::refine_fig8;
use super::grid::{Evaluator, Grid, Sample};
use crate::math::DOF;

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

/// The fast local search on the grid ([`SearchMethod::Local`](super::SearchMethod::Local)).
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
pub(super) fn local_on_grid(ev: &mut Evaluator<'_>, grid: &Grid, epsilon: f64) {
    let t_ref = ev.reference[2];
    let i0 = grid.nearest(t_ref);
    if grid.contains(t_ref) && (grid.at(i0) - t_ref).abs() > 1e-12 {
        ev.eval(t_ref);
    }
    let mut cache = GridCache { vals: Vec::new() };
    let mut b = i0;
    let mut fb = cache.get(ev, grid, b);
    if fb.is_infinite() {
        (b, fb) = probe_outward(ev, grid, &mut cache, i0);
    }
    loop {
        (b, fb) = descend(ev, grid, &mut cache, b, fb);
        match look_past(ev, grid, &mut cache, b, fb, epsilon) {
            Some(lower) => (b, fb) = lower,
            None => break,
        }
    }
}

/// No solution at the start `i0` (the reference's theta3 lies outside the window in which
/// this pose is reachable, e.g. near a joint limit): probe outward with growing offsets,
/// both sides, for the first feasible grid point; `(i0, infinity)` if there is none.
fn probe_outward(
    ev: &mut Evaluator<'_>,
    grid: &Grid,
    cache: &mut GridCache,
    i0: usize,
) -> (usize, f64) {
    let n = grid.n;
    let (mut b, mut fb) = (i0, f64::INFINITY);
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
    (b, fb)
}

/// Descends from grid point `b` (value `fb`) to a grid local minimum: bracket the minimum
/// with doubling strides in the downhill direction, then golden-section steps inside the
/// bracket; repeated until neither neighbour is lower.
fn descend(
    ev: &mut Evaluator<'_>,
    grid: &Grid,
    cache: &mut GridCache,
    mut b: usize,
    mut fb: f64,
) -> (usize, f64) {
    let n = grid.n;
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
            return (b, fb);
        }
        let dir: isize = if fl < fr { -1 } else { 1 };
        let (a, c);
        (a, b, c, fb) = bracket(ev, grid, cache, b, dir, fl.min(fr));
        (b, fb) = golden_section(ev, grid, cache, (a, b, c), fb);
    }
}

/// A bracket `a < b < c` (in the direction `dir` of descent from `start`, whose neighbour in
/// that direction has value `f_next`) with f(b) below both ends: strides double while the
/// distance keeps falling. Returns `(a, b, c, f(b))`; `c == b` at the end of the range.
fn bracket(
    ev: &mut Evaluator<'_>,
    grid: &Grid,
    cache: &mut GridCache,
    start: usize,
    dir: isize,
    f_next: f64,
) -> (usize, usize, usize, f64) {
    let n = grid.n;
    let mut a = start;
    let mut b = (start as isize + dir) as usize;
    let mut fb = f_next;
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
    (a, b, c, fb)
}

/// Golden-section steps on the grid indices between the bracket's ends `a` and `c` (in
/// index order) around `b` (value `fb`); returns the lowest point found and its value.
fn golden_section(
    ev: &mut Evaluator<'_>,
    grid: &Grid,
    cache: &mut GridCache,
    (a, mut b, c): (usize, usize, usize),
    mut fb: f64,
) -> (usize, f64) {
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
    (b, fb)
}

/// Looks past the grid minimum `b` on both sides while the distance stays within `epsilon`
/// of `fb` (ERRATA, Fig. 6); the first lower point found, from which the descent restarts.
fn look_past(
    ev: &mut Evaluator<'_>,
    grid: &Grid,
    cache: &mut GridCache,
    b: usize,
    fb: f64,
    epsilon: f64,
) -> Option<(usize, f64)> {
    let n = grid.n;
    for dir in [-1isize, 1] {
        let mut j = b as isize;
        loop {
            j += dir;
            if j < 0 || j >= n as isize {
                break;
            }
            let fj = cache.get(ev, grid, j as usize);
            if fj < fb {
                return Some((j as usize, fj));
            }
            // fj is finite or infinite, never NaN (a NaN distance is impossible: finite inputs).
            if fj > fb + epsilon || fj.is_infinite() {
                break;
            }
        }
    }
    None
}

/// Refinement of [`SearchMethod::Refined`](super::SearchMethod::Refined): between the grid neighbours of the best sample,
/// the joint angles are interpolated linearly between evaluated samples; the Manhattan
/// distance of that model is piecewise linear, so its minimum is at a sample or at a kink
/// where one joint meets its reference value. Evaluate the true distance there and repeat with
/// the new sample until the model agrees with the truth or `max_steps` is reached.
///
/// When the best sample has no feasible sample on one side (the edge of the theta3 window in
/// which the pose is reachable, where the angles change steeply and the distance often dips),
/// the linear model cannot see that side; then the contracting steps of Fig. 8 follow. Only
/// improvements are kept, so the result is never farther than the local search's.
pub(super) fn refine_model(ev: &mut Evaluator<'_>, grid: &Grid, max_steps: usize) {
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

/// Below this |theta6| (rad), of the reference or of the best solution so far, the refined
/// search also runs [`near_wrist`]: the Manhattan distance's valley in theta3 narrows there as
/// |theta6| does, and the grid and its linear model step over it. On 3,000 seeded pairs 2 mrad
/// a joint apart, above 0.05 rad the linear model lands at most 0.007 rad (Manhattan) farther
/// than the known solution; under 0.02 rad, up to 0.06 rad farther, or on another branch.
pub(super) const WRIST_NEAR: f64 = 0.05;

/// Half-width (rad of theta3) of the window about the reference's theta3 that [`near_wrist`]
/// scans, and the scan's step. Between neighbouring knots of a dense path theta3 moves by a
/// few mrad, and up to about 0.03 rad in a re-alignment's 0.02 rad turns near the singularity
/// (a 0.02 rad window missed one there).
const WRIST_WINDOW: f64 = 0.05;
const WRIST_SCAN_STEP: f64 = 5e-4;

/// Golden-section steps of [`near_wrist`] inside the best scan sample's neighbourhood (the
/// bracket shrinks to 1e-3 * 0.618^40, far below rounding of the angles).
const WRIST_GOLDEN_STEPS: usize = 40;

/// The search near the wrist singularity (`theta6 = 0`, joints 5 and 7 aligned).
///
/// There, at fixed theta3, joints 5 and 7 swing by up to pi as the target passes the
/// singularity: the solution whose joint 5 stays where the reference's is lies in a theta3
/// valley about |theta6| wide, and a path crosses the singularity smoothly (theta6 through
/// zero, joints 5 and 7 continuous) only if every knot finds that valley. The valley is far
/// narrower than the grid step, so: a dense scan of the window about the reference's theta3,
/// then golden section about the best sample. Runs only when the reference's or the best
/// solution's |theta6| is under [`WRIST_NEAR`] (there the linear model of [`refine_model`]
/// lands up to 0.06 rad off the valley's floor even when it finds the valley); every sample
/// goes through the evaluator, so only an improvement changes the answer. About 240 IK
/// evaluations a knot near the singularity, against 5-10 elsewhere.
pub(super) fn near_wrist(ev: &mut Evaluator<'_>, grid: &Grid) {
    let wrist = crate::kinematics::WRIST_JOINT;
    let near = |q: &crate::math::Joints| q[wrist].abs() < WRIST_NEAR;
    if !(near(ev.reference) || ev.best.is_some_and(|b| near(&b.q))) {
        return;
    }
    let t_ref = ev.reference[2];
    let (lo, hi) = (
        (t_ref - WRIST_WINDOW).max(grid.lo),
        (t_ref + WRIST_WINDOW).min(grid.hi),
    );
    if lo >= hi {
        return;
    }
    let n = ((hi - lo) / WRIST_SCAN_STEP).ceil() as usize;
    let h = (hi - lo) / n as f64;
    let mut best: Option<(f64, f64)> = None; // (t3, distance)
    for k in 0..=n {
        let t = lo + h * k as f64;
        let d = ev.eval(t);
        if d.is_finite() && best.is_none_or(|(_, b)| d < b) {
            best = Some((t, d));
        }
    }
    let Some((t0, _)) = best else { return };
    let (mut a, mut b) = ((t0 - h).max(lo), (t0 + h).min(hi));
    const G: f64 = 0.618_033_988_749_894_9;
    let mut c = b - G * (b - a);
    let mut d = a + G * (b - a);
    let (mut fc, mut fd) = (ev.eval(c), ev.eval(d));
    for _ in 0..WRIST_GOLDEN_STEPS {
        if fc < fd {
            b = d;
            d = c;
            fd = fc;
            c = b - G * (b - a);
            fc = ev.eval(c);
        } else {
            a = c;
            c = d;
            fc = fd;
            d = a + G * (b - a);
            fd = ev.eval(d);
        }
    }
}
