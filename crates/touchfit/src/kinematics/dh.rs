//! The one DH loop: a link's transform from its DH row (Eq. 14) and the chain of them
//! composed from the shoulder out (Eqs. 75-81). Forward kinematics, the per-link frames, the
//! Jacobian and the dynamics' recursive Newton-Euler all compose the chain here, so they
//! agree to the last bit (the simulator is chaotic: a reordered product would change runs).

use crate::math::{Joints, Pose, DOF};
use crate::model::DhRow;
use nalgebra::{Isometry3, Matrix3, Translation3, UnitQuaternion, Vector3};

/// A rigid frame as a rotation matrix and an origin; the representation FK composes in
/// (cheaper than quaternions for the products and the columns the Jacobian needs).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Frame {
    /// Rotation: the frame's axes as columns, in world coordinates.
    pub r: Matrix3<f64>,
    /// Origin in world coordinates (m).
    pub p: Vector3<f64>,
}

impl Frame {
    /// The world frame itself.
    pub const IDENTITY: Frame = Frame {
        r: Matrix3::new(1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0),
        p: Vector3::new(0.0, 0.0, 0.0),
    };

    /// Composition `self * other`.
    #[inline]
    #[must_use]
    pub fn compose(&self, other: &Frame) -> Frame {
        Frame {
            r: self.r * other.r,
            p: self.r * other.p + self.p,
        }
    }

    /// As a pose. The rotation matrix is orthonormal to rounding, so the quaternion
    /// conversion is exact to rounding.
    #[must_use]
    pub fn to_pose(&self) -> Pose {
        let rot = nalgebra::Rotation3::from_matrix_unchecked(self.r);
        Isometry3::from_parts(
            Translation3::from(self.p),
            UnitQuaternion::from_rotation_matrix(&rot),
        )
    }

    /// From a pose.
    #[must_use]
    pub fn from_pose(x: &Pose) -> Frame {
        Frame {
            r: *x.rotation.to_rotation_matrix().matrix(),
            p: x.translation.vector,
        }
    }
}

/// The transform of one DH row for joint angle `theta` (Eq. 14):
/// `Rot_z(theta) Trans_z(d) Trans_x(a) Rot_x(alpha)`.
#[inline]
#[must_use]
pub fn dh_transform(a: f64, alpha: f64, d: f64, theta: f64) -> Frame {
    dh_frame(a, d, alpha.sin_cos(), theta.sin_cos())
}

/// Eq. 14 from the twist's and the joint angle's `(sin, cos)`: the one place its matrix is
/// written, for [`dh_transform`] and [`DhChain`] alike.
#[inline]
fn dh_frame(a: f64, d: f64, (sa, ca): (f64, f64), (st, ct): (f64, f64)) -> Frame {
    Frame {
        r: Matrix3::new(ct, -st * ca, st * sa, st, ct * ca, -ct * sa, 0.0, sa, ca),
        p: Vector3::new(a * ct, a * st, d),
    }
}

/// Composes the DH chain `x_w1 = T_1`, `x_wi = x_w(i-1) T_i` (Eq. 14 for each `T_i`), calling
/// `visit(i, &x_w(i+1))` after each link (0-based `i`), and returns the last frame (the tool
/// plate, `x_we`).
///
/// The product is always taken in this order, left to right, with `q_i + theta_offset_i` as
/// the angle: every caller gets bitwise the same frames.
#[inline]
pub fn compose_dh_chain(
    dh: &[DhRow; DOF],
    q: &Joints,
    mut visit: impl FnMut(usize, &Frame),
) -> Frame {
    let mut acc = Frame::IDENTITY;
    for i in 0..DOF {
        let row = &dh[i];
        acc = acc.compose(&dh_transform(
            row.a,
            row.alpha,
            row.d,
            q[i] + row.theta_offset,
        ));
        visit(i, &acc);
    }
    acc
}

/// Frames 1..7 of the links of the DH table `dh` in the world frame, `x_w1 .. x_w7`.
#[must_use]
pub fn dh_chain_frames(dh: &[DhRow; DOF], q: &Joints) -> [Frame; DOF] {
    let mut out = [Frame::IDENTITY; DOF];
    compose_dh_chain(dh, q, |i, x_wi| out[i] = *x_wi);
    out
}

/// A DH table ready for many evaluations: each row's twist sine and cosine computed once.
/// [`DhChain::frame`] is bitwise [`compose_dh_chain`]'s tool plate (the same products in the
/// same order, the twist's sine and cosine being the same numbers); [`DhChain::frame_sin_cos`]
/// takes the joint angles' sines and cosines from the caller, for one who steps them along a
/// segment instead of evaluating them afresh.
#[derive(Debug, Clone, Copy)]
pub struct DhChain {
    rows: [ChainRow; DOF],
}

