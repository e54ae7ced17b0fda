//! `imp analyze`: prints pose, Jacobian, net stiffness, damping and endpoint inertia at one pose
//! (the maths lives in `model::analysis`; this file parses arguments and prints).

use crate::diagnostics::{Diagnostic, diagnostics_json};
use crate::model::Model;
use crate::model::analysis::{Analysis, AnalysisRequest, TaskAxis, analyze};
use crate::model::resolve::PackagePath;
use nalgebra::DMatrix;
use std::process::ExitCode;

#[derive(clap::Args, Debug)]
pub struct AnalyzeArgs {
    /// URDF file, `file://` URI or `package://NAME/PATH` (resolved through ROS_PACKAGE_PATH / AMENT_PREFIX_PATH).
    #[arg(long)]
    pub urdf: String,
    /// Frame (URDF link) whose pose, Jacobian and impedance are reported.
    #[arg(long)]
    pub tip: String,
    /// Frame the pose and Jacobian are relative to (default: the URDF's root link).
    #[arg(long)]
    pub base: Option<String>,
    /// Comma-separated joint names; all other joints are held at zero.
    #[arg(long)]
    pub joints: String,
    /// Joint positions, one per joint, comma-separated.
    #[arg(long, allow_hyphen_values = true)]
    pub q: String,
    /// Endpoint stiffness diagonal K_x, comma-separated, one value per task axis (absent: zero).
    #[arg(long, allow_hyphen_values = true)]
    pub kx: Option<String>,
    /// Endpoint damping diagonal B_x, comma-separated, one value per task axis (absent: zero).
    #[arg(long, allow_hyphen_values = true)]
    pub bx: Option<String>,
    /// Joint stiffness diagonal K_q, comma-separated, one value per joint (absent: no joint spring).
    #[arg(long, allow_hyphen_values = true)]
    pub kq: Option<String>,
    /// Joint damping diagonal B_q, comma-separated, one value per joint (absent: zero).
    #[arg(long, allow_hyphen_values = true)]
    pub bq: Option<String>,
    /// Add the URDF's joint damping (<dynamics damping>) to the joint damping as friction B_f.
    #[arg(long)]
    pub joint_friction_from_urdf: bool,
    /// Reflected motor inertias I_r added to the mass matrix diagonal for m_x_total, comma-separated, one per joint (absent: zero).
    #[arg(long, allow_hyphen_values = true)]
    pub reflected_inertia: Option<String>,
    /// Operational-space axes, a subset of x,y,z,rx,ry,rz (default all six).
    #[arg(long)]
    pub task: Option<String>,
    /// Output format.
    #[arg(long, value_enum, default_value_t = Format::Human)]
    pub format: Format,
}

#[derive(clap::ValueEnum, Clone, Copy, Debug, PartialEq, Eq)]
pub enum Format {
    Human,
    Json,
}

fn parse_values(flag: &str, s: &str) -> Result<Vec<f64>, Diagnostic> {
    s.split(|c: char| c == ',' || c.is_whitespace())
        .filter(|t| !t.is_empty())
        .map(|t| {
            t.parse::<f64>().map_err(|_| {
                Diagnostic::error(
                    "imp::analyze-bad-number",
                    format!("{flag}: `{t}` is not a number"),
                )
                .with_help(format!(
                    "write {flag} as comma-separated numbers, e.g. {flag} 0.1,-0.2"
                ))
            })
        })
        .collect()
}

fn parse_opt(flag: &str, s: &Option<String>) -> Result<Option<Vec<f64>>, Diagnostic> {
    s.as_deref().map(|s| parse_values(flag, s)).transpose()
}

fn request(args: &AnalyzeArgs) -> Result<AnalysisRequest, Diagnostic> {
    Ok(AnalysisRequest {
        tip: args.tip.clone(),
        base: args.base.clone(),
        joints: args
            .joints
            .split(',')
            .map(str::trim)
            .filter(|s| !s.is_empty())
            .map(String::from)
            .collect(),
        q: parse_values("--q", &args.q)?,
        kx: parse_opt("--kx", &args.kx)?,
        bx: parse_opt("--bx", &args.bx)?,
        kq: parse_opt("--kq", &args.kq)?,
        bq: parse_opt("--bq", &args.bq)?,
        joint_friction_from_urdf: args.joint_friction_from_urdf,
        reflected_inertia: parse_opt("--reflected-inertia", &args.reflected_inertia)?,
        task: match &args.task {
            Some(t) => TaskAxis::parse_list(t)?,
            None => Vec::new(),
        },
    })
}

