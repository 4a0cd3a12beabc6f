//! Pose estimation from contact data (dissertation Chapter 4): plane fits, parametric
//! surfaces and circle edges by Levenberg-Marquardt, convex meshes by direct search, every
//! fit with an uncertainty ([`Estimate`]), and the contact-preserving update of `x_wb` (4.4).

// The brief names the file estimate.rs (the Estimate type); keep it despite the lint.
#[allow(clippy::module_inception)]
mod estimate;
mod plane;

pub use estimate::{
    inverse_normal_matrix, least_squares_covariance, Estimate, EstimateError, RANK_TOLERANCE,
};
pub use plane::{
    contact_points, fit_line_plane, fit_plane, fit_plane_orthogonal, fit_plane_plane, PlaneFit,
};
