use super::*;
use crate::scene::PartShape;
use parry::shape::SharedShape;
use rapier3d_f64::glamx::DQuat;
use std::f64::consts::TAU;
use touchfit::geometry::CradleSpec;

type Manifold = ContactManifold<(), ()>;

fn spec(slabs: usize) -> CradleSpec {
    CradleSpec {
        width: 0.13,
        height: 0.25,
        length: 0.26,
        slot_radius: 0.042275,
        back_wall: 0.02,
        slabs,
    }
}

/// The cradle's collider shape (pieces and surface) and its pieces alone.
fn cradle(slabs: usize) -> (SharedShape, SharedShape) {
    let shape = PartShape::cradle(&spec(slabs), "cradle").unwrap();
    let PartShape::Groove {
        groove,
        around,
        across,
        ..
    } = &shape
    else {
        panic!("a cradle has a groove")
    };
    let list = crate::collider::pieces(&shape, "cradle", false).unwrap();
    let convex = |pieces: &Vec<(touchfit::math::Pose, PartShape)>| {
        crate::collider::pieces(
            &PartShape::Compound {
                pieces: pieces.clone(),
            },
            "cradle",
            false,
        )
        .unwrap()
    };
    (
        groove_shape(list.clone(), groove.clone(), convex(around), convex(across)),
        SharedShape::compound(list),
    )
}

const RA: f64 = 0.041275;
const HH: f64 = 0.15;

/// A deterministic generator in [0, 1).
fn lcg(seed: u64) -> impl FnMut() -> f64 {
    let mut s = seed;
    move || {
        s = s
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (s >> 11) as f64 / (1u64 << 53) as f64
    }
}

fn manifolds(
    d: &dyn PersistentQueryDispatcher<(), ()>,
    pos12: &GPose,
    g1: &dyn Shape,
    g2: &dyn Shape,
) -> Vec<Manifold> {
    let mut m = Vec::new();
    let mut ws = None;
    d.contact_manifolds(pos12, g1, g2, 0.00025, &mut m, &mut ws)
        .unwrap();
    m
}

fn deepest(ms: &[Manifold]) -> Option<f64> {
    ms.iter()
        .flat_map(|m| m.points.iter())
        .map(|p| p.dist)
        .min_by(f64::total_cmp)
}

#[test]
fn outside_the_groove_a_cylinder_meets_the_pieces() {
    let (grooved, compound) = cradle(18);
    let cyl = Cylinder::new(HH, RA);
    let mut r = lcg(3);
    let mut touching = 0;
    for _ in 0..3000 {
        // Beside the side face, on the top face, or against the front: the axis along the
        // groove or across it.
        let axis = DQuat::from_rotation_x(std::f64::consts::FRAC_PI_2 * (r() - 0.5) * 0.6)
            * DQuat::from_rotation_y(std::f64::consts::PI * (r() - 0.5));
        let turn = DQuat::from_rotation_x(std::f64::consts::FRAC_PI_2) * axis;
        let place = match (r() * 3.0) as usize {
            0 => DVec3::new(
                -0.065 - RA + 0.0004 * (r() - 0.5),
                -0.1 * r(),
                0.2 * (r() - 0.5),
            ),
            1 => DVec3::new(
                0.12 * (r() - 0.5),
                RA + 0.0004 * (r() - 0.5),
                0.2 * (r() - 0.5),
            ),
            // The end disk on the front face below the groove, clear of its edge (the band
            // of the groove's wall at the front edge is the surface's alone: see
            // GROOVE_BAND).
            _ => DVec3::new(
                0.12 * (r() - 0.5),
                -0.09 - 0.11 * r(),
                -0.13 - HH + 0.0004 * (r() - 0.5),
            ),
        };
        let x_gc = GPose::from_parts(place, turn);
        // Touching or near, as a step leaves a part (not deep in B).
        let real = manifolds(&DefaultQueryDispatcher, &x_gc, &*compound, &cyl);
        if deepest(&real).is_some_and(|d| d < -0.0005) {
            continue;
        }
        let ours = manifolds(&GrooveDispatcher, &x_gc, &*grooved, &cyl);
        let parrys = manifolds(&DefaultQueryDispatcher, &x_gc, &*compound, &cyl);
        let same = |a: Option<f64>, b: Option<f64>| match (a, b) {
            (Some(a), Some(b)) => (a - b).abs() < 1e-9,
            (a, b) => a == b,
        };
        assert!(
            same(deepest(&ours), deepest(&parrys)),
            "at {x_gc:?}: {:?} {:?}",
            deepest(&ours),
            deepest(&parrys)
        );
        let flipped = manifolds(&GrooveDispatcher, &x_gc.inverse(), &cyl, &*grooved);
        let parrys_flipped = manifolds(&DefaultQueryDispatcher, &x_gc.inverse(), &cyl, &*compound);
        assert!(
            same(deepest(&flipped), deepest(&parrys_flipped)),
            "flipped, at {x_gc:?}"
        );
        touching += usize::from(deepest(&parrys).is_some());
    }
    assert!(touching > 200, "{touching} poses touch");
}

