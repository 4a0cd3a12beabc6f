//! Derivative-free minimisers for the mesh fit (4.3.2): Nelder-Mead [55] and Hooke-Jeeves
//! [27], both with box bounds.
//!
//! The mesh cost (the average MTD over the sampled poses, Fig. 18) has kinks wherever the
//! closest features of the two meshes change, so gradient methods are a poor fit; the
//! dissertation names these two direct methods. Bounds come from the physical model (B on
//! the table cannot sink into it, A cannot be inside B): they rule out the spurious minima
//! that the MTD alone, blind to insides and outsides, admits (4.3.2). Candidates outside the
//! box are projected onto it.

use nalgebra::DVector;

use super::estimate::EstimateError;

/// A box `lower <= x <= upper` (entries may be infinite).
#[derive(Debug, Clone, PartialEq)]
pub struct Bounds {
    /// Lower bounds, one per parameter.
    pub lower: DVector<f64>,
    /// Upper bounds, one per parameter.
    pub upper: DVector<f64>,
}

impl Bounds {
    /// Projects `x` into the box.
    pub fn clamp(&self, x: &mut DVector<f64>) {
        for i in 0..x.len() {
            x[i] = x[i].clamp(self.lower[i], self.upper[i]);
        }
    }

    pub(crate) fn check(&self, x0: &DVector<f64>) -> Result<(), EstimateError> {
        let n = x0.len();
        if self.lower.len() != n || self.upper.len() != n {
            return Err(EstimateError::Invalid(format!(
                "bounds have {} and {} entries for {n} parameters",
                self.lower.len(),
                self.upper.len()
            )));
        }
        for i in 0..n {
            if !(self.lower[i] <= x0[i] && x0[i] <= self.upper[i]) {
                return Err(EstimateError::Invalid(format!(
                    "initial parameter {i} = {} is outside its bounds [{}, {}]",
                    x0[i], self.lower[i], self.upper[i]
                )));
            }
        }
        Ok(())
    }
}

/// Stopping rules of the direct searches.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DirectSearchOptions {
    /// Stop when the simplex (Nelder-Mead) or the step (Hooke-Jeeves) has shrunk to this
    /// fraction of the initial step in every coordinate. 1e-5 of a 5 mm step is 50 nm, far
    /// below what 2,000 poses with 10 um noise can resolve (~0.5 um).
    pub x_tolerance: f64,
    /// Nelder-Mead also needs the spread of the cost over the simplex below this (absolute,
    /// units of the cost).
    pub f_tolerance: f64,
    /// Budget of cost evaluations; stopping on it reports `converged = false`.
    pub max_evaluations: usize,
}

impl Default for DirectSearchOptions {
    fn default() -> Self {
        DirectSearchOptions {
            x_tolerance: 1e-5,
            f_tolerance: 1e-12,
            max_evaluations: 4000,
        }
    }
}

/// What a direct search found.
#[derive(Debug, Clone, PartialEq)]
pub struct DirectSearchReport {
    /// Best point.
    pub x: DVector<f64>,
    /// Cost there.
    pub f: f64,
    /// Iterations (Nelder-Mead: simplex updates; Hooke-Jeeves: exploratory rounds).
    pub iterations: usize,
    /// Cost evaluations.
    pub evaluations: usize,
    /// Whether the tolerance test (not the budget) stopped it.
    pub converged: bool,
}

fn validate(
    x0: &DVector<f64>,
    step: &DVector<f64>,
    bounds: Option<&Bounds>,
) -> Result<(), EstimateError> {
    if x0.is_empty() {
        return Err(EstimateError::Invalid("no free parameters".into()));
    }
    if step.len() != x0.len() || step.iter().any(|s| !(s.is_finite() && *s > 0.0)) {
        return Err(EstimateError::Invalid(
            "initial steps must be positive and one per parameter".into(),
        ));
    }
    if let Some(b) = bounds {
        b.check(x0)?;
    }
    Ok(())
}

