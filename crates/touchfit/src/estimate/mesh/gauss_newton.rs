//! Gauss-Newton on the per-pose signed MTDs ([`super::MeshSolver::GaussNewton`]): the
//! residual Jacobian row of each pose from its contact normal and point (see
//! [`super::contact`]), one batch of MTDs per iteration.
//!
//! A pose's distance `d_i` changes by `n . (dp_b - dp_a)` at the contact. With the
//! parameters of [`super::PoseDof`] (B: `x_wb = (t0 + dt, exp(v) R0)` in world axes through
//! B's origin; A: `x_ea = (t0 + dt, exp(v) R0)` in E's axes through A's origin), a change
//! `dv` of a rotation vector turns the body by `J_l(v) dv` (world or E axes; `J_l` the
//! left Jacobian of SO(3)), so the row is
//! - B: `dd/dt = n`, `dd/dv = J_l(v)^T ((p - o_b) x n)`;
//! - A: `dd/dt = -n_e`, `dd/dv = -J_l(v)^T ((p_e - o_a) x n_e)` with `n_e = R_we^T n` and
//!   `p_e` the contact point in E.
//!
//! Where a pose has no contact (the distance gives no geometry, or A and B touch exactly)
//! its row is taken by central differences of its distance alone.

use nalgebra::{DMatrix, DVector, Matrix3, Vector3};
use rayon::prelude::*;

use super::contact::MeshDistance;
use super::dof::{full_params, poses_from_params};
use super::MeshProblem;
use crate::estimate::EstimateError;
use crate::math::Pose;

/// Poses per rayon task: a batch of MTDs on the same two meshes stays in cache, and on two
/// cores fewer, larger tasks cost less scheduling than one task per pose.
const BATCH: usize = 64;

/// The left Jacobian of SO(3) at the rotation vector `v`: `exp(v + dv) = exp(J_l dv) exp(v)`
/// to first order.
#[must_use]
pub fn so3_left_jacobian(v: &Vector3<f64>) -> Matrix3<f64> {
    let th2 = v.norm_squared();
    let k = v.cross_matrix();
    let (a, b) = if th2 < 1e-8 {
        // Series: (1 - cos t) / t^2 = 1/2 - t^2/24, (t - sin t) / t^3 = 1/6 - t^2/120.
        (0.5 - th2 / 24.0, 1.0 / 6.0 - th2 / 120.0)
    } else {
        let th = th2.sqrt();
        ((1.0 - th.cos()) / th2, (th - th.sin()) / (th2 * th))
    };
    Matrix3::identity() + k * a + k * k * b
}

/// The residuals (signed distances) and their Jacobian at one parameter point.
#[derive(Debug, Clone)]
pub(super) struct Linearization {
    pub r: DVector<f64>,
    pub jac: DMatrix<f64>,
}

/// What Gauss-Newton did.
#[derive(Debug, Clone)]
pub(super) struct GaussNewtonReport {
    pub x: DVector<f64>,
    pub lin: Linearization,
    pub iterations: usize,
    /// Linearisations (each one batch of MTDs over the poses it ran on).
    pub evaluations: usize,
    pub converged: bool,
}

