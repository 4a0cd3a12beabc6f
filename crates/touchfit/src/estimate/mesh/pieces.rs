//! The signed MTD of A against a part B made of several convex pieces: the smallest over
//! the pieces, with the contact of the piece that gives it. A contact pose is then a datum
//! whatever piece A touched: the fit needs no label of the feature (the dissertation's
//! convex-mesh estimator, 4.3.2, extended to compound parts).

use super::contact::{contact_of, MeshContact, MeshDistance};
use crate::geometry::{ConvexMesh, Mtd, MtdFast};
use crate::math::Pose;

/// A held mesh A against the convex pieces of B, each pair's fast MTD prepared once.
#[derive(Debug)]
pub struct PiecesDistance<'a> {
    mesh_a: &'a ConvexMesh,
    pieces: Vec<(&'a ConvexMesh, MtdFast)>,
}

impl<'a> PiecesDistance<'a> {
    /// A against `pieces` (B's convex pieces in B's frame).
    #[must_use]
    pub fn new(mesh_a: &'a ConvexMesh, pieces: &'a [ConvexMesh]) -> PiecesDistance<'a> {
        PiecesDistance {
            mesh_a,
            pieces: pieces
                .iter()
                .map(|p| (p, MtdFast::new(mesh_a, p)))
                .collect(),
        }
    }

    /// The piece nearest A (the smallest signed MTD) and that MTD; `None` when no piece's
    /// MTD could be computed.
    #[must_use]
    pub fn nearest(&self, x_wa: &Pose, x_wb: &Pose) -> Option<(usize, f64)> {
        self.nearest_mtd(x_wa, x_wb).map(|(k, m)| (k, m.distance))
    }

    /// The pieces whose signed MTD to A is below `limit` (m), in order.
    #[must_use]
    pub fn pieces_within(&self, x_wa: &Pose, x_wb: &Pose, limit: f64) -> Vec<usize> {
        self.pieces
            .iter()
            .enumerate()
            .filter(|(_, (_, fast))| {
                fast.mtd(x_wa, x_wb)
                    .is_ok_and(|m| m.mtd.distance.is_finite() && m.mtd.distance < limit)
            })
            .map(|(k, _)| k)
            .collect()
    }

    fn nearest_mtd(&self, x_wa: &Pose, x_wb: &Pose) -> Option<(usize, Mtd)> {
        self.pieces
            .iter()
            .enumerate()
            .filter_map(|(k, (_, fast))| {
                let m = fast.mtd(x_wa, x_wb).ok()?.mtd;
                m.distance.is_finite().then_some((k, m))
            })
            .min_by(|a, b| a.1.distance.total_cmp(&b.1.distance))
    }
}