/// How far the cylinder at `x` reaches from the groove's axis within its length.
fn reach(x: &GPose) -> f64 {
    let curves = end_curves(-0.13, 0.11, RA, HH, x).unwrap();
    curves
        .iter()
        .flatten()
        .filter_map(StretchEnd::farthest)
        .map(|p| p.x.hypot(p.y))
        .fold(f64::NEG_INFINITY, f64::max)
}

/// A pose of the cylinder in the groove: its axis within `tilt` (rad) of the groove's, its
/// stretch in the groove, moved off the axis towards a random angle from the floor up to
/// `max_phi_deg` until its deepest point is a gap in `gaps` (m) from the wall (negative: in
/// the wall).
fn in_groove(
    r: &mut impl FnMut() -> f64,
    tilt: f64,
    max_phi_deg: f64,
    gaps: [f64; 2],
) -> Option<GPose> {
    let axis = DQuat::from_rotation_y(tilt * (2.0 * r() - 1.0))
        * DQuat::from_rotation_x(tilt * (2.0 * r() - 1.0));
    // parry's cylinder axis (y) onto the groove's (z), then tilted.
    let turn = axis * DQuat::from_rotation_x(std::f64::consts::FRAC_PI_2);
    let phi = max_phi_deg.to_radians() * (2.0 * r() - 1.0);
    let out = DVec3::new(phi.sin(), -phi.cos(), 0.0);
    // Its far end short of the back wall (z = 0.11), its near end out of the front.
    let centre = DVec3::new(0.0, 0.0, -0.08 + 0.035 * r());
    let target = 0.042275 - gaps[0] - (gaps[1] - gaps[0]) * r();
    let at = |e: f64| GPose::from_parts(centre + out * e, turn);
    // The reach is convex in the offset and grows past the target by 1 cm: bisect.
    let (mut lo, mut hi) = (0.0, 0.01);
    if reach(&at(lo)) >= target {
        return None;
    }
    for _ in 0..60 {
        let mid = (lo + hi) / 2.0;
        if reach(&at(mid)) < target {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    Some(at(lo))
}

/// The deepest a cylinder at `x` reaches into the groove's wall, by brute force: the largest
/// distance from the axis over points of its surface within the groove's length (0.05 mm
/// along the axis, 0.5 deg about it), less the radius, and the angle from the floor there.
fn brute_depth(x: &GPose) -> (f64, f64) {
    let mut best = (f64::NEG_INFINITY, 0.0);
    for i in 0..=6000 {
        let y = -HH + 2.0 * HH * f64::from(i) / 6000.0;
        for k in 0..720 {
            let t = TAU * f64::from(k) / 720.0;
            let p = *x * DVec3::new(RA * t.cos(), y, RA * t.sin());
            if (-0.13..=0.11).contains(&p.z) && p.x.hypot(p.y) > best.0 {
                best = (p.x.hypot(p.y), p.x.atan2(-p.y));
            }
        }
    }
    (best.0 - 0.042275, best.1)
}

#[test]
fn in_the_groove_the_surface_is_exact() {
    // Against two truths: the brute force's deepest point, and parry's contact with a cradle
    // of 256 slabs a side (circumscribing the groove to 0.2 um, r (1 / cos(pi / 1024) - 1);
    // its polygonal-feature contact with a facet misses the deepest point by up to 0.01 mm
    // where several facets share the load).
    let (grooved, _) = cradle(18);
    let (_, fine) = cradle(256);
    let cyl = Cylinder::new(HH, RA);
    let mut r = lcg(11);
    let mut checked = 0;
    for _ in 0..60 {
        let Some(x_gc) = in_groove(&mut r, 0.3f64.to_radians(), 75.0, [-2e-4, 0.0]) else {
            continue;
        };
        let ours = manifolds(&GrooveDispatcher, &x_gc, &*grooved, &cyl);
        // (Its deepest point may be above the lip angle: the lip slab's.)
        let Some(surface) = deepest(&ours[ours.len() - 2..]) else {
            continue;
        };
        let (brute, angle) = brute_depth(&x_gc);
        if angle.abs() > 80f64.to_radians() {
            continue;
        }
        assert!(
            (surface + brute).abs() < 1e-6,
            "depth {} against the brute force's {brute} at {x_gc:?}",
            -surface
        );
        let truth = deepest(&manifolds(&DefaultQueryDispatcher, &x_gc, &*fine, &cyl)).unwrap();
        assert!(
            (surface - truth).abs() < 1e-5,
            "{surface} against {truth} at {x_gc:?}"
        );
        checked += 1;
    }
    assert!(checked > 40, "{checked} poses checked");
}

#[test]
fn a_cylinder_lying_in_the_groove_meets_the_surface_alone() {
    // What the surface is for: two contact points where the slabs gave a manifold per slab
    // within the prediction distance.
    let (grooved, compound) = cradle(18);
    let cyl = Cylinder::new(HH, RA);
    let mut r = lcg(5);
    for _ in 0..50 {
        let Some(x_gc) = in_groove(&mut r, 0.1f64.to_radians(), 45.0, [-2e-4, 2e-4]) else {
            continue;
        };
        let ours = manifolds(&GrooveDispatcher, &x_gc, &*grooved, &cyl);
        let points = |ms: &[Manifold]| ms.iter().map(|m| m.points.len()).sum::<usize>();
        let n = ours.len();
        // No piece is touched (a lip may be within the prediction distance).
        assert!(
            ours[..n - 2]
                .iter()
                .flat_map(|m| &m.points)
                .all(|p| p.dist > 0.0),
            "{x_gc:?}"
        );
        assert!((1..=2).contains(&points(&ours[n - 2..])), "{x_gc:?}");
        let slabs = manifolds(&DefaultQueryDispatcher, &x_gc, &*compound, &cyl);
        assert!(points(&slabs) >= points(&ours), "{x_gc:?}");
    }
    // On the floor, parallel: both ends, the slabs' many.
    let x_gc = GPose::from_parts(
        DVec3::new(0.0, -(0.042275 - RA), -0.05),
        DQuat::from_rotation_x(std::f64::consts::FRAC_PI_2),
    );
    let ours = manifolds(&GrooveDispatcher, &x_gc, &*grooved, &cyl);
    let slabs = manifolds(&DefaultQueryDispatcher, &x_gc, &*compound, &cyl);
    let count = |ms: &[Manifold]| ms.iter().map(|m| m.points.len()).sum::<usize>();
    assert_eq!(count(&ours), 2);
    assert!(count(&slabs) >= 10, "{} slab points", count(&slabs));
}

#[test]
fn the_farthest_point_of_an_end_curve_is_the_brute_forces() {
    let mut r = lcg(17);
    for _ in 0..200 {
        let v = |r: &mut dyn FnMut() -> f64| DVec3::new(r() - 0.5, r() - 0.5, r() - 0.5);
        let c = Curve {
            centre: v(&mut r) * 0.01,
            u: v(&mut r) * 0.08,
            v: v(&mut r) * 0.08,
        };
        let p = c.farthest_from_axis();
        let best = (0..100_000)
            .map(|k| {
                let t = TAU * f64::from(k) / 100_000.0;
                let q = c.centre + c.u * t.cos() + c.v * t.sin();
                q.x.hypot(q.y)
            })
            .fold(0.0, f64::max);
        let rho = p.x.hypot(p.y);
        assert!(
            rho >= best - 1e-12 && rho <= best + 1e-9,
            "{rho} against {best}"
        );
    }
}

#[test]
fn the_stretch_reaches_farthest_at_its_end_curves() {
    // Distance from the axis is convex: its largest value over the cylinder's stretch in
    // the groove's length is at an end curve (a rim, or the section by an end plane).
    let s = spec(18);
    let surface = match PartShape::cradle(&s, "c").unwrap() {
        PartShape::Groove { groove, .. } => groove,
        _ => unreachable!(),
    };
    let mut r = lcg(23);
    for _ in 0..100 {
        let turn = DQuat::from_rotation_y(0.5 * (2.0 * r() - 1.0))
            * DQuat::from_rotation_x(std::f64::consts::FRAC_PI_2 + 0.3 * (2.0 * r() - 1.0));
        let x = GPose::from_parts(
            DVec3::new(0.02 * (r() - 0.5), 0.02 * (r() - 0.5), 0.3 * (r() - 0.5)),
            turn,
        );
        let Some(curves) = end_curves(surface.z_min, surface.z_max, RA, HH, &x) else {
            continue;
        };
        let reach = curves
            .iter()
            .flatten()
            .filter_map(StretchEnd::farthest)
            .map(|p| p.x.hypot(p.y))
            .fold(f64::NEG_INFINITY, f64::max);
        // Points of the cylinder (its surface, sampled) within the groove's length.
        let mut best = f64::NEG_INFINITY;
        for i in 0..=600 {
            let y = -HH + 2.0 * HH * f64::from(i) / 600.0;
            for k in 0..360 {
                let t = TAU * f64::from(k) / 360.0;
                for rr in [RA, RA * 0.5] {
                    let p = x * DVec3::new(rr * t.cos(), y, rr * t.sin());
                    if (surface.z_min..=surface.z_max).contains(&p.z) {
                        best = best.max(p.x.hypot(p.y));
                    }
                }
            }
        }
        if best.is_finite() {
            assert!(reach >= best - 1e-6, "{reach} < {best} at {x:?}");
            // The samples' spacing: 0.5 mm along the axis, 1 deg about it.
            assert!(reach <= best + 1e-3, "{reach} >> {best} at {x:?}");
        }
    }
}

#[test]
fn a_cylinder_across_the_groove_meets_the_pieces() {
    // A peg (2 cm radius) end first into the groove, its axis near the vertical: no surface
    // stands in, the part is its slabs (with fewer pieces to the side faces), as parry's
    // compound of them.
    let (grooved, compound) = cradle(18);
    let peg = Cylinder::new(0.05, 0.02);
    let mut r = lcg(29);
    let mut touching = 0;
    for _ in 0..300 {
        let turn =
            DQuat::from_rotation_x(0.3 * (r() - 0.5)) * DQuat::from_rotation_z(0.3 * (r() - 0.5));
        let mut x_gc = GPose::from_parts(
            DVec3::new(0.04 * (r() - 0.5), 0.06, 0.2 * (r() - 0.5)),
            turn,
        );
        // Lower it until parry's compound finds it within 0.1 mm of the wall.
        for _ in 0..1000 {
            let d = deepest(&manifolds(&DefaultQueryDispatcher, &x_gc, &*compound, &peg));
            if d.is_some_and(|d| d < 0.0001) {
                break;
            }
            x_gc.translation.y -= 0.0001;
        }
        let ours = manifolds(&GrooveDispatcher, &x_gc, &*grooved, &peg);
        let parrys = manifolds(&DefaultQueryDispatcher, &x_gc, &*compound, &peg);
        let (a, b) = (deepest(&ours), deepest(&parrys));
        assert_eq!(a.is_some(), b.is_some(), "at {x_gc:?}");
        if let (Some(a), Some(b)) = (a, b) {
            assert!((a - b).abs() < 1e-9, "{a} against {b} at {x_gc:?}");
        }
        touching += usize::from(deepest(&parrys).is_some());
    }
    assert!(touching > 250, "{touching} of 300 touch");
}

#[test]
fn the_closed_form_box_of_a_cylinder_is_parrys() {
    let cyl = Cylinder::new(HH, RA);
    let boxed = BoxedCylinder(cyl);
    let mut r = lcg(31);
    for _ in 0..1000 {
        let turn = DQuat::from_scaled_axis(DVec3::new(r() - 0.5, r() - 0.5, r() - 0.5) * 7.0);
        let x = GPose::from_parts(DVec3::new(r() - 0.5, r() - 0.5, r() - 0.5), turn);
        let (a, b) = (boxed.compute_aabb(&x), cyl.compute_aabb(&x));
        assert!((a.mins - b.mins).abs().max_element() < 1e-15, "{a:?} {b:?}");
        assert!((a.maxs - b.maxs).abs().max_element() < 1e-15, "{a:?} {b:?}");
    }
    // And every query sees the cylinder: a contact with a slab is parry's with the cylinder.
    let (_, compound) = cradle(18);
    let x = GPose::from_parts(DVec3::new(-0.106, -0.05, 0.0), DQuat::IDENTITY);
    let with_box = manifolds(&GrooveDispatcher, &x, &*compound, &boxed);
    let plain = manifolds(&DefaultQueryDispatcher, &x, &*compound, &cyl);
    assert_eq!(deepest(&with_box), deepest(&plain));
    assert!(deepest(&plain).is_some());
}

#[test]
fn a_non_finite_pose_gets_no_surface_contact() {
    let surface = match PartShape::cradle(&spec(18), "c").unwrap() {
        PartShape::Groove { groove, .. } => groove,
        _ => unreachable!(),
    };
    let x = GPose::from_parts(
        DVec3::new(f64::NAN, 0.0, 0.0),
        DQuat::from_rotation_x(std::f64::consts::FRAC_PI_2),
    );
    assert_eq!(surface.cylinder_contacts(RA, HH, &x, 0.00025), [None, None]);
    // And the groove's description is checked.
    let mut bad = surface.clone();
    bad.lip_angle = 2.0;
    assert!(bad.fault(38).unwrap().contains("lip_angle"));
    let mut bad = surface.clone();
    bad.replaced.push(99);
    assert!(bad.fault(38).unwrap().contains("99"));
    assert!(surface.fault(38).is_none());
}
