//! One module per subcommand.

pub mod fit;
pub mod fk;
pub mod mtd;
