//! Contact geometry (dissertation 2.4, 2.5, 4.3.1, 4.3.2): features in their own frames,
//! signed feature distances, convex meshes and the signed minimal translational distance
//! (MTD) between two convex meshes.
//!
//! Sign convention everywhere in this module: a signed distance is positive when the two
//! things are apart, zero when they touch and negative when they overlap (its magnitude is
//! then the penetration depth), as in the dissertation's MTD (Sec. 2.4).

mod board;
mod error;
mod features;
mod glam;
mod hull;
mod io;
mod mesh;
mod mtd_exact;
mod mtd_fast;
mod shapes;

pub use board::{board_pieces, BoardSpec};
pub use error::GeometryError;
pub use features::{
    circle_plane_residual, point_plane_signed_distance, CircleEdge, CirclePlaneDistance, Cylinder,
    Face, Plane, Segment, SegmentPlaneDistance, Vertex,
};
pub use io::{
    mesh_to_obj, mesh_to_stl_ascii, mesh_to_stl_binary, parse_obj, parse_stl, read_mesh,
    MAX_MESH_FILE_BYTES,
};
pub use mesh::{ConvexMesh, MAX_MESH_COORDINATE, MESH_RELATIVE_TOLERANCE};
pub use mtd_exact::{minkowski_difference_points, mtd_exact, Mtd, MtdFeature};
pub use mtd_fast::{mtd, mtd_fast, FallbackReason, MtdFast, MtdFastReport, MtdMethod, MtdResult};
pub use shapes::{cradle_pieces, cuboid, cylinder_prism, CradleSpec, CYLINDER_PRISM_SIDES};
