//! One module per subcommand.

pub mod demo;
pub mod fk;
pub mod ik;
