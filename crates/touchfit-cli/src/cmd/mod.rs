//! One module per subcommand.

pub mod fk;
