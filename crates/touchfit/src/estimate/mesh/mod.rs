//! Convex-mesh pose fit (dissertation 4.3.2, Fig. 18): the average MTD between A (at
//! `x_we(t) * x_ea`) and B (at `x_wb`) over all sampled poses, minimised over a chosen
//! subset of the 12 pose parameters of `x_wb` and `x_ea` by one of two solvers
//! ([`MeshSolver`]):
//! - `GaussNewton` (the default): least squares on the per-pose signed MTDs, with the
//!   residual Jacobian built analytically from each MTD's direction and contact point
//!   ([`contact`], [`gauss_newton`]); a handful of MTD batches instead of hundreds;
//! - `DirectSearch`: the dissertation's method, Nelder-Mead or Hooke-Jeeves on the cost of
//!   Fig. 18, which needs no derivative at all.
//!
//! The distance is a [`MeshDistance`]: any closure `(x_wa, x_wb) -> signed distance`
//! (positive apart, negative overlapping, as the MTD of 2.4), so that any MTD (exact or
//! fast, between meshes or features) plugs in, or [`MeshPairDistance`], which also gives
//! the contact geometry. Without contacts Gauss-Newton differentiates each pose's distance
//! numerically. The poses are evaluated in parallel (rayon).
//!
//! # Parameters
//! Each free DOF is a correction of the initial pose: `b.tx, b.ty, b.tz` translate B in
//! world axes, `b.rx, b.ry, b.rz` rotate B about world-parallel axes through B's origin
//! (`x_wb = (t0 + dt, Rot(dr) R0)`); `a.*` do the same for `x_ea` in E's axes through A's
//! origin. Rotation parameters compose as one rotation vector.
//!
//! # Uncertainty
//! At the optimum the fit takes the per-pose signed distances `d_i` as residuals and
//! reports `s^2 (J^T J)^-1` with `s^2 = sum d_i^2 / (k - n)`: the covariance a
//! least-squares fit of the same residuals would have. Gauss-Newton is that fit, and `J`
//! is its analytic Jacobian at the optimum (the exact derivative of each MTD where it is
//! differentiable; a test checks it against central differences). A direct search has no
//! Jacobian, so there `J` is taken by central finite differences (steps
//! [`MeshFitOptions::fd_step_m`], [`MeshFitOptions::fd_step_rad`]). With the mean-absolute cost of Fig. 18 (an L1 fit)
//! the true spread is up to ~1.25x larger for Gaussian noise (the L1 efficiency), which
//! the tests allow for; [`MeshCost::MeanSquare`] matches the model exactly.

pub mod contact;
mod dof;
pub mod gauss_newton;
mod pieces;

pub use contact::{MeshContact, MeshDistance, MeshPairDistance};
pub use dof::{poses_from_params, PoseDof};
pub use pieces::PiecesDistance;

use nalgebra::{DMatrix, DVector};
use rayon::prelude::*;

use super::direct_search::{
    hooke_jeeves, nelder_mead, Bounds, DirectSearchOptions, DirectSearchReport,
};
use super::estimate::{least_squares_covariance, Estimate, EstimateError};
use crate::geometry::{mtd_exact, ConvexMesh, MtdFast, MtdMethod};
use crate::math::Pose;

/// Which cost over the per-pose signed distances `d_i` the mesh fit minimises.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum MeshCost {
    /// Fig. 18: the mean of `MTD+ = |d_i|`.
    MeanAbs,
    /// The mean of `d_i^2`: smooth at the optimum and consistent with the covariance.
    MeanSquare,
}

/// The minimiser of [`fit_mesh`].
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum MeshSolver {
    /// Gauss-Newton on the per-pose signed distances with the analytic Jacobian (see the
    /// module docs); minimises their sum of squares whatever [`MeshFitOptions::cost`] says
    /// (the cost is reported at the optimum).
    GaussNewton,
    /// The direct search of Fig. 18 ([`MeshFitOptions::method`]) on [`MeshFitOptions::cost`],
    /// polished by Gauss-Newton after a coarse search.
    DirectSearch,
}

/// The direct search used by [`fit_mesh`] with [`MeshSolver::DirectSearch`].
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum DirectSearchMethod {
    /// Nelder-Mead simplex \[55\].
    NelderMead,
    /// Hooke-Jeeves pattern search \[27\].
    HookeJeeves,
}