fn report(diags: &[Diagnostic], format: Format) {
    if diags.is_empty() {
        return;
    }
    if format == Format::Json {
        eprintln!("{}", diagnostics_json(diags));
    } else {
        for d in diags {
            eprint!("{}", d.render(100));
        }
    }
}

pub fn run(args: AnalyzeArgs) -> ExitCode {
    let result = request(&args).and_then(|req| {
        let model = Model::from_uri(&args.urdf, &PackagePath::from_env())?;
        analyze(&model, &req)
    });
    match result {
        Err(d) => {
            report(std::slice::from_ref(&d), args.format);
            ExitCode::from(2)
        }
        Ok(a) => {
            report(&a.warnings, args.format);
            match args.format {
                Format::Json => super::print_stdout(&a.to_json().to_string()),
                Format::Human => super::print_stdout(human(&a).trim_end_matches('\n')),
            }
            ExitCode::SUCCESS
        }
    }
}

fn fmt_matrix(
    out: &mut String,
    title: &str,
    m: Option<&DMatrix<f64>>,
    row_names: &[String],
    col_names: &[String],
) {
    use std::fmt::Write;
    let _ = writeln!(out, "\n{title}");
    let Some(m) = m else {
        let _ = writeln!(out, "  null (singular; see the warning above)");
        return;
    };
    let w = 12;
    let _ = write!(out, "  {:>8}", "");
    for c in col_names {
        let _ = write!(out, " {c:>w$}");
    }
    let _ = writeln!(out);
    for r in 0..m.nrows() {
        let _ = write!(out, "  {:>8}", row_names.get(r).map_or("", String::as_str));
        for c in 0..m.ncols() {
            let _ = write!(out, " {:>w$.6}", m[(r, c)]);
        }
        let _ = writeln!(out);
    }
}

/// The human-readable table.
pub fn human(a: &Analysis) -> String {
    use std::fmt::Write;
    let mut out = String::new();
    let _ = writeln!(
        out,
        "x          {:>12.6} {:>12.6} {:>12.6}  [m]",
        a.x[0], a.x[1], a.x[2]
    );
    let _ = writeln!(
        out,
        "quat_xyzw  {:>12.6} {:>12.6} {:>12.6} {:>12.6}",
        a.quat_xyzw[0], a.quat_xyzw[1], a.quat_xyzw[2], a.quat_xyzw[3]
    );
    let _ = match a.cond_jacobian {
        Some(c) => writeln!(out, "cond_jacobian {c:.6}"),
        None => writeln!(out, "cond_jacobian null (singular)"),
    };
    let all: Vec<String> = TaskAxis::ALL.iter().map(|t| t.name().to_string()).collect();
    let task: Vec<String> = a.task.iter().map(|t| t.name().to_string()).collect();
    fmt_matrix(
        &mut out,
        "jacobian (6×n, base axes at the tip)",
        Some(&a.jacobian),
        &all,
        &a.joints,
    );
    fmt_matrix(
        &mut out,
        "mass_matrix_joint [kg m²]",
        Some(&a.mass_matrix_joint),
        &a.joints,
        &a.joints,
    );
    fmt_matrix(
        &mut out,
        "k_net = Kx + (J Kq⁻¹ Jᵀ)⁻¹",
        a.k_net.as_ref(),
        &task,
        &task,
    );
    fmt_matrix(
        &mut out,
        "b_net = Bx + (J (Bq + Bf)⁻¹ Jᵀ)⁻¹",
        a.b_net.as_ref(),
        &task,
        &task,
    );
    fmt_matrix(&mut out, "m_x = (J M⁻¹ Jᵀ)⁻¹", a.m_x.as_ref(), &task, &task);
    fmt_matrix(
        &mut out,
        "m_x_total = (J (M + I_r)⁻¹ Jᵀ)⁻¹",
        a.m_x_total.as_ref(),
        &task,
        &task,
    );
    out
}
