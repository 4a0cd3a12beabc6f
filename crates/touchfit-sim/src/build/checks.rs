//! The scene's numbers checked before anything is built, each error naming the setting:
//! rates and solver settings, friction, the encoder model, the injected faults, a plant
//! draw, the per-joint figures.

use super::*;

pub(super) fn setting(name: &str, value: f64, ok: bool, reason: &str) -> Result<(), SimError> {
    if ok && value.is_finite() {
        Ok(())
    } else {
        Err(SimError::BadSetting {
            name: name.into(),
            value,
            reason: reason.into(),
        })
    }
}

/// The scene-wide numbers: rates, solver settings, friction, the encoder model.
pub(super) fn check_settings(scene: &Scene) -> Result<(), SimError> {
    let m = &scene.arm;
    let ph = &scene.physics;
    let rate = m.control.control_rate_hz;
    setting(
        "arm.control.control_rate_hz",
        rate,
        rate > 0.0,
        "must be positive",
    )?;
    setting(
        "physics.substeps",
        ph.substeps as f64,
        ph.substeps >= 1,
        "must be >= 1",
    )?;
    setting(
        "physics.solver_iterations",
        ph.solver_iterations as f64,
        ph.solver_iterations >= 1,
        "must be >= 1",
    )?;
    setting(
        "physics.contact_natural_frequency",
        ph.contact_natural_frequency,
        ph.contact_natural_frequency > 0.0,
        "must be positive",
    )?;
    setting("physics.gravity", ph.gravity, true, "must be finite")?;
    setting(
        "physics.prediction_distance",
        ph.prediction_distance,
        ph.prediction_distance > 0.0,
        "must be positive",
    )?;
    setting(
        "physics.soft_ccd_prediction",
        ph.soft_ccd_prediction,
        ph.soft_ccd_prediction >= 0.0,
        "must be >= 0 (0 turns soft CCD off)",
    )?;
    setting(
        "friction",
        scene.friction,
        scene.friction >= 0.0,
        "must be >= 0",
    )?;
    check_sensor(scene)?;
    check_faults(scene)?;
    check_per_joint(scene)
}

/// The injected faults: finite times from 0, joints 1..=7, finite offsets and
/// displacements, parts that exist.
fn check_faults(scene: &Scene) -> Result<(), SimError> {
    for (k, f) in scene.faults.iter().enumerate() {
        let name = |field: &str| format!("faults[{k}].{field}");
        match *f {
            SceneFault::EncoderJump {
                time,
                joint,
                offset_rad,
            } => {
                setting(&name("time"), time, time >= 0.0, "must be >= 0")?;
                setting(
                    &name("joint"),
                    joint as f64,
                    (1..=DOF).contains(&joint),
                    "must be a joint, 1..=7",
                )?;
                setting(
                    &name("offset_rad"),
                    offset_rad,
                    offset_rad.is_finite() && offset_rad != 0.0,
                    "must be finite and not 0",
                )?;
            }
            SceneFault::PartMoves {
                time,
                part,
                displacement_w,
            } => {
                setting(&name("time"), time, time >= 0.0, "must be >= 0")?;
                setting(
                    &name("part"),
                    part as f64,
                    part < scene.parts.len(),
                    &format!("must index one of the scene's {} parts", scene.parts.len()),
                )?;
                for (i, d) in displacement_w.iter().enumerate() {
                    setting(
                        &name(&format!("displacement_w[{i}]")),
                        *d,
                        d.is_finite(),
                        "must be finite",
                    )?;
                }
            }
        }
    }
    Ok(())
}

fn check_sensor(scene: &Scene) -> Result<(), SimError> {
    let s = &scene.sensor;
    setting(
        "sensor.quantum",
        s.quantum,
        s.quantum >= 0.0,
        "must be >= 0",
    )?;
    setting(
        "sensor.position_noise",
        s.position_noise,
        s.position_noise >= 0.0,
        "must be >= 0",
    )?;
    setting(
        "sensor.velocity_noise",
        s.velocity_noise,
        s.velocity_noise >= 0.0,
        "must be >= 0",
    )
}