/// The cost as the searches see it: NaN counts as +inf (an infinitely bad candidate),
/// points are clamped into the bounds, and evaluations are counted.
struct Objective<'b, F> {
    f: F,
    bounds: Option<&'b Bounds>,
    evaluations: usize,
}

impl<F: FnMut(&DVector<f64>) -> f64> Objective<'_, F> {
    fn eval(&mut self, x: &DVector<f64>) -> f64 {
        self.evaluations += 1;
        let v = (self.f)(x);
        if v.is_nan() {
            f64::INFINITY
        } else {
            v
        }
    }

    fn project(&self, mut x: DVector<f64>) -> DVector<f64> {
        if let Some(b) = self.bounds {
            b.clamp(&mut x);
        }
        x
    }

    /// The point projected into the bounds, and its cost.
    fn at(&mut self, x: DVector<f64>) -> (DVector<f64>, f64) {
        let x = self.project(x);
        let v = self.eval(&x);
        (x, v)
    }
}

/// Nelder-Mead simplex search (reflection 1, expansion 2, contraction 1/2, shrink 1/2) from
/// `x0` with an initial simplex of `x0 + step_i e_i`.
pub fn nelder_mead(
    f: impl FnMut(&DVector<f64>) -> f64,
    x0: &DVector<f64>,
    step: &DVector<f64>,
    bounds: Option<&Bounds>,
    opts: &DirectSearchOptions,
) -> Result<DirectSearchReport, EstimateError> {
    validate(x0, step, bounds)?;
    let n = x0.len();
    let mut obj = Objective {
        f,
        bounds,
        evaluations: 0,
    };
    let mut simplex = initial_simplex(&mut obj, x0, step);
    let mut iterations = 0;
    let mut converged = false;
    while obj.evaluations < opts.max_evaluations {
        simplex.sort_by(|a, b| a.1.total_cmp(&b.1));
        let best = &simplex[0];
        let size = simplex[1..]
            .iter()
            .flat_map(|(x, _)| (0..n).map(move |i| ((x[i] - best.0[i]) / step[i]).abs()))
            .fold(0.0, f64::max);
        if size < opts.x_tolerance
            && (simplex[n].1 - best.1).abs()
                <= opts.f_tolerance.max(0.0) + f64::EPSILON * best.1.abs()
            || size < opts.x_tolerance * 1e-3
        {
            converged = true;
            break;
        }
        iterations += 1;
        simplex_update(&mut obj, &mut simplex);
    }
    simplex.sort_by(|a, b| a.1.total_cmp(&b.1));
    let (x, fx) = simplex.swap_remove(0);
    Ok(DirectSearchReport {
        x,
        f: fx,
        iterations,
        evaluations: obj.evaluations,
        converged,
    })
}

/// `x0` and `x0 + step_i e_i` (the other way where that leaves the box), with their costs.
fn initial_simplex<F: FnMut(&DVector<f64>) -> f64>(
    obj: &mut Objective<'_, F>,
    x0: &DVector<f64>,
    step: &DVector<f64>,
) -> Vec<(DVector<f64>, f64)> {
    let n = x0.len();
    let mut simplex: Vec<(DVector<f64>, f64)> = Vec::with_capacity(n + 1);
    simplex.push((x0.clone(), obj.eval(x0)));
    for i in 0..n {
        let mut x = x0.clone();
        x[i] += step[i];
        if let Some(b) = obj.bounds {
            if x[i] > b.upper[i] {
                x[i] = x0[i] - step[i];
            }
        }
        simplex.push(obj.at(x));
    }
    simplex
}

