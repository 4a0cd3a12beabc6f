//! `[arm] calibration` and `[held] grasp_uncertainty` in the task file.

use crate::task::{Calibration, LoadedTask, Task, TaskError};
use std::path::Path;

const CRADLE: &str = include_str!("../../../../../../tasks/cradle.toml");
const ARM_KEY: &str = "calibration = { dh_length_m = 0.001, dh_angle_deg = 0.1 }";
const GRASP_KEY: &str = "grasp_uncertainty = { translation_m = 0.001, rotation_deg = 0.5 }";

fn load(text: &str) -> Result<Task, TaskError> {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../tasks");
    LoadedTask::from_toml_str(text, "cradle.toml", &dir).map(|l| l.task)
}

fn error(text: &str) -> String {
    load(text).unwrap_err().to_string()
}

#[test]
fn the_cradle_states_an_uncalibrated_wam() {
    assert!(CRADLE.contains(ARM_KEY) && CRADLE.contains(GRASP_KEY));
    let c = load(CRADLE).unwrap().calibration;
    assert_eq!(c.dh_length_m, 0.001);
    assert_eq!(c.dh_angle_rad, 0.1f64.to_radians());
    assert_eq!(c.grasp_translation_m, 0.001);
    assert_eq!(c.grasp_rotation_rad, 0.5f64.to_radians());
    assert_eq!(c.parameters().len(), 4 * 7 + 6);
}

#[test]
fn absent_keys_are_zero() {
    let text = CRADLE.replacen(ARM_KEY, "", 1).replacen(GRASP_KEY, "", 1);
    let c = load(&text).unwrap().calibration;
    assert_eq!(c, Calibration::default());
    assert!(c.is_zero() && c.parameters().is_empty());
    // A key left out of the table is zero too.
    let text = CRADLE.replacen(ARM_KEY, "calibration = { dh_angle_deg = 0.2 }", 1);
    let c = load(&text).unwrap().calibration;
    assert_eq!(c.dh_length_m, 0.0);
    assert_eq!(c.dh_angle_rad, 0.2f64.to_radians());
    assert_eq!(c.parameters().len(), 2 * 7 + 6);
}

#[test]
fn bad_figures_name_the_key_and_the_file() {
    for (from, to, key) in [
        (
            ARM_KEY,
            "calibration = { dh_length_m = -0.001 }",
            "arm.calibration.dh_length_m",
        ),
        (
            ARM_KEY,
            "calibration = { dh_length_m = 0.2 }",
            "arm.calibration.dh_length_m",
        ),
        (
            ARM_KEY,
            "calibration = { dh_angle_deg = nan }",
            "arm.calibration.dh_angle_deg",
        ),
        (
            ARM_KEY,
            "calibration = { dh_angle_deg = 90.0 }",
            "arm.calibration.dh_angle_deg",
        ),
        (
            GRASP_KEY,
            "grasp_uncertainty = { translation_m = inf }",
            "held.grasp_uncertainty.translation_m",
        ),
        (
            GRASP_KEY,
            "grasp_uncertainty = { rotation_deg = -0.5 }",
            "held.grasp_uncertainty.rotation_deg",
        ),
    ] {
        let e = error(&CRADLE.replacen(from, to, 1));
        assert!(e.contains(key) && e.contains("cradle.toml"), "{to}: {e}");
    }
    let e = error(&CRADLE.replacen(ARM_KEY, "calibration = { dh_lenght_m = 0.001 }", 1));
    assert!(e.contains("dh_lenght_m"), "{e}");
    let e = error(&CRADLE.replacen(
        "[static.features]",
        "grasp_uncertainty = { translation_m = 0.001 }\n\n[static.features]",
        1,
    ));
    assert!(e.contains("static.grasp_uncertainty"), "{e}");
}