/// A draw's numbers (a scene may come from a file): finite, positive scales, friction
/// static >= Coulomb >= 0, an invertible transmission.
pub(super) fn check_plant(d: &PlantDraw) -> Result<(), SimError> {
    let f = &d.friction;
    for i in 0..DOF {
        let name = |what: &str| format!("plant.{what}[{i}]");
        setting(
            &name("link_mass_scale"),
            d.link_mass_scale[i],
            d.link_mass_scale[i] > 0.0,
            "must be positive",
        )?;
        setting(
            &name("link_inertia_scale"),
            d.link_inertia_scale[i],
            d.link_inertia_scale[i] > 0.0,
            "must be positive",
        )?;
        for (what, v) in [
            ("dh_a_delta_m", d.dh_a_delta_m[i]),
            ("dh_d_delta_m", d.dh_d_delta_m[i]),
            ("dh_alpha_delta_rad", d.dh_alpha_delta_rad[i]),
            ("dh_theta_offset_rad", d.dh_theta_offset_rad[i]),
        ] {
            setting(&name(what), v, true, "must be finite")?;
        }
        for c in 0..3 {
            let v = d.link_com_offset_m[i][c];
            setting(&name("link_com_offset_m"), v, true, "must be finite")?;
        }
        let (c, st, v) = (f.coulomb_nm[i], f.static_nm[i], f.viscous_nms[i]);
        setting(&name("friction.coulomb_nm"), c, c >= 0.0, "must be >= 0")?;
        setting(
            &name("friction.static_nm"),
            st,
            st >= c,
            "must be >= the Coulomb friction",
        )?;
        setting(&name("friction.viscous_nms"), v, v >= 0.0, "must be >= 0")?;
    }
    setting(
        "plant.held_mass_scale",
        d.held_mass_scale,
        d.held_mass_scale >= 0.0,
        "must be >= 0",
    )?;
    for c in 0..3 {
        setting(
            "plant.held_com_offset_m",
            d.held_com_offset_m[c],
            true,
            "must be finite",
        )?;
        setting(
            "plant.grasp_offset_m",
            d.grasp_offset_m[c],
            true,
            "must be finite",
        )?;
        setting(
            "plant.grasp_rotation_rad",
            d.grasp_rotation_rad[c],
            true,
            "must be finite",
        )?;
    }
    setting(
        "plant.friction.stribeck_velocity_rad_s",
        f.stribeck_velocity_rad_s,
        f.stribeck_velocity_rad_s > 0.0,
        "must be positive",
    )?;
    if let Some(s) = &d.sensing {
        setting(
            "plant.sensing.velocity_low_pass_rad_s",
            s.velocity_low_pass_rad_s,
            s.velocity_low_pass_rad_s > 0.0,
            "must be positive",
        )?;
        setting(
            "plant.sensing.encoder_counts_per_motor_rev",
            f64::from(s.encoder_counts_per_motor_rev),
            s.encoder_counts_per_motor_rev > 0,
            "must be at least 1",
        )?;
        let ok = s.j2mp.iter().flatten().all(|v| v.is_finite()) && j2mp_inverse(&s.j2mp).is_some();
        setting(
            "plant.sensing.j2mp",
            0.0,
            ok,
            "must be finite and invertible",
        )?;
    }
    Ok(())
}

fn check_per_joint(scene: &Scene) -> Result<(), SimError> {
    for i in 0..DOF {
        setting(&format!("q0[{i}]"), scene.q0[i], true, "must be finite")?;
        let r = scene.links.radius[i];
        setting(&format!("links.radius[{i}]"), r, r >= 0.0, "must be >= 0")?;
        let ar = scene.armature[i];
        setting(&format!("armature[{i}]"), ar, ar >= 0.0, "must be >= 0")?;
        let d = scene.arm.joint_damping[i];
        setting(
            &format!("arm.joint_damping[{i}]"),
            d,
            d >= 0.0,
            "must be >= 0",
        )?;
    }
    Ok(())
}
