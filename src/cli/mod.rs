//! Command-line front end: one file per `imp` subcommand, dispatched from here.

pub mod analyze;
pub mod check;
pub mod compile;
pub mod run;
pub mod script;
pub mod sim_serve;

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
    /// Run a script on the simulator or a robot.
    Run(run::RunArgs),
    /// Serve the Rapier simulator as a ROS 2 robot (joint states out, torque commands in).
    SimServe(sim_serve::SimServeArgs),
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
        Command::Run(a) => run::run(&a),
        Command::SimServe(a) => sim_serve::run(&a),
    }
}
