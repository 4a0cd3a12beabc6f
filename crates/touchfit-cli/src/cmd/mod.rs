//! One module per subcommand.

pub mod fk;
pub mod mtd;