/// Options of [`fit_mesh`].
#[derive(Debug, Clone, PartialEq)]
pub struct MeshFitOptions {
    /// The solver (default Gauss-Newton).
    pub solver: MeshSolver,
    /// The direct search, for [`MeshSolver::DirectSearch`].
    pub method: DirectSearchMethod,
    /// The cost.
    pub cost: MeshCost,
    /// Bounds on the corrections, one per free DOF (from the physical model, 4.3.2), or
    /// `None` for unbounded.
    pub bounds: Option<Bounds>,
    /// Initial step per free DOF; `None` takes 5 mm and 0.02 rad (about the initial error
    /// the dissertation's experiments started with divided by four).
    pub step: Option<DVector<f64>>,
    /// Stopping rules.
    pub search: DirectSearchOptions,
    /// Coarse-to-fine: if `Some(k)` with `k` less than the number of poses, the solver
    /// first runs on `k` evenly strided poses only. Gauss-Newton then continues on all
    /// poses from the subset's optimum. The direct search and its optimum is then polished on
    /// all poses by at most [`MeshFitOptions::polish_iterations`] Gauss-Newton steps on the
    /// per-pose signed distances (finite-difference Jacobian, steps halved until the sum
    /// of squares decreases, bounds respected). The result is then the least-squares
    /// optimum of the signed MTDs, i.e. that of [`MeshCost::MeanSquare`]. Most of a
    /// direct search's evaluations are spent far from the optimum, where a subset tells
    /// the way as well as the full set; this cuts the full-set evaluations from ~800 to
    /// ~40 for 6 DOFs.
    pub coarse_poses: Option<usize>,
    /// Gauss-Newton steps of the polish after a coarse direct search (default 3).
    pub polish_iterations: usize,
    /// [`MeshSolver::GaussNewton`]: stop when the proposed step is below this in every
    /// coordinate (m or rad; default 1e-10, far below the ~1e-7 the data resolve).
    pub gn_tolerance: f64,
    /// [`MeshSolver::GaussNewton`]: at most this many steps per stage (default 30).
    pub gn_max_iterations: usize,
    /// `x_tolerance` of the coarse search (fraction of the initial step; default 1e-3, i.e.
    /// 5 um and 2e-5 rad): the polish takes it from there, so the subset search need not
    /// resolve what only the full set can.
    pub coarse_tolerance: f64,
    /// Finite-difference step for the covariance, translations (m). 1e-5 m: above the
    /// rounding of a distance of ~0.5 m (1e-16 relative) by far, below the 1e-4 m scale on
    /// which the closest features of ~200-vertex meshes change.
    pub fd_step_m: f64,
    /// Finite-difference step for the covariance, rotations (rad).
    pub fd_step_rad: f64,
}

impl Default for MeshFitOptions {
    fn default() -> Self {
        MeshFitOptions {
            solver: MeshSolver::GaussNewton,
            method: DirectSearchMethod::NelderMead,
            cost: MeshCost::MeanAbs,
            bounds: None,
            step: None,
            search: DirectSearchOptions::default(),
            coarse_poses: None,
            polish_iterations: 3,
            gn_tolerance: 1e-10,
            gn_max_iterations: 30,
            coarse_tolerance: 1e-3,
            fd_step_m: 1e-5,
            fd_step_rad: 1e-4,
        }
    }
}

/// Result of [`fit_mesh`].
#[derive(Debug, Clone, PartialEq)]
pub struct MeshFit {
    /// Fitted pose of B.
    pub x_wb: Pose,
    /// Fitted grasp.
    pub x_ea: Pose,
    /// The corrections of the free DOFs (names "b.tx" ...), their covariance (see the
    /// module docs), `rms` of the per-pose signed distances (m).
    pub estimate: Estimate,
    /// The cost at the optimum (m for MeanAbs, m^2 for MeanSquare).
    pub cost: f64,
    /// Passes over the poses: cost evaluations of the direct search (over the subset when
    /// coarse) plus evaluations of the per-pose distances over all poses (polish and
    /// covariance Jacobian); for Gauss-Newton its linearisations (one MTD per pose each,
    /// over the subset and then over all poses).
    pub evaluations: usize,
}

/// Per-pose signed distances for the given poses, in parallel.
pub fn signed_distances<D>(x_we: &[Pose], x_ea: &Pose, x_wb: &Pose, distance: &D) -> Vec<f64>
where
    D: Fn(&Pose, &Pose) -> f64 + Sync,
{
    x_we.par_iter()
        .map(|x| distance(&(x * x_ea), x_wb))
        .collect()
}

