//! Command-line front end: one file per `imp` subcommand, dispatched from here.

pub mod analyze;
pub mod check;
pub mod compile;
pub mod completions;
pub mod fmt;
pub mod lsp;
#[cfg(feature = "sim")]
pub mod new;
pub mod run;
pub mod script;
pub mod sim_serve;
#[cfg(feature = "sim")]
pub mod sweep;
#[cfg(feature = "sim")]
pub mod sysid;
pub mod urdf;
#[cfg(feature = "ros2")]
pub mod view;

use clap::{Parser, Subcommand};
use std::process::ExitCode;

#[derive(Parser, Debug)]
#[command(
    name = "imp",
    version,
    about = "Script compositional impedance behaviours and run them on a robot"
)]
pub struct Cli {
    #[command(subcommand)]
    pub command: Command,
}

#[derive(Subcommand, Debug)]
pub enum Command {
    /// Pose, Jacobian, net endpoint stiffness, damping and inertia of a robot at one pose.
    Analyze(analyze::AnalyzeArgs),
    /// Lint scripts and report problems.
    Check(check::CheckArgs),
    /// Compile a script and print its schedule.
    Compile(compile::CompileArgs),
    /// Print the shell completion script for bash, zsh or fish.
    Completions(completions::CompletionsArgs),
    /// Rewrite scripts in the canonical layout (`--check`: print a diff, exit 1 if any would change).
    Fmt(fmt::FmtArgs),
    /// Run the language server (LSP over stdin and stdout) for editors.
    Lsp(lsp::LspArgs),
    /// Write a starter script for a robot: its chain, a start pose, gains, a table and a press.
    #[cfg(feature = "sim")]
    New(new::NewArgs),
    /// Run a script on the simulator or a robot.
    Run(run::RunArgs),
    /// Serve the Rapier simulator as a ROS 2 robot (joint states out, torque commands in).
    SimServe(sim_serve::SimServeArgs),
    /// Run a script over a grid of its params and Monte Carlo draws: success rates with intervals.
    #[cfg(feature = "sim")]
    Sweep(sweep::SweepArgs),
    /// Identify endpoint stiffness, damping and inertia on the simulator (thesis Ch. 4).
    #[cfg(feature = "sim")]
    Sysid(sysid::SysidArgs),
    /// Regenerate docs/reproduction.md: simulated Tables 4.3-4.5 beside the thesis's, and the singularity task.
    #[cfg(feature = "sim")]
    Reproduce(sysid::ReproduceArgs),
    /// What a robot description holds: tree, joints, links, chains and start poses.
    Urdf(urdf::UrdfArgs),
    /// Serve an MCAP recording to Foxglove (Foxglove WebSocket), with play, pause and seek.
    #[cfg(feature = "ros2")]
    View(view::ViewArgs),
}

/// Writes `text` and a newline to stdout. A closed pipe (`imp compile x.imp | head`) is not an
/// error worth a panic: the reader has gone, so the output is dropped.
pub fn print_stdout(text: &str) {
    use std::io::Write;
    let mut out = std::io::stdout().lock();
    let _ = writeln!(out, "{text}").and_then(|_| out.flush());
}

/// Parses the command line and runs the subcommand. Exit codes: 0 ok, 1 errors found, 2 bad usage or unreadable input.
pub fn main() -> ExitCode {
    let cli = match Cli::try_parse() {
        Ok(c) => c,
        Err(e) => {
            let code = if e.use_stderr() { 2 } else { 0 };
            let _ = e.print();
            return ExitCode::from(code);
        }
    };
    match cli.command {
        Command::Analyze(args) => analyze::run(args),
        Command::Check(a) => check::run(&a),
        Command::Compile(a) => compile::run(&a),
        Command::Completions(a) => completions::run(&a),
        Command::Fmt(a) => fmt::run(&a),
        Command::Lsp(a) => lsp::run(&a),
        #[cfg(feature = "sim")]
        Command::New(a) => new::run(&a),
        Command::Run(a) => run::run(&a),
        Command::SimServe(a) => sim_serve::run(&a),
        #[cfg(feature = "sim")]
        Command::Sweep(a) => sweep::run(&a),
        #[cfg(feature = "sim")]
        Command::Sysid(a) => sysid::run(&a),
        #[cfg(feature = "sim")]
        Command::Reproduce(a) => sysid::run_reproduce(&a),
        Command::Urdf(a) => urdf::run(&a),
        #[cfg(feature = "ros2")]
        Command::View(a) => view::run(&a),
    }
}