#[derive(Debug, Clone, Copy)]
struct ChainRow {
    a: f64,
    d: f64,
    theta_offset: f64,
    sa: f64,
    ca: f64,
}

impl DhChain {
    /// The chain of `dh`.
    #[must_use]
    pub fn new(dh: &[DhRow; DOF]) -> DhChain {
        DhChain {
            rows: std::array::from_fn(|i| {
                let (sa, ca) = dh[i].alpha.sin_cos();
                ChainRow {
                    a: dh[i].a,
                    d: dh[i].d,
                    theta_offset: dh[i].theta_offset,
                    sa,
                    ca,
                }
            }),
        }
    }

    /// Each joint's DH angle `q_i + theta_offset_i`.
    #[must_use]
    pub fn angles(&self, q: &Joints) -> [f64; DOF] {
        std::array::from_fn(|i| q[i] + self.rows[i].theta_offset)
    }

    /// The tool-plate frame at `q`, bitwise equal to [`compose_dh_chain`]'s.
    #[must_use]
    pub fn frame(&self, q: &Joints) -> Frame {
        let th = self.angles(q);
        self.frame_sin_cos(&std::array::from_fn(|i| th[i].sin_cos()))
    }

    /// The tool-plate frame from each DH angle's `(sin, cos)`.
    #[must_use]
    pub fn frame_sin_cos(&self, sc: &[(f64, f64); DOF]) -> Frame {
        let mut acc = Frame::IDENTITY;
        for (row, &theta) in self.rows.iter().zip(sc) {
            acc = acc.compose(&dh_frame(row.a, row.d, (row.sa, row.ca), theta));
        }
        acc
    }
}

/// The tool-plate frames of fixed joint samples under DH tables that differ from a nominal
/// one in at most one row, as a calibration's sensitivities ask (each parameter moved by
/// itself). Each sample's link transforms and their running products on the nominal table
/// are kept: a table with row `j` changed recomputes `T_j` and the products from it on, an
/// unchanged table none. Every frame is bitwise [`compose_dh_chain`]'s (the same products in
/// the same order, the unchanged rows' transforms the same numbers); a table that differs in
/// more than one row is composed afresh.
#[derive(Debug, Clone)]
pub struct SampledChains {
    dh: [DhRow; DOF],
    samples: Vec<SampledChain>,
}

#[derive(Debug, Clone)]
struct SampledChain {
    q: Joints,
    /// `T_1 .. T_7` on the nominal table.
    links: [Frame; DOF],
    /// `x_w1 .. x_w7`: the running products.
    frames: [Frame; DOF],
}

impl SampledChains {
    /// The samples `q` on the nominal table `dh`.
    #[must_use]
    pub fn new<'a>(dh: &[DhRow; DOF], q: impl IntoIterator<Item = &'a Joints>) -> SampledChains {
        let samples = q
            .into_iter()
            .map(|q| {
                let links: [Frame; DOF] = std::array::from_fn(|i| link_transform(&dh[i], q[i]));
                let mut frames = [Frame::IDENTITY; DOF];
                let mut acc = Frame::IDENTITY;
                for i in 0..DOF {
                    acc = acc.compose(&links[i]);
                    frames[i] = acc;
                }
                SampledChain {
                    q: *q,
                    links,
                    frames,
                }
            })
            .collect();
        SampledChains { dh: *dh, samples }
    }

    /// How many samples there are.
    #[must_use]
    pub fn len(&self) -> usize {
        self.samples.len()
    }

    /// Whether there are none.
    #[must_use]
    pub fn is_empty(&self) -> bool {
        self.samples.is_empty()
    }

    /// Each sample's tool-plate frame on the table `dh`, in the samples' order.
    #[must_use]
    pub fn tool_frames(&self, dh: &[DhRow; DOF]) -> Vec<Frame> {
        let same = |a: &DhRow, b: &DhRow| {
            a.a.to_bits() == b.a.to_bits()
                && a.alpha.to_bits() == b.alpha.to_bits()
                && a.d.to_bits() == b.d.to_bits()
                && a.theta_offset.to_bits() == b.theta_offset.to_bits()
        };
        let mut changed = (0..DOF).filter(|&i| !same(&dh[i], &self.dh[i]));
        let (first, second) = (changed.next(), changed.next());
        self.samples
            .iter()
            .map(|s| match (first, second) {
                (None, _) => s.frames[DOF - 1],
                (Some(j), None) => {
                    let mut acc = if j == 0 {
                        Frame::IDENTITY
                    } else {
                        s.frames[j - 1]
                    };
                    acc = acc.compose(&link_transform(&dh[j], s.q[j]));
                    for link in &s.links[j + 1..] {
                        acc = acc.compose(link);
                    }
                    acc
                }
                (Some(_), Some(_)) => compose_dh_chain(dh, &s.q, |_, _| {}),
            })
            .collect()
    }
}

