//! `imp sysid`: the thesis's Ch. 4 system identification run on the simulator, writing
//! `sysid.json` and force–displacement and step-response plots (the work is in `experiments`).

use super::script;
use crate::experiments::sysid::{Plant, SysidOptions, TrialKind, run_sysid};
use std::path::PathBuf;
use std::process::ExitCode;

/// Arguments of `imp sysid`.
#[derive(clap::Args, Debug)]
pub struct SysidArgs {
    /// Which trials: slow static pushes, 5 cm steps, or both.
    #[arg(long, value_enum, default_value_t = TrialKind::All)]
    pub trial: TrialKind,
    /// Nominal Cartesian stiffness settings, N/m, comma-separated.
    #[arg(long, value_delimiter = ',', default_values_t = vec![500.0, 400.0, 300.0])]
    pub stiffness: Vec<f64>,
    /// Folder for sysid.json, the plots and the generated scripts and their runs.
    #[arg(long, default_value = "sysid-report")]
    pub report: PathBuf,
    /// Use this URDF file instead of the scripts' candidates.
    #[arg(long)]
    pub urdf: Option<PathBuf>,
    /// Size of the reference step in x0, cm (the thesis's is 5; smaller steps stay closer to
    /// the linearised model).
    #[arg(long, default_value_t = 5.0)]
    pub step_cm: f64,
    /// The simulated arm: the URDF's links, joint damping and reflected motor inertias, or the
    /// links alone (only the controller's impedances act).
    #[arg(long, value_enum, default_value_t = Plant::Urdf)]
    pub plant: Plant,
}

pub fn run(args: &SysidArgs) -> ExitCode {
    let opts = SysidOptions {
        trials: args.trial,
        stiffness: args.stiffness.clone(),
        report_dir: args.report.clone(),
        urdf: args.urdf.clone(),
        step: args.step_cm / 100.0,
        plant: args.plant,
        verbose: true,
    };
    match run_sysid(&opts) {
        Ok(report) => {
            for c in &report.composition {
                let f = |v: Option<f64>| v.map_or("-".to_string(), |v| format!("{v:.1}%"));
                eprintln!(
                    "  {} N/m linkage: k err {} vs 2k, {} vs sum; b err {} vs 2b, {} vs sum; m err {} vs 2m+ml, {} vs sum+ml",
                    c.stiffness,
                    f(c.k_error_vs_expected),
                    f(c.k_error_vs_measured_sum),
                    f(c.b_error_vs_expected),
                    f(c.b_error_vs_measured_sum),
                    f(c.m_error_vs_expected),
                    f(c.m_error_vs_measured_sum)
                );
            }
            eprintln!("  wrote {}", args.report.join("sysid.json").display());
            ExitCode::SUCCESS
        }
        Err(d) => {
            script::print_diagnostics(&[d], 100);
            ExitCode::from(1)
        }
    }
}

/// Arguments of `imp reproduce`.
#[derive(clap::Args, Debug)]
pub struct ReproduceArgs {
    /// Folder for reproduction.md; plots and raw data go into its `reproduction/` subfolder.
    #[arg(long, default_value = "docs")]
    pub docs: PathBuf,
    /// The singularity script.
    #[arg(long, default_value = "tasks/singularity.imp")]
    pub singularity: PathBuf,
    /// Use this URDF file instead of the scripts' candidates.
    #[arg(long)]
    pub urdf: Option<PathBuf>,
}

#[cfg(feature = "sim")]
pub fn run_reproduce(args: &ReproduceArgs) -> ExitCode {
    use crate::experiments::report::{ReproductionOptions, write_reproduction};
    let opts = ReproductionOptions {
        docs_dir: args.docs.clone(),
        singularity_script: args.singularity.clone(),
        urdf: args.urdf.clone(),
    };
    match write_reproduction(&opts) {
        Ok(path) => {
            eprintln!("  wrote {}", path.display());
            ExitCode::SUCCESS
        }
        Err(d) => {
            script::print_diagnostics(&[d], 100);
            ExitCode::from(1)
        }
    }
}

#[cfg(not(feature = "sim"))]
pub fn run_reproduce(_: &ReproduceArgs) -> ExitCode {
    eprintln!(
        "error[imp::backend-unavailable]: this `imp` was built without the simulator\n  help: rebuild with `--features sim`"
    );
    ExitCode::from(2)
}
