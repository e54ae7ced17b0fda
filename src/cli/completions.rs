//! `imp completions bash|zsh|fish`: the shell's completion script for `imp`, from clap_complete.

use clap::CommandFactory;
use clap_complete::Shell;
use std::process::ExitCode;

/// Arguments of `imp completions`.
#[derive(clap::Args, Debug)]
pub struct CompletionsArgs {
    /// The shell: bash, zsh, fish, elvish or powershell.
    pub shell: Shell,
}

/// Prints the completion script to stdout.
pub fn run(args: &CompletionsArgs) -> ExitCode {
    let mut cmd = super::Cli::command();
    let mut out = Vec::new();
    clap_complete::generate(args.shell, &mut cmd, "imp", &mut out);
    super::print_stdout(String::from_utf8_lossy(&out).trim_end());
    ExitCode::SUCCESS
}