impl<D: MeshDistance> MeshProblem<'_, D> {
    /// The residuals and the analytic Jacobian over `poses` at `p`, in parallel batches.
    pub(super) fn linearize(&self, poses: &[Pose], p: &DVector<f64>) -> Linearization {
        let n = self.free.len();
        let (x_wb, x_ea) = poses_from_params(self.x_wb0, self.x_ea0, self.free, p);
        let v = full_params(self.free, p);
        let jl_b = so3_left_jacobian(&Vector3::new(v[3], v[4], v[5])).transpose();
        let jl_a = so3_left_jacobian(&Vector3::new(v[9], v[10], v[11])).transpose();
        let rows: Vec<(f64, [f64; 12])> = poses
            .par_iter()
            .with_min_len(BATCH)
            .map(|x_we| {
                let x_wa = x_we * x_ea;
                match self.distance.contact(&x_wa, &x_wb) {
                    Some(c) => {
                        let mut g = [0.0; 12];
                        let rb = jl_b * (c.point.coords - x_wb.translation.vector).cross(&c.normal);
                        let n_e = x_we.rotation.inverse() * c.normal;
                        let p_e = x_we.inverse_transform_point(&c.point);
                        let ra = jl_a * (p_e.coords - x_ea.translation.vector).cross(&n_e);
                        for i in 0..3 {
                            g[i] = c.normal[i];
                            g[3 + i] = rb[i];
                            g[6 + i] = -n_e[i];
                            g[9 + i] = -ra[i];
                        }
                        (c.distance, g)
                    }
                    None => self.numeric_row(x_we, p),
                }
            })
            .collect();
        let mut r = DVector::zeros(poses.len());
        let mut jac = DMatrix::zeros(poses.len(), n);
        for (i, (d, g)) in rows.iter().enumerate() {
            r[i] = *d;
            for (k, dof) in self.free.iter().enumerate() {
                jac[(i, k)] = g[dof.index()];
            }
        }
        Linearization { r, jac }
    }

    /// One pose's distance and its central-difference row (12 entries, free DOFs only set).
    fn numeric_row(&self, x_we: &Pose, p: &DVector<f64>) -> (f64, [f64; 12]) {
        let at = |q: &DVector<f64>| {
            let (x_wb, x_ea) = poses_from_params(self.x_wb0, self.x_ea0, self.free, q);
            self.distance.distance(&(x_we * x_ea), &x_wb)
        };
        let mut g = [0.0; 12];
        for (k, dof) in self.free.iter().enumerate() {
            let h = if dof.is_rotation() {
                self.opts.fd_step_rad
            } else {
                self.opts.fd_step_m
            };
            let (mut xp, mut xm) = (p.clone(), p.clone());
            xp[k] += h;
            xm[k] -= h;
            g[dof.index()] = (at(&xp) - at(&xm)) / (2.0 * h);
        }
        (at(p), g)
    }

    /// Gauss-Newton over `poses` from `x0`: the step solves `J dx = -r` (SVD), halved up to
    /// five times until the sum of squares decreases, clamped into the bounds. Stops when
    /// the proposed step is below `tolerance` in every coordinate (converged), when no
    /// halving decreases the sum of squares (converged if the step was below 1e3 times the
    /// tolerance: the noise floor of a non-smooth MTD), or after `max_iterations` steps.
    pub(super) fn gauss_newton(
        &self,
        poses: &[Pose],
        x0: DVector<f64>,
        tolerance: f64,
        max_iterations: usize,
    ) -> Result<GaussNewtonReport, EstimateError> {
        let mut x = x0;
        let mut lin = self.linearize(poses, &x);
        let mut evaluations = 1;
        if let Some(i) = lin.r.iter().position(|v| !v.is_finite()) {
            return Err(EstimateError::Solver {
                method: "gauss-newton",
                reason: format!("the distance at pose {i} is not finite at the start"),
            });
        }
        let mut converged = false;
        let mut iterations = 0;
        while iterations < max_iterations {
            let Ok(dx) = lin.jac.clone().svd(true, true).solve(&(-&lin.r), 1e-12) else {
                break;
            };
            if dx.amax() < tolerance {
                converged = true;
                break;
            }
            let ss = lin.r.norm_squared();
            let mut t = 1.0;
            let mut accepted = None;
            for _ in 0..6 {
                let mut xt = &x + &dx * t;
                if let Some(b) = &self.opts.bounds {
                    b.clamp(&mut xt);
                }
                let lt = self.linearize(poses, &xt);
                evaluations += 1;
                if lt.r.iter().all(|v| v.is_finite()) && lt.r.norm_squared() < ss {
                    accepted = Some((xt, lt));
                    break;
                }
                t *= 0.5;
            }
            let Some((xt, lt)) = accepted else {
                converged = dx.amax() < 1e3 * tolerance;
                break;
            };
            iterations += 1;
            x = xt;
            lin = lt;
        }
        Ok(GaussNewtonReport {
            x,
            lin,
            iterations,
            evaluations,
            converged,
        })
    }
}
