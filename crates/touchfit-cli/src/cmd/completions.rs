//! `touchfit completions SHELL`: a completion script for the shell on stdout, generated
//! from the same argument definitions the parser uses (clap_complete), so it cannot drift
//! from the commands. Install, e.g. for bash:
//! `touchfit completions bash > ~/.local/share/bash-completion/completions/touchfit`.

use anyhow::Result;
use clap::Args;
use clap_complete::Shell;

/// Arguments of `touchfit completions`.
#[derive(Debug, Args)]
pub struct CompletionsArgs {
    /// The shell to complete for.
    #[arg(value_enum)]
    pub shell: Shell,
}

/// Prints the script for `a.shell` describing `cli`.
pub fn run(a: &CompletionsArgs, cli: &mut clap::Command) -> Result<()> {
    let name = cli.get_name().to_string();
    clap_complete::generate(a.shell, cli, name, &mut std::io::stdout());
    Ok(())
}
