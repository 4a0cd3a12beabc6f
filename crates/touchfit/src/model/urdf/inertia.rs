//! A URDF chain's inertial data: each link's `<inertial>` checked, the links fixed to a
//! moving body merged into it, and the result in that body's DH frame.

use super::{Chain, Rt, UrdfError};
use crate::math::DOF;
use crate::model::file::{MAX_DH_LENGTH_M, MAX_LINK_MASS_KG};
use crate::model::LinkInertia;
use nalgebra::{Matrix3, Vector3};

/// Largest inertia entry (kg m^2): the heaviest link at the longest reach.
const MAX_INERTIA_KG_M2: f64 = MAX_LINK_MASS_KG * MAX_DH_LENGTH_M * MAX_DH_LENGTH_M;

/// Inertia of a point mass `m` at offset `r` (parallel-axis term).
fn point_inertia(m: f64, r: &Vector3<f64>) -> Matrix3<f64> {
    m * (Matrix3::identity() * r.norm_squared() - r * r.transpose())
}

/// One link's inertial data in the root frame at q = 0: mass, centre of mass, and tensor
/// about the centre of mass.
type WorldInertia = (f64, Vector3<f64>, Matrix3<f64>);

/// Each moving body's inertial data (its link and the links fixed to it, merged in the root
/// frame at q = 0) in its DH frame.
pub(super) fn link_inertias(
    chain: &Chain<'_>,
    frames: &[Rt; DOF],
) -> Result<[LinkInertia; DOF], UrdfError> {
    // Per body (0 = the base), its links' inertial data.
    let mut parts: Vec<Vec<WorldInertia>> = vec![Vec::new(); DOF + 1];
    for (link, x_w, body) in &chain.links {
        let inertial = &link.inertial;
        let mass = inertial.mass.value;
        let bad = |message: String| UrdfError::BadInertial {
            link: link.name.clone(),
            message,
        };
        if !(mass.is_finite() && mass >= 0.0) {
            return Err(bad(format!("mass {mass} is not a mass")));
        }
        if mass > MAX_LINK_MASS_KG {
            return Err(bad(format!(
                "mass {mass:e} kg is above {MAX_LINK_MASS_KG} kg"
            )));
        }
        let t = &inertial.inertia;
        let i = Matrix3::new(
            t.ixx, t.ixy, t.ixz, t.ixy, t.iyy, t.iyz, t.ixz, t.iyz, t.izz,
        );
        if !i.iter().all(|v| v.is_finite()) {
            return Err(bad("inertia has a value that is not finite".into()));
        }
        if let Some(v) = i.iter().find(|v| v.abs() > MAX_INERTIA_KG_M2) {
            return Err(bad(format!(
                "inertia has {v:e} kg m^2, above {MAX_INERTIA_KG_M2} kg m^2 (the heaviest link, \
                 {MAX_LINK_MASS_KG} kg, at the longest reach, {MAX_DH_LENGTH_M} m)"
            )));
        }
        if mass == 0.0 {
            if i.abs().max() > 0.0 {
                return Err(bad("has an inertia but no mass".into()));
            }
            continue;
        }
        let (xyz, rpy) = (inertial.origin.xyz.0, inertial.origin.rpy.0);
        if !xyz.iter().chain(rpy.iter()).all(|v| v.is_finite()) {
            return Err(bad(format!(
                "<inertial><origin xyz=\"{xyz:?}\" rpy=\"{rpy:?}\"> is not finite"
            )));
        }
        if let Some(v) = xyz.iter().find(|v| v.abs() > MAX_DH_LENGTH_M) {
            return Err(bad(format!(
                "<inertial><origin xyz> has {v:e} m, beyond {MAX_DH_LENGTH_M} m"
            )));
        }
        let x_in = x_w.compose(&Rt::from_xyz_rpy(xyz, rpy));
        parts[*body].push((mass, x_in.p, x_in.r * i * x_in.r.transpose()));
    }
    let mut out = [LinkInertia {
        mass: 0.0,
        com: Vector3::zeros(),
        inertia: Matrix3::zeros(),
    }; DOF];
    for k in 0..DOF {
        let joint = &chain.moving[k];
        let body = &parts[k + 1];
        let mass: f64 = body.iter().map(|b| b.0).sum();
        if mass <= 0.0 {
            return Err(UrdfError::MissingInertial {
                link: joint.child.clone(),
                joint: joint.name.clone(),
            });
        }
        let com_w = body.iter().map(|b| b.1 * b.0).sum::<Vector3<f64>>() / mass;
        let inertia_w: Matrix3<f64> = body
            .iter()
            .map(|(m, c, i)| i + point_inertia(*m, &(c - com_w)))
            .sum();
        let f = &frames[k];
        let inertia = f.r.transpose() * inertia_w * f.r;
        let inertia = (inertia + inertia.transpose()) * 0.5;
        let eig = inertia.symmetric_eigenvalues();
        if eig.iter().any(|&e| e <= 0.0) {
            return Err(UrdfError::BadInertial {
                link: joint.child.clone(),
                message: format!(
                    "the inertia of the body moved by joint `{}` is not positive definite \
                     (eigenvalues {:?})",
                    joint.name,
                    eig.as_slice()
                ),
            });
        }
        out[k] = LinkInertia {
            mass,
            com: f.r.transpose() * (com_w - f.p),
            inertia,
        };
    }
    Ok(out)
}
