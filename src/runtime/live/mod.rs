//! `imp run --live [ADDR:]PORT`: the run served as it happens over the Foxglove WebSocket
//! protocol, with the channels and ROS 2 (CDR) messages `--record` writes.
//!
//! The server ([`LiveServer`], the Foxglove SDK's on a one-thread runtime) is started before
//! the run, so that a port in use stops nothing. The tick side is a second
//! [`Recorder`](crate::runtime::record::Recorder): a fixed pool of samples and a bounded queue to
//! a thread that encodes them with the recording's writer and logs them to the server's
//! channels, counting what the pool could not take. A late client is sent `/tf_static`,
//! `/robot_description` and the phase being run when it subscribes, and the URDF's
//! `package://` meshes are served through the SDK's asset handler. The port itself is a small
//! front ([`proxy`]) that lets clients of the `foxglove.websocket.v1` subprotocol in too.

#[cfg(feature = "ros2")]
mod proxy;
#[cfg(feature = "ros2")]
mod server;
#[cfg(feature = "ros2")]
pub mod view;

use crate::compile::schedule::Schedule;
use crate::diagnostics::Diagnostic;
use crate::model::Model;
use crate::runtime::record::Recorder;
use std::net::SocketAddr;
use std::path::PathBuf;
use std::sync::Arc;

#[cfg(feature = "ros2")]
pub use server::LiveServer;

/// Where `--live` listens when only a port, or nothing, is given.
pub const DEFAULT_ADDR: &str = "127.0.0.1:8765";

/// `--live`: the started server and what to send it.
#[derive(Clone)]
pub struct LiveOptions {
    pub server: Arc<LiveServer>,
    /// Send every n-th tick (phase changes at the tick they happen).
    pub decimate: usize,
    /// The URDF text, for `/robot_description`.
    pub urdf: Option<Arc<str>>,
}

impl std::fmt::Debug for LiveOptions {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("LiveOptions")
            .field("url", &self.server.url())
            .field("decimate", &self.decimate)
            .finish()
    }
}

/// Parses `--live`'s `[ADDR:]PORT`: `8765`, `0.0.0.0:8765`, `[::1]:9000`.
pub fn parse_addr(text: &str) -> Result<SocketAddr, Diagnostic> {
    let text = text.trim();
    let full = if text.parse::<u16>().is_ok() {
        format!("127.0.0.1:{text}")
    } else {
        text.to_string()
    };
    full.parse().map_err(|_| {
        Diagnostic::error(
            "imp::live-io",
            format!("`{text}` is not a port or an address with a port"),
        )
        .with_help(
            "write --live 8765, or --live 127.0.0.1:8765 (--live alone means 127.0.0.1:8765)",
        )
    })
}

/// A server that could not start (a port in use, an address this machine does not have).
pub fn server_error(addr: &SocketAddr, e: &dyn std::fmt::Display) -> Diagnostic {
    Diagnostic::error(
        "imp::live-io",
        format!("cannot serve the run on {addr}: {e}"),
    )
    .with_help("stop what listens there or give --live another port, e.g. --live 8766 (0 picks a free one)")
}

/// Starts the tick side of `--live`: a recorder whose writer thread logs to the server.
pub fn start_recorder(
    opts: &LiveOptions,
    schedule: &Schedule,
    model: &Model,
) -> Result<Recorder, Diagnostic> {
    let layout = Arc::new(crate::runtime::record::layout::Layout::new(schedule, model));
    let label = opts.server.url();
    Recorder::with_writer(layout, opts.decimate, label, |layout, rx, free| {
        opts.server
            .spawn_writer(layout, model, opts.urdf.clone(), rx, free)
    })
}

/// The folder `package://` and relative mesh URIs are resolved from: the URDF's.
pub fn mesh_base(urdf_path: &std::path::Path) -> Option<PathBuf> {
    urdf_path.parent().map(std::path::Path::to_path_buf)
}

/// Without the ROS 2 messages there is no server: `--live` is an error.
#[cfg(not(feature = "ros2"))]
pub struct LiveServer;

#[cfg(not(feature = "ros2"))]
impl LiveServer {
    pub fn start(_: SocketAddr, _: Option<PathBuf>) -> Result<LiveServer, Diagnostic> {
        Err(Diagnostic::error(
            "imp::backend-unavailable",
            "this `imp` was built without the ROS 2 messages that --live serves",
        )
        .with_help("rebuild with `--features ros2`"))
    }

    pub fn url(&self) -> String {
        String::new()
    }

    pub fn clients(&self) -> u64 {
        0
    }

    pub fn client_dropped(&self) -> u64 {
        0
    }

    fn spawn_writer(
        &self,
        _: &Arc<crate::runtime::record::layout::Layout>,
        _: &Model,
        _: Option<Arc<str>>,
        _: (
            std::sync::mpsc::Receiver<Box<crate::runtime::record::Sample>>,
            std::sync::mpsc::Receiver<crate::runtime::record::Note>,
        ),
        _: std::sync::mpsc::SyncSender<Box<crate::runtime::record::Sample>>,
    ) -> Result<std::thread::JoinHandle<crate::runtime::record::WriterReport>, Diagnostic> {
        Err(Diagnostic::error(
            "imp::backend-unavailable",
            "this `imp` was built without the ROS 2 messages that --live serves",
        ))
    }
}
