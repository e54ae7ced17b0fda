//! `imp compile FILE --emit json`: print the compiled schedule in a stable, diff-able form.

use super::script;
use std::path::PathBuf;
use std::process::ExitCode;

/// What `imp compile` prints.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum Emit {
    Json,
}

/// Arguments of `imp compile`.
#[derive(clap::Args, Debug)]
pub struct CompileArgs {
    /// The script to compile.
    pub file: PathBuf,
    /// Output form.
    #[arg(long, value_enum, default_value_t = Emit::Json)]
    pub emit: Emit,
    /// Use this URDF file instead of the script's `urdf(...)` candidates.
    #[arg(long)]
    pub urdf: Option<PathBuf>,
    /// An argument for a `.xacro` robot description, `name:=value` (repeatable; after the robot
    /// block's `xacro_args`).
    #[arg(long = "xacro-arg", value_name = "NAME:=VALUE")]
    pub xacro_arg: Vec<String>,
    /// Set a script's `param`, in the script's units: `--set table_z=12cm`,
    /// `--set hole=[0.46,0.0]m` (repeatable; a later value of a name wins).
    #[arg(long = "set", value_name = "NAME=VALUE", value_parser = super::script::parse_set)]
    pub set: Vec<(String, String)>,
}

pub fn run(args: &CompileArgs) -> ExitCode {
    let loaded = match script::load(
        &args.file,
        args.urdf.clone(),
        &args.xacro_arg,
        None,
        &args.set,
        100,
    ) {
        Ok(l) => l,
        Err(code) => return code,
    };
    match args.emit {
        Emit::Json => match serde_json::to_string_pretty(&loaded.schedule.to_json(&loaded.model)) {
            Ok(s) => {
                super::print_stdout(&s);
                ExitCode::SUCCESS
            }
            Err(e) => {
                eprintln!("error[imp::emit]: cannot serialise the schedule: {e}");
                ExitCode::from(1)
            }
        },
    }
}