/// `T_i` of the row at joint angle `q_i`, as [`compose_dh_chain`] computes it.
#[inline]
fn link_transform(row: &DhRow, q: f64) -> Frame {
    dh_transform(row.a, row.alpha, row.d, q + row.theta_offset)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::ArmModel;

    #[test]
    fn the_chain_is_bitwise_the_composed_dh_chain() {
        let mut m = ArmModel::wam();
        m.dh[2].theta_offset = 0.3;
        let chain = DhChain::new(&m.dh);
        for k in 0..200 {
            let q = Joints::from_fn(|i, _| ((k * 7 + i * 13) as f64 * 0.731).sin() * 2.5);
            let a = chain.frame(&q);
            let b = compose_dh_chain(&m.dh, &q, |_, _| {});
            assert_eq!(a, b, "configuration {k}");
        }
    }

    #[test]
    fn dh_matches_printed_matrices() {
        // Eq. 77 (2T3) and Eq. 78 (3T4) at an arbitrary angle.
        let m = ArmModel::wam();
        let t = 0.7f64;
        let (s, c) = t.sin_cos();
        let k = 0.045;
        let f = dh_transform(m.dh[2].a, m.dh[2].alpha, m.dh[2].d, t);
        let expect = Matrix3::new(c, 0.0, -s, s, 0.0, c, 0.0, -1.0, 0.0);
        assert!((f.r - expect).norm() < 1e-15);
        assert!((f.p - Vector3::new(k * c, k * s, 0.55)).norm() < 1e-15);
        let f = dh_transform(m.dh[3].a, m.dh[3].alpha, m.dh[3].d, t);
        let expect = Matrix3::new(c, 0.0, s, s, 0.0, -c, 0.0, 1.0, 0.0);
        assert!((f.r - expect).norm() < 1e-15);
        assert!((f.p - Vector3::new(-k * c, -k * s, 0.0)).norm() < 1e-15);
    }

    #[test]
    fn the_chain_visits_every_frame_and_ends_in_the_last() {
        let m = ArmModel::wam();
        let q = Joints::from([0.2, 0.5, -0.3, 1.5, 0.4, 0.8, -0.2]);
        let all = dh_chain_frames(&m.dh, &q);
        let mut seen = 0;
        let last = compose_dh_chain(&m.dh, &q, |i, x_wi| {
            assert_eq!(*x_wi, all[i]);
            seen += 1;
        });
        assert_eq!(seen, DOF);
        assert_eq!(last, all[DOF - 1]);
    }

    #[test]
    fn sampled_chains_are_bitwise_the_composed_chain_under_each_one_row_change() {
        let nominal = ArmModel::wam();
        let samples: Vec<Joints> = (0..50)
            .map(|k| Joints::from_fn(|i, _| ((k * 11 + i * 5) as f64 * 0.613).sin() * 2.6))
            .collect();
        let chains = SampledChains::new(&nominal.dh, &samples);
        assert_eq!(chains.len(), samples.len());
        let check = |dh: &[DhRow; DOF], what: &str| {
            let got = chains.tool_frames(dh);
            for (k, q) in samples.iter().enumerate() {
                let want = compose_dh_chain(dh, q, |_, _| {});
                assert_eq!(got[k], want, "{what}, sample {k}");
            }
        };
        check(&nominal.dh, "the nominal table");
        for j in 0..DOF {
            for field in 0..4 {
                let mut dh = nominal.dh;
                let r = &mut dh[j];
                match field {
                    0 => r.a += 1e-3,
                    1 => r.alpha += 1e-3,
                    2 => r.d += 1e-3,
                    _ => r.theta_offset += 1e-3,
                }
                check(&dh, &format!("row {j} field {field} moved"));
            }
        }
        let mut two = nominal.dh;
        two[1].a += 1e-3;
        two[5].d -= 2e-3;
        check(&two, "two rows moved");
        // A changed table gives other frames (the check above is not comparing a cache
        // with itself).
        let mut moved = nominal.dh;
        moved[3].alpha += 1e-3;
        assert_ne!(
            chains.tool_frames(&moved)[7],
            chains.tool_frames(&nominal.dh)[7]
        );
    }
}