/// The cost of Fig. 18 (or the mean square) for the given poses, in parallel.
pub fn mesh_cost<D>(x_we: &[Pose], x_ea: &Pose, x_wb: &Pose, distance: &D, cost: MeshCost) -> f64
where
    D: Fn(&Pose, &Pose) -> f64 + Sync,
{
    if x_we.is_empty() {
        return f64::INFINITY; // Fig. 18, line 17
    }
    let sum: f64 = x_we
        .par_iter()
        .map(|x| {
            let d = distance(&(x * x_ea), x_wb);
            match cost {
                MeshCost::MeanAbs => d.abs(),
                MeshCost::MeanSquare => d * d,
            }
        })
        .sum();
    sum / x_we.len() as f64
}

/// Fits the free DOFs of `x_wb` and `x_ea` to the sampled end-effector poses `x_we` of an
/// exploratory move in contact (4.3.2), from the initial `x_wb0`, `x_ea0`.
///
/// Gauss-Newton: on the subset when `opts.coarse_poses` asks for one, then on all poses,
/// with the covariance from the final analytic Jacobian. Direct search: the direct search of Fig. 18 (over an evenly spaced subset of the poses when
/// `opts.coarse_poses` asks for one), then Gauss-Newton polishing on all poses after a
/// coarse search, then the covariance from the Jacobian of the per-pose distances.
///
/// Errors: no poses, fewer poses than free DOFs, a DOF the data do not determine (e.g.
/// translating B along the face that A slid on), bad bounds or steps.
pub fn fit_mesh<D>(
    x_we: &[Pose],
    x_ea0: &Pose,
    x_wb0: &Pose,
    free: &[PoseDof],
    distance: D,
    opts: &MeshFitOptions,
) -> Result<MeshFit, EstimateError>
where
    D: MeshDistance,
{
    check_fit_inputs(x_we, free)?;
    let fit = MeshProblem {
        x_we,
        x_ea0,
        x_wb0,
        free,
        distance: &distance,
        opts,
    };
    if opts.solver == MeshSolver::GaussNewton {
        return fit.fit_gauss_newton();
    }
    let n = free.len();
    let step = opts.step.clone().unwrap_or_else(|| {
        // 5 mm along a translation, 0.02 rad about a rotation.
        DVector::from_iterator(
            n,
            free.iter()
                .map(|d| if d.is_rotation() { 0.02 } else { 0.005 }),
        )
    });
    let x0 = DVector::zeros(n);
    let coarse = opts.coarse_poses.filter(|&k| k > n && k < x_we.len());
    let mut report = match coarse {
        Some(k) => {
            let subset: Vec<Pose> = (0..k).map(|i| x_we[i * x_we.len() / k]).collect();
            let coarse_opts = DirectSearchOptions {
                x_tolerance: opts.coarse_tolerance.max(opts.search.x_tolerance),
                // The simplex size alone decides: the cost spread of a subset says little.
                f_tolerance: f64::INFINITY,
                ..opts.search
            };
            fit.search(&subset, &x0, &step, &coarse_opts)?
        }
        None => fit.search(x_we, &x0, &step, &opts.search)?,
    };
    let mut r = fit.residuals(&report.x);
    let mut jac = fit.jacobian(&report.x);
    let mut full_evaluations = 1 + 2 * n;
    let polished = report.x.len() == n && coarse.is_some();
    if polished {
        full_evaluations += fit.polish(&mut report, &mut r, &mut jac);
    }
    report.evaluations += full_evaluations;
    if let Some(i) = r.iter().position(|v| !v.is_finite()) {
        return Err(EstimateError::Solver {
            method: "mesh fit",
            reason: format!("the distance at pose {i} is not finite at the optimum"),
        });
    }
    let names: Vec<String> = free.iter().map(|d| d.name().to_string()).collect();
    let (covariance, rms) = least_squares_covariance(&jac, &r, &names)?;
    let (x_wb, x_ea) = poses_from_params(x_wb0, x_ea0, free, &report.x);
    Ok(MeshFit {
        x_wb,
        x_ea,
        estimate: Estimate {
            names,
            params: report.x,
            covariance,
            rms,
            residuals: x_we.len(),
            iterations: report.iterations,
            converged: report.converged,
            method: method_name(opts.method, polished).into(),
        },
        cost: report.f,
        evaluations: report.evaluations,
    })
}

/// The estimate's method: the search, and the polish when there was one.
fn method_name(method: DirectSearchMethod, polished: bool) -> &'static str {
    match (method, polished) {
        (DirectSearchMethod::NelderMead, false) => "nelder-mead",
        (DirectSearchMethod::HookeJeeves, false) => "hooke-jeeves",
        (DirectSearchMethod::NelderMead, true) => "nelder-mead (subset) + gauss-newton (all poses)",
        (DirectSearchMethod::HookeJeeves, true) => {
            "hooke-jeeves (subset) + gauss-newton (all poses)"
        }
    }
}

