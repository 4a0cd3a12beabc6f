//! The names most programs need, for `use touchfit::prelude::*;`.
//!
//! Everything else is reached through its module (`touchfit::estimate::fit_plane`,
//! `touchfit::geometry::mtd`): the modules are the map of the library, and the prelude is
//! kept small so that it never forces a rename on the code that glob-imports it.
//!
//! # Example
//! ```
//! use touchfit::prelude::*;
//! let wam = ArmModel::wam();
//! let q = Joints::from([0.1, 0.5, -0.2, 1.5, 0.3, 0.5, 0.0]);
//! let x_we: Pose = fk(&wam, &q);
//! let ik = WamIk::new(&wam).unwrap();
//! let sol = closest_ik(&ik, &x_we, &q, SearchMethod::Exhaustive, &SearchOptions::default());
//! assert!(sol.is_some());
//! ```

pub use crate::control::{JointController, TrajectoryFollower};
pub use crate::estimate::Estimate;
pub use crate::geometry::ConvexMesh;
pub use crate::kinematics::{closest_ik, fk, jacobian_world, SearchMethod, SearchOptions, WamIk};
pub use crate::math::{Joints, Pose, DOF};
pub use crate::model::ArmModel;
pub use crate::path::{convert_path, CartesianPath, ConvertOptions, Goal};
pub use crate::robot::{Robot, RobotError, RobotState};
pub use crate::task::{execute, ExecFailure, ExecOptions, Execution, LoadedTask, Task};