impl MeshDistance for PiecesDistance<'_> {
    fn distance(&self, x_wa: &Pose, x_wb: &Pose) -> f64 {
        self.nearest(x_wa, x_wb).map_or(f64::NAN, |(_, d)| d)
    }

    fn contact(&self, x_wa: &Pose, x_wb: &Pose) -> Option<MeshContact> {
        let (k, m) = self.nearest_mtd(x_wa, x_wb)?;
        contact_of(&m, self.mesh_a, x_wa, self.pieces[k].0, x_wb)
    }

    fn has_contacts(&self) -> bool {
        true
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::estimate::mesh::{fit_mesh, MeshFitOptions, PoseDof};
    use crate::estimate::EstimateError;
    use crate::geometry::{board_pieces, cylinder_prism, BoardSpec};
    use crate::math::pose_from_translation_axis_angle as pose;
    use nalgebra::Vector3;

    fn board() -> Vec<ConvexMesh> {
        board_pieces(
            &BoardSpec {
                width: 0.2,
                depth: 0.15,
                thickness: 0.04,
                hole_radius: 0.0081,
                hole_depth: 0.025,
                chamfer: 0.002,
                sectors: 16,
            },
            "board",
        )
        .unwrap()
    }

    /// B tilted and turned, off its nominal place.
    fn x_wb_true() -> Pose {
        pose(
            &Vector3::new(0.45, -0.05, -0.2),
            &Vector3::new(0.04, -0.06, 0.3),
        )
    }

    /// The peg (radius 8 mm, 6 cm, its end face at A's origin, axis along A's z) placed
    /// at B-frame point `at` along B-frame direction `axis_b`, then moved onto B along the
    /// MTD until it touches: a contact pose of the plate, A's grasp `x_ea`.
    fn touch(
        d: &PiecesDistance<'_>,
        x_wb: &Pose,
        x_ea: &Pose,
        at: Vector3<f64>,
        tilt: Vector3<f64>,
    ) -> Pose {
        let mut x_wa = x_wb * pose(&at, &tilt);
        for _ in 0..6 {
            if d.distance(&x_wa, x_wb).abs() < 1e-12 {
                break;
            }
            let c = d.contact(&x_wa, x_wb).expect("a contact");
            x_wa = nalgebra::Translation3::from(c.normal * c.distance) * x_wa;
        }
        assert!(d.distance(&x_wa, x_wb).abs() < 1e-9);
        x_wa * x_ea.inverse()
    }

    fn peg() -> ConvexMesh {
        // The prism runs from z = 0 to the length; the end face at A's origin points -z.
        cylinder_prism("peg", 0.008, 0.06).unwrap()
    }

    #[test]
    fn contacts_on_different_pieces_fit_all_six_dofs_without_labels() {
        let (a, pieces) = (peg(), board());
        let d = PiecesDistance::new(&a, &pieces);
        let x_wb = x_wb_true();
        let x_ea = pose(&Vector3::new(0.0, 0.0, 0.1), &Vector3::zeros());
        let up = Vector3::zeros();
        // Three touches on the top face (pieces around the hole), two on the +x side, one on
        // the -y side (the peg lying against them, tilted), one on the hole's floor (the
        // floor piece: the peg lowered down the hole's axis, 0.1 mm from its wall) and one
        // on its chamfer.
        let side_x = Vector3::new(0.0, std::f64::consts::FRAC_PI_2, 0.0);
        let side_y = Vector3::new(std::f64::consts::FRAC_PI_2, 0.0, 0.0);
        let poses: Vec<Pose> = [
            (Vector3::new(0.06, 0.04, 0.01), up),
            (Vector3::new(-0.07, 0.03, 0.01), up),
            (Vector3::new(0.02, -0.05, 0.01), up),
            (Vector3::new(0.11, 0.03, -0.02), side_x),
            (Vector3::new(0.11, -0.04, -0.02), side_x),
            (Vector3::new(0.03, -0.085, -0.02), side_y),
            (Vector3::new(0.0, 0.0, -0.02497), up),
            (Vector3::new(0.003, 0.002, 0.004), up),
        ]
        .iter()
        .map(|(at, tilt)| touch(&d, &x_wb, &x_ea, *at, *tilt))
        .collect();
        // The floor and the chamfer are touched by pieces of their own.
        let on = |k: usize| d.nearest(&(poses[k] * x_ea), &x_wb).unwrap().0;
        assert_eq!(on(6), 0, "the hole's floor is the floor piece");
        assert_ne!(on(0), 0);
        let x_wb0 = pose(
            &Vector3::new(0.003, -0.002, 0.002),
            &Vector3::new(0.01, -0.01, 0.03),
        ) * x_wb;
        // B's six DOFs.
        let free = &PoseDof::ALL[..6];
        let fit = fit_mesh(&poses, &x_ea, &x_wb0, free, d, &MeshFitOptions::default()).unwrap();
        let e = fit.x_wb.inverse() * x_wb;
        assert!(e.translation.vector.norm() < 1e-7, "{:?}", e.translation);
        assert!(e.rotation.angle() < 1e-7, "{}", e.rotation.angle());
    }

    #[test]
    fn top_face_touches_alone_name_the_dofs_they_leave_undetermined() {
        let (a, pieces) = (peg(), board());
        let d = PiecesDistance::new(&a, &pieces);
        // B level on the table (turned about the table normal only), so that B's own axes
        // and the world's share the normal and each undetermined DOF is one parameter.
        let x_wb = pose(
            &Vector3::new(0.45, -0.05, -0.2),
            &Vector3::new(0.0, 0.0, 0.3),
        );
        let x_ea = pose(&Vector3::new(0.0, 0.0, 0.1), &Vector3::zeros());
        let poses: Vec<Pose> = [
            Vector3::new(0.06, 0.04, 0.01),
            Vector3::new(-0.07, 0.03, 0.01),
            Vector3::new(0.02, -0.05, 0.01),
            Vector3::new(-0.03, -0.04, 0.01),
        ]
        .iter()
        .flat_map(|at| [*at, Vector3::new(-at.y, at.x, at.z)])
        .map(|at| touch(&d, &x_wb, &x_ea, at, Vector3::zeros()))
        .collect();
        // B's six DOFs.
        let free = &PoseDof::ALL[..6];
        let x_wb0 = pose(&Vector3::new(0.0, 0.0, 0.002), &Vector3::zeros()) * x_wb;
        match fit_mesh(&poses, &x_ea, &x_wb0, free, d, &MeshFitOptions::default()) {
            Err(EstimateError::Undetermined { dof, .. }) => {
                for name in ["b.tx", "b.ty", "b.rz"] {
                    assert!(dof.contains(name), "{dof}");
                }
                for name in ["b.tz", "b.rx", "b.ry"] {
                    assert!(!dof.contains(name), "{dof}");
                }
            }
            other => panic!("expected undetermined DOFs, got {other:?}"),
        }
        // Tilted, the same touches leave three directions undetermined, each a combination
        // of the world-parallel parameters.
        let x_wb = x_wb_true();
        let poses: Vec<Pose> = poses
            .iter()
            .map(|x| {
                x_wb * pose(
                    &Vector3::new(0.45, -0.05, -0.2),
                    &Vector3::new(0.0, 0.0, 0.3),
                )
                .inverse()
                    * x
            })
            .collect();
        let d = PiecesDistance::new(&a, &pieces);
        match fit_mesh(&poses, &x_ea, &x_wb, free, d, &MeshFitOptions::default()) {
            Err(EstimateError::Undetermined { dof, .. }) => {
                assert!(dof.contains("more directions"), "{dof}")
            }
            other => panic!("expected undetermined DOFs, got {other:?}"),
        }
    }
}
