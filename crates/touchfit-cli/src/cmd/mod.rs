//! One module per subcommand.

pub mod fit;
pub mod demo;
pub mod convert;
pub mod fk;
pub mod ik;