/// The free DOFs (some, none twice) and the poses (more than DOFs, finite) of a mesh fit.
fn check_fit_inputs(x_we: &[Pose], free: &[PoseDof]) -> Result<(), EstimateError> {
    let n = free.len();
    if n == 0 {
        return Err(EstimateError::Invalid("no free DOFs".into()));
    }
    for (i, d) in free.iter().enumerate() {
        if free[..i].contains(d) {
            return Err(EstimateError::Invalid(format!(
                "DOF {} is listed twice",
                d.name()
            )));
        }
    }
    if x_we.len() <= n {
        return Err(EstimateError::TooFewData {
            what: "end-effector poses",
            got: x_we.len(),
            need: n + 1,
        });
    }
    for (index, x) in x_we.iter().enumerate() {
        if !x.to_homogeneous().iter().all(|v| v.is_finite()) {
            return Err(EstimateError::NonFinite {
                what: "end-effector pose",
                index,
            });
        }
    }
    Ok(())
}

/// One mesh fit's data and settings: the cost, the per-pose distances and their Jacobian as
/// functions of the free DOFs' corrections `p`.
struct MeshProblem<'a, D> {
    x_we: &'a [Pose],
    x_ea0: &'a Pose,
    x_wb0: &'a Pose,
    free: &'a [PoseDof],
    distance: &'a D,
    opts: &'a MeshFitOptions,
}

impl<D> MeshProblem<'_, D>
where
    D: MeshDistance,
{
    /// [`fit_mesh`] with [`MeshSolver::GaussNewton`].
    fn fit_gauss_newton(&self) -> Result<MeshFit, EstimateError> {
        let n = self.free.len();
        let mut x = DVector::zeros(n);
        if let Some(b) = &self.opts.bounds {
            b.check(&x)?;
        }
        let (tol, iters) = (self.opts.gn_tolerance, self.opts.gn_max_iterations);
        let mut evaluations = 0;
        let mut iterations = 0;
        let coarse = self
            .opts
            .coarse_poses
            .filter(|&k| k > n && k < self.x_we.len());
        if let Some(k) = coarse {
            let subset: Vec<Pose> = (0..k).map(|i| self.x_we[i * self.x_we.len() / k]).collect();
            // The subset need not resolve what only the full set can.
            let sub = self.gauss_newton(&subset, x, tol.max(1e-7), iters)?;
            evaluations += sub.evaluations;
            iterations += sub.iterations;
            x = sub.x;
        }
        let gn = self.gauss_newton(self.x_we, x, tol, iters)?;
        let names: Vec<String> = self.free.iter().map(|d| d.name().to_string()).collect();
        let (covariance, rms) = least_squares_covariance(&gn.lin.jac, &gn.lin.r, &names)?;
        let (x_wb, x_ea) = poses_from_params(self.x_wb0, self.x_ea0, self.free, &gn.x);
        let k = gn.lin.r.len() as f64;
        let cost = match self.opts.cost {
            MeshCost::MeanAbs => gn.lin.r.iter().map(|d| d.abs()).sum::<f64>() / k,
            MeshCost::MeanSquare => gn.lin.r.norm_squared() / k,
        };
        let method = if coarse.is_some() {
            "gauss-newton (subset, then all poses; analytic Jacobian)"
        } else {
            "gauss-newton (analytic Jacobian)"
        };
        Ok(MeshFit {
            x_wb,
            x_ea,
            estimate: Estimate {
                names,
                params: gn.x,
                covariance,
                rms,
                residuals: self.x_we.len(),
                iterations: iterations + gn.iterations,
                converged: gn.converged,
                method: method.into(),
            },
            cost,
            evaluations: evaluations + gn.evaluations,
        })
    }

    /// The direct search of Fig. 18 over `poses` from `x0`.
    fn search(
        &self,
        poses: &[Pose],
        x0: &DVector<f64>,
        step: &DVector<f64>,
        sopts: &DirectSearchOptions,
    ) -> Result<DirectSearchReport, EstimateError> {
        let dist = |a: &Pose, b: &Pose| self.distance.distance(a, b);
        let f = |p: &DVector<f64>| {
            let (x_wb, x_ea) = poses_from_params(self.x_wb0, self.x_ea0, self.free, p);
            mesh_cost(poses, &x_ea, &x_wb, &dist, self.opts.cost)
        };
        let bounds = self.opts.bounds.as_ref();
        match self.opts.method {
            DirectSearchMethod::NelderMead => nelder_mead(f, x0, step, bounds, sopts),
            DirectSearchMethod::HookeJeeves => hooke_jeeves(f, x0, step, bounds, sopts),
        }
    }

    /// Per-pose signed distances over all poses at `p`.
    fn residuals(&self, p: &DVector<f64>) -> DVector<f64> {
        let (x_wb, x_ea) = poses_from_params(self.x_wb0, self.x_ea0, self.free, p);
        let dist = |a: &Pose, b: &Pose| self.distance.distance(a, b);
        DVector::from_vec(signed_distances(self.x_we, &x_ea, &x_wb, &dist))
    }

    /// The residuals' central-difference Jacobian at `p`.
    fn jacobian(&self, p: &DVector<f64>) -> DMatrix<f64> {
        let mut jac = DMatrix::zeros(self.x_we.len(), self.free.len());
        for (k, d) in self.free.iter().enumerate() {
            let h = if d.is_rotation() {
                self.opts.fd_step_rad
            } else {
                self.opts.fd_step_m
            };
            let mut xp = p.clone();
            let mut xm = p.clone();
            xp[k] += h;
            xm[k] -= h;
            let col = (self.residuals(&xp) - self.residuals(&xm)) / (2.0 * h);
            jac.set_column(k, &col);
        }
        jac
    }

    /// Gauss-Newton on all poses from a coarse search's optimum, with step halving; updates
    /// the report (point, iterations, cost over all poses), the residuals and the Jacobian
    /// there, and returns the evaluations of the per-pose distances it spent.
    fn polish(
        &self,
        report: &mut DirectSearchReport,
        r: &mut DVector<f64>,
        jac: &mut DMatrix<f64>,
    ) -> usize {
        let n = self.free.len();
        let mut evaluations = 0;
        for _ in 0..self.opts.polish_iterations {
            // Gauss-Newton step J dx = -r by SVD (rank is checked later for the covariance).
            let Ok(dx) = jac.clone().svd(true, true).solve(&(-&*r), 1e-12) else {
                break;
            };
            let ss = r.norm_squared();
            let mut t = 1.0;
            let mut improved = false;
            for _ in 0..5 {
                let mut x = &report.x + &dx * t;
                if let Some(b) = &self.opts.bounds {
                    b.clamp(&mut x);
                }
                let rn = self.residuals(&x);
                evaluations += 1;
                if rn.iter().all(|v| v.is_finite()) && rn.norm_squared() < ss {
                    report.x = x;
                    *r = rn;
                    improved = true;
                    break;
                }
                t *= 0.5;
            }
            if !improved {
                break;
            }
            *jac = self.jacobian(&report.x);
            evaluations += 2 * n;
            report.iterations += 1;
            if (&dx * t).amax() < 1e-9 {
                break;
            }
        }
        let (x_wb, x_ea) = poses_from_params(self.x_wb0, self.x_ea0, self.free, &report.x);
        let dist = |a: &Pose, b: &Pose| self.distance.distance(a, b);
        report.f = mesh_cost(self.x_we, &x_ea, &x_wb, &dist, self.opts.cost);
        evaluations
    }
}

