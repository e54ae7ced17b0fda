//! `imp view FILE.mcap`: serve a recording to Foxglove over the Foxglove WebSocket protocol,
//! with its timeline's play, pause and seek.

use crate::runtime::live::view::{ViewOptions, view};
use std::net::{IpAddr, SocketAddr};
use std::path::PathBuf;
use std::process::ExitCode;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};

/// Arguments of `imp view`.
#[derive(clap::Args, Debug)]
pub struct ViewArgs {
    /// The recording (`imp run --record FILE.mcap`, or any MCAP file).
    pub file: PathBuf,
    /// The port to serve on.
    #[arg(long, default_value_t = 8765)]
    pub port: u16,
    /// The address to serve on (0.0.0.0: every interface).
    #[arg(long, default_value = "127.0.0.1")]
    pub host: IpAddr,
    /// Playback speed: 1 is the recorded pace, 4 four times as fast.
    #[arg(long, default_value_t = 1.0)]
    pub speed: f64,
    /// Stop when the file has played to its end (else serve until Ctrl-C, so that the timeline
    /// can seek back).
    #[arg(long)]
    pub once: bool,
    /// The URDF's folder, for meshes given by relative paths (`package://` ones are found on
    /// ROS_PACKAGE_PATH and AMENT_PREFIX_PATH).
    #[arg(long)]
    pub mesh_dir: Option<PathBuf>,
}

pub fn run(args: &ViewArgs) -> ExitCode {
    if !(args.speed.is_finite() && args.speed > 0.0) {
        let d = crate::diagnostics::Diagnostic::error(
            "imp::live-io",
            format!("--speed {} is not a positive number", args.speed),
        )
        .with_help("write --speed 1 for the recorded pace, --speed 4 for four times as fast");
        super::script::print_diagnostics(&[d], 100);
        return ExitCode::from(2);
    }
    let interrupt = Arc::new(AtomicBool::new(false));
    {
        let flag = interrupt.clone();
        let _ = ctrlc::set_handler(move || flag.store(true, Ordering::Relaxed));
    }
    let opts = ViewOptions {
        path: args.file.clone(),
        addr: SocketAddr::new(args.host, args.port),
        speed: args.speed,
        once: args.once,
        mesh_base: args.mesh_dir.clone(),
    };
    match view(&opts, &interrupt) {
        Ok(n) => {
            eprintln!("  served {n} messages");
            ExitCode::SUCCESS
        }
        Err(d) => {
            super::script::print_diagnostics(&[d], 100);
            ExitCode::from(1)
        }
    }
}
