//! Tests of the plant module.

use super::*;

#[test]
fn encoder_steps_follow_the_transmission() {
    let s = PlantRanges::realistic().sensing;
    let p = PlantSensing::new(
        s.encoder_counts_per_motor_rev,
        s.j2mp,
        s.latency_ticks,
        s.velocity_low_pass_rad_s,
    );
    // 2 pi / 4096 over 42, 2 * 28.25, 2 * 16.8155, 18, 2 * 9.7, 2 * 9.7, 14.93: the figures
    // quoted in realistic.toml.
    let c = std::f64::consts::TAU / 4096.0;
    let want = [
        c / 42.0,
        c / 56.5,
        c / 33.631,
        c / 18.0,
        c / 19.4,
        c / 19.4,
        c / 14.93,
    ];
    for i in 0..DOF {
        assert!(
            (p.encoder_step_rad[i] - want[i]).abs() < 1e-12,
            "joint {}: {} against {}",
            i + 1,
            p.encoder_step_rad[i],
            want[i]
        );
    }
    let quoted = [3.7e-5, 2.7e-5, 4.6e-5, 8.5e-5, 7.9e-5, 7.9e-5, 1.0e-4];
    for i in 0..DOF {
        assert!((p.encoder_step_rad[i] / quoted[i] - 1.0).abs() < 0.03);
    }
}

#[test]
fn names_and_arguments() {
    assert_eq!(PlantProfile::default(), PlantProfile::Ideal);
    assert_eq!(PlantProfile::from_arg("ideal").unwrap().name(), "ideal");
    assert_eq!(
        PlantProfile::from_arg("realistic").unwrap().name(),
        "realistic"
    );
    assert!(PlantProfile::Ideal.draw(3).is_none());
    match PlantProfile::from_arg("/nonexistent/plant.toml") {
        Err(PlantError::Io { path, .. }) => assert!(path.contains("plant.toml")),
        other => panic!("expected an I/O error, got {other:?}"),
    }
}

#[test]
fn physical_arm_and_grasp_carry_the_draw() {
    let wam = ArmModel::wam();
    let d = PlantRanges::realistic().draw(11);
    let m = d.physical_arm(&wam);
    assert!((m.dh[2].d - wam.dh[2].d - d.dh_d_delta_m[2]).abs() < 1e-15);
    assert!((m.links[0].mass / wam.links[0].mass - d.link_mass_scale[0]).abs() < 1e-12);
    let x = Pose::translation(0.0, 0.0, 0.1);
    let xt = d.physical_x_ea(&x);
    let dt = (xt.translation.vector - x.translation.vector).abs();
    assert!(dt.iter().all(|v| *v <= 1e-3 + 1e-12));
    assert!(xt.rotation.angle() <= 0.5f64.to_radians() * 3f64.sqrt() + 1e-12);
    assert!(xt.rotation.angle() > 0.0);
}