/// [`fit_mesh`] with the signed MTD between two convex meshes (Fig. 18, Fig. 19) as the
/// distance: `MtdMethod::Fast` (GJK/EPA, polished; prepared once for all calls; with
/// contacts, so Gauss-Newton's Jacobian is analytic) or `MtdMethod::Exact` (the
/// Minkowski-difference hull, slow; the reference). An MTD that fails counts as NaN, i.e.
/// an infinitely bad candidate.
pub fn fit_meshes(
    x_we: &[Pose],
    x_ea0: &Pose,
    x_wb0: &Pose,
    free: &[PoseDof],
    mesh_a: &ConvexMesh,
    mesh_b: &ConvexMesh,
    mtd: MtdMethod,
    opts: &MeshFitOptions,
) -> Result<MeshFit, EstimateError> {
    match mtd {
        MtdMethod::Fast => {
            let fast = MtdFast::new(mesh_a, mesh_b);
            let pair = MeshPairDistance {
                mesh_a,
                mesh_b,
                fast: &fast,
            };
            fit_mesh(x_we, x_ea0, x_wb0, free, pair, opts)
        }
        MtdMethod::Exact => fit_mesh(
            x_we,
            x_ea0,
            x_wb0,
            free,
            |a: &Pose, b: &Pose| mtd_exact(mesh_a, a, mesh_b, b).map_or(f64::NAN, |m| m.distance),
            opts,
        ),
    }
}

#[cfg(test)]
mod gn_tests;
#[cfg(test)]
mod tests;
