//! One module per subcommand.

pub mod completions;
pub mod convert;
pub mod demo;
pub mod fit;
pub mod fk;
pub mod ik;
pub mod kinematics_demo;
pub mod model;
pub mod mtd;
pub mod plots_selftest;
pub mod replay;
pub mod run;
pub mod sweep;
pub mod sweep_compare;
pub mod sweep_merge;
