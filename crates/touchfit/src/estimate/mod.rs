//! Pose estimation from contact data (dissertation Chapter 4): plane fits, parametric
//! surfaces and circle edges by Levenberg-Marquardt, convex meshes by direct search, every
//! fit with an uncertainty ([`Estimate`]), and the contact-preserving update of `x_wb` (4.4).

mod circle;
mod direct_search;
// The brief names the file estimate.rs (the Estimate type); keep it despite the lint.
#[allow(clippy::module_inception)]
mod estimate;
mod lm;
mod mesh;
mod plane;
mod stats;
mod surface;
mod synthetic;
mod update;

pub use circle::{
    circle_in_world, discriminant_residual, fit_circle_plane, signed_distance_residual, CircleCost,
    CircleSample,
};
pub use direct_search::{
    hooke_jeeves, nelder_mead, Bounds, DirectSearchOptions, DirectSearchReport,
};
pub use estimate::{
    inverse_normal_matrix, least_squares_covariance, Estimate, EstimateError, RANK_TOLERANCE,
};
pub use lm::LmOptions;
pub use mesh::{
    fit_mesh, fit_meshes, mesh_cost, poses_from_params, signed_distances, DirectSearchMethod,
    MeshContact, MeshCost, MeshDistance, MeshFit, MeshFitOptions, MeshPairDistance, MeshSolver,
    PiecesDistance, PoseDof,
};
pub use plane::{
    contact_points, fit_line_plane, fit_plane, fit_plane_orthogonal, fit_plane_plane, PlaneFit,
};
pub use stats::{ar1_widening, std_dev};
pub use surface::{
    fit_surface, rotation_derivative, CylinderSurface, EllipsoidSurface, ImplicitSurface,
    SphereSurface, SurfaceFit,
};
pub use synthetic::{cylinder_mesh, mesh_slides, MeshSlides};
pub use update::{
    rotate_in_contact, translate_along_to_contact, translate_onto_face, update_from_plane_fit,
    update_from_plane_fit_free, FacePlane,
};
