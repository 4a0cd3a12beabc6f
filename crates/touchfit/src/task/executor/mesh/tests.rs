use super::*;
use crate::math::pose_from_translation_axis_angle as pose;

#[test]
fn a_start_keeps_only_the_free_dofs() {
    let x_wb = pose(
        &Vector3::new(0.55, 0.0, -0.22),
        &Vector3::new(0.02, -0.01, 0.3),
    );
    let x = pose(
        &Vector3::new(0.57, -0.02, -0.21),
        &Vector3::new(0.05, 0.03, 0.1),
    );
    // All six free: the start itself.
    let all = within_free(&x_wb, &x, &PoseDof::ALL[..6]);
    assert!((all.translation.vector - x.translation.vector).norm() < 1e-12);
    assert!((all.rotation * x.rotation.inverse()).angle() < 1e-12);
    // Only b.tz: x_wb with the start's height, nothing else.
    let tz = within_free(&x_wb, &x, &[PoseDof::BTz]);
    let expected = Vector3::new(0.55, 0.0, -0.21);
    assert!((tz.translation.vector - expected).norm() < 1e-12);
    assert!((tz.rotation * x_wb.rotation.inverse()).angle() < 1e-12);
    // Only b.rz: the rotation about world z of the start relative to x_wb, the position kept.
    let rz = within_free(&x_wb, &x, &[PoseDof::BRz]);
    let dr = (x.rotation * x_wb.rotation.inverse()).scaled_axis();
    let turned = (rz.rotation * x_wb.rotation.inverse()).scaled_axis();
    assert!((turned - Vector3::new(0.0, 0.0, dr.z)).norm() < 1e-12);
    assert!((rz.translation.vector - x_wb.translation.vector).norm() < 1e-12);
}