/// One Nelder-Mead update of a simplex sorted best first: the worst vertex replaced by the
/// reflection, the expansion or a contraction, or the whole simplex shrunk towards the best.
fn simplex_update<F: FnMut(&DVector<f64>) -> f64>(
    obj: &mut Objective<'_, F>,
    simplex: &mut [(DVector<f64>, f64)],
) {
    let n = simplex.len() - 1;
    let centroid = simplex[..n].iter().map(|(x, _)| x).sum::<DVector<f64>>() / n as f64;
    let worst = simplex[n].clone();
    let (xr, fr) = obj.at(&centroid + (&centroid - &worst.0));
    if fr < simplex[0].1 {
        let (xe, fe) = obj.at(&centroid + (&xr - &centroid) * 2.0);
        simplex[n] = if fe < fr { (xe, fe) } else { (xr, fr) };
    } else if fr < simplex[n - 1].1 {
        simplex[n] = (xr, fr);
    } else {
        // Contraction: outside if the reflection improved on the worst, else inside.
        let (xc, fc) = if fr < worst.1 {
            obj.at(&centroid + (&xr - &centroid) * 0.5)
        } else {
            obj.at(&centroid + (&worst.0 - &centroid) * 0.5)
        };
        if fc < worst.1.min(fr) {
            simplex[n] = (xc, fc);
        } else {
            let b = simplex[0].0.clone();
            for v in simplex.iter_mut().skip(1) {
                *v = obj.at(&b + (&v.0 - &b) * 0.5);
            }
        }
    }
}

/// Hooke-Jeeves pattern search: exploratory moves of `step_i` along each coordinate, a
/// pattern move along the last improvement, and halving of the steps when nothing improves.
pub fn hooke_jeeves(
    f: impl FnMut(&DVector<f64>) -> f64,
    x0: &DVector<f64>,
    step: &DVector<f64>,
    bounds: Option<&Bounds>,
    opts: &DirectSearchOptions,
) -> Result<DirectSearchReport, EstimateError> {
    validate(x0, step, bounds)?;
    let n = x0.len();
    let mut obj = Objective {
        f,
        bounds,
        evaluations: 0,
    };
    let mut h = step.clone();
    let mut base = x0.clone();
    let mut fbase = obj.eval(&base);
    let mut iterations = 0;
    let mut converged = false;
    while obj.evaluations < opts.max_evaluations {
        if (0..n).all(|i| h[i] < opts.x_tolerance * step[i]) {
            converged = true;
            break;
        }
        iterations += 1;
        let (x1, f1) = explore(&mut obj, &base, fbase, &h);
        if f1 < fbase {
            (base, fbase) = pattern_moves(&mut obj, base, (x1, f1), &h, opts.max_evaluations);
        } else {
            h *= 0.5;
        }
    }
    Ok(DirectSearchReport {
        x: base,
        f: fbase,
        iterations,
        evaluations: obj.evaluations,
        converged,
    })
}

/// Hooke-Jeeves' exploratory move around `base` (cost `fb`): +h, then -h, per coordinate,
/// keeping each improvement.
fn explore<F: FnMut(&DVector<f64>) -> f64>(
    obj: &mut Objective<'_, F>,
    base: &DVector<f64>,
    fb: f64,
    h: &DVector<f64>,
) -> (DVector<f64>, f64) {
    let mut x = base.clone();
    let mut fx = fb;
    for i in 0..x.len() {
        for sign in [1.0, -1.0] {
            let mut y = x.clone();
            y[i] += sign * h[i];
            let y = obj.project(y);
            if y[i] == x[i] {
                continue;
            }
            let fy = obj.eval(&y);
            if fy < fx {
                x = y;
                fx = fy;
                break;
            }
        }
    }
    (x, fx)
}

