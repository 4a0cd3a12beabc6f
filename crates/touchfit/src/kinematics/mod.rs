//! Kinematics of the arm: forward kinematics of every link, the geometric Jacobian,
//! manipulability, the WAM's analytic IK with theta3 free, and closest-IK search.

mod clearance;
mod dh;
mod fk;
mod ik;
mod search;

pub use clearance::{closest_clear_ik, table_clearance, Clearance, LinkOutline, TableKeepout};
pub use dh::{compose_dh_chain, dh_chain_frames, dh_transform, DhChain, Frame, SampledChains};
pub use fk::{
    fk, fk_all, fk_frame, jacobian_from_frames, jacobian_world, jacobian_world_at, link_frames,
    manipulability, manipulability_of, Jacobian,
};
pub use ik::{IkSolutions, IkStructureError, WamIk, WRIST_JOINT};
pub use search::{
    closest_ik, closest_ik_exhaustive, grasp_posture, grasp_posture_score, max_manipulability,
    ClosestIk, SearchMethod, SearchOptions,
};