/// Pattern moves from `prev` through the improved point `cur` while they keep improving
/// (or the budget ends); returns the last improved point and its cost.
fn pattern_moves<F: FnMut(&DVector<f64>) -> f64>(
    obj: &mut Objective<'_, F>,
    mut prev: DVector<f64>,
    (mut cur, mut fcur): (DVector<f64>, f64),
    h: &DVector<f64>,
    max_evaluations: usize,
) -> (DVector<f64>, f64) {
    while obj.evaluations < max_evaluations {
        let (xp, fp) = obj.at(&cur + (&cur - &prev));
        let (x2, f2) = explore(obj, &xp, fp, h);
        if f2 < fcur {
            prev = cur;
            cur = x2;
            fcur = f2;
        } else {
            break;
        }
    }
    (cur, fcur)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn rosenbrock(x: &DVector<f64>) -> f64 {
        (1.0 - x[0]).powi(2) + 100.0 * (x[1] - x[0] * x[0]).powi(2)
    }

    /// A kinked (mean-absolute) cost like the mesh cost: minimum at (0.3, -0.2, 0.1).
    fn kinked(x: &DVector<f64>) -> f64 {
        (x[0] - 0.3).abs()
            + 2.0 * (x[1] + 0.2).abs()
            + (x[2] - 0.1).abs()
            + (x[0] + x[1] - 0.1).powi(2)
    }

    #[test]
    fn both_find_known_minima() {
        let opts = DirectSearchOptions {
            max_evaluations: 20_000,
            x_tolerance: 1e-8,
            ..Default::default()
        };
        let x0 = DVector::from_vec(vec![-1.2, 1.0]);
        let step = DVector::from_vec(vec![0.1, 0.1]);
        for r in [
            nelder_mead(rosenbrock, &x0, &step, None, &opts).unwrap(),
            hooke_jeeves(rosenbrock, &x0, &step, None, &opts).unwrap(),
        ] {
            assert!(r.converged);
            assert!(
                (r.x[0] - 1.0).abs() < 1e-4 && (r.x[1] - 1.0).abs() < 1e-4,
                "{:?}",
                r.x
            );
        }
        let x0 = DVector::zeros(3);
        let step = DVector::from_element(3, 0.05);
        for r in [
            nelder_mead(kinked, &x0, &step, None, &opts).unwrap(),
            hooke_jeeves(kinked, &x0, &step, None, &opts).unwrap(),
        ] {
            let truth = DVector::from_vec(vec![0.3, -0.2, 0.1]);
            assert!((&r.x - truth).amax() < 1e-6, "{:?}", r.x);
        }
    }

    #[test]
    fn bounds_hold_and_bind() {
        // Unconstrained minimum at x = 1; the box stops it at 0.5.
        let f = |x: &DVector<f64>| (x[0] - 1.0).powi(2) + x[1] * x[1];
        let b = Bounds {
            lower: DVector::from_vec(vec![-1.0, -1.0]),
            upper: DVector::from_vec(vec![0.5, 1.0]),
        };
        let x0 = DVector::from_vec(vec![0.0, 0.3]);
        let step = DVector::from_vec(vec![0.2, 0.2]);
        let opts = DirectSearchOptions::default();
        for r in [
            nelder_mead(f, &x0, &step, Some(&b), &opts).unwrap(),
            hooke_jeeves(f, &x0, &step, Some(&b), &opts).unwrap(),
        ] {
            assert!(
                (r.x[0] - 0.5).abs() < 1e-6 && r.x[1].abs() < 1e-5,
                "{:?}",
                r.x
            );
        }
        let outside = DVector::from_vec(vec![0.9, 0.0]);
        assert!(nelder_mead(f, &outside, &step, Some(&b), &opts).is_err());
        assert!(hooke_jeeves(f, &x0, &DVector::from_vec(vec![0.0, 0.1]), None, &opts).is_err());
    }

    #[test]
    fn budget_is_reported_not_hidden() {
        let opts = DirectSearchOptions {
            max_evaluations: 30,
            ..Default::default()
        };
        let x0 = DVector::from_vec(vec![-1.2, 1.0]);
        let step = DVector::from_vec(vec![0.1, 0.1]);
        let r = nelder_mead(rosenbrock, &x0, &step, None, &opts).unwrap();
        assert!(!r.converged && r.evaluations <= 33);
        let r = hooke_jeeves(rosenbrock, &x0, &step, None, &opts).unwrap();
        assert!(!r.converged);
    }
}
