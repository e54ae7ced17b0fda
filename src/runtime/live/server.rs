//! The Foxglove WebSocket server of `--live`: the SDK's server on a runtime of one worker
//! thread, its channels as an [`Out`] of the recording's writer, the latched messages a late
//! subscriber is sent, and `package://` meshes as assets.

use crate::diagnostics::Diagnostic;
use crate::model::Model;
use crate::runtime::record::layout::Layout;
use crate::runtime::record::schema::MsgDef;
use crate::runtime::record::writer::Out;
use crate::runtime::record::{Note, Sample, WriterReport, spawn_writer};
use foxglove::websocket::{
    Capability, ChannelView, Client, PlaybackControlRequest, PlaybackState, ServerListener,
};
use foxglove::{ChannelBuilder, ChannelId, Context, PartialMetadata, RawChannel, Schema};
use std::collections::HashMap;
use std::net::SocketAddr;
use std::path::PathBuf;
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::mpsc::{Receiver, SyncSender};
use std::sync::{Arc, Mutex};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

/// Messages per client the server queues before it drops that client's oldest: about a
/// second of a 1 kHz run's joint states.
const BACKLOG: usize = 4096;

/// Answers Foxglove's play, pause, seek and speed requests (`imp view`).
pub type PlaybackFn = dyn Fn(PlaybackControlRequest) -> Option<PlaybackState> + Send + Sync;

/// `imp view`'s playback: the file's time range and the handler of the requests.
pub struct Playback {
    pub start_ns: u64,
    pub end_ns: u64,
    pub handler: Box<PlaybackFn>,
}

/// A latched channel's last message and its log time.
type LastMessage = (Arc<RawChannel>, Vec<u8>, u64);

/// The last message of each latched channel, sent to a client when it subscribes.
#[derive(Default)]
struct Latch {
    last: Mutex<HashMap<ChannelId, LastMessage>>,
    clients: AtomicU64,
    /// Subscriptions made so far, by any client.
    subscriptions: AtomicU64,
    /// The front's figures: frames dropped for slow clients, bytes not yet written.
    counts: Arc<super::proxy::Counts>,
    playback: Option<Box<PlaybackFn>>,
}

impl ServerListener for Latch {
    fn on_subscribe(&self, client: Client, channel: ChannelView) {
        self.subscriptions.fetch_add(1, Ordering::Relaxed);
        let Ok(last) = self.last.lock() else { return };
        if let Some((ch, data, t_ns)) = last.get(&channel.id()) {
            let meta = PartialMetadata {
                log_time: Some(*t_ns),
            };
            ch.log_with_meta_to_sink(data, meta, client.sink_id());
        }
    }

    fn on_client_connect(&self) {
        self.clients.fetch_add(1, Ordering::Relaxed);
    }

    fn on_playback_control_request(
        &self,
        request: PlaybackControlRequest,
    ) -> Option<PlaybackState> {
        self.playback.as_ref().and_then(|f| f(request))
    }
}

/// The running server: its context (the channels), its runtime and the latch.
pub struct LiveServer {
    context: Arc<Context>,
    latch: Arc<Latch>,
    handle: Mutex<Option<foxglove::WebSocketServerHandle>>,
    addr: SocketAddr,
    // Kept for the server's tasks, which run on it; dropped last.
    _runtime: tokio::runtime::Runtime,
}

impl LiveServer {
    /// Binds `addr` and starts serving; `mesh_base` is the URDF's folder, for relative mesh
    /// URIs. A port in use is an `imp::live-io` error.
    pub fn start(addr: SocketAddr, mesh_base: Option<PathBuf>) -> Result<LiveServer, Diagnostic> {
        LiveServer::start_with(addr, mesh_base, None)
    }

    /// [`LiveServer::start`], with `imp view`'s playback control when it is given.
    pub fn start_with(
        addr: SocketAddr,
        mesh_base: Option<PathBuf>,
        playback: Option<Playback>,
    ) -> Result<LiveServer, Diagnostic> {
        let runtime = tokio::runtime::Builder::new_multi_thread()
            .worker_threads(1)
            .thread_name("imp-live-server")
            .enable_all()
            .build()
            .map_err(|e| super::server_error(&addr, &e))?;
        // The public port first: in use, it is the error the user sees.
        let public =
            std::net::TcpListener::bind(addr).map_err(|e| super::server_error(&addr, &e))?;
        let bound = public
            .local_addr()
            .map_err(|e| super::server_error(&addr, &e))?;
        let inner: SocketAddr = ([127, 0, 0, 1], 0).into();
        let context = Context::new();
        let range = playback.as_ref().map(|p| (p.start_ns, p.end_ns));
        let latch = Arc::new(Latch {
            playback: playback.map(|p| p.handler),
            ..Latch::default()
        });
        let packages = crate::model::resolve::PackagePath::from_env();
        let mut server = foxglove::WebSocketServer::new();
        if let Some((start, end)) = range {
            server = server
                .capabilities([Capability::PlaybackControl, Capability::Time])
                .playback_time_range(start, end);
        }
        let handle = server
            .name(concat!("imp ", env!("CARGO_PKG_VERSION")))
            .context(&context)
            .bind(inner.ip().to_string(), inner.port())
            .tokio_runtime(runtime.handle())
            .message_backlog_size(BACKLOG)
            .listener(latch.clone())
            .fetch_asset_handler_blocking_fn(move |_, uri: String| {
                fetch_mesh(&packages, mesh_base.as_deref(), &uri)
            })
            .start_blocking()
            .map_err(|e| super::server_error(&inner, &e))?;
        let inner = SocketAddr::new(inner.ip(), handle.port());
        {
            let _rt = runtime.enter();
            public
                .set_nonblocking(true)
                .map_err(|e| super::server_error(&addr, &e))?;
            let listener = tokio::net::TcpListener::from_std(public)
                .map_err(|e| super::server_error(&addr, &e))?;
            runtime.spawn(super::proxy::serve(listener, inner, latch.counts.clone()));
        }
        Ok(LiveServer {
            context,
            latch,
            handle: Mutex::new(Some(handle)),
            addr: bound,
            _runtime: runtime,
        })
    }

    /// `ws://ADDR:PORT`, with the port actually bound.
    pub fn url(&self) -> String {
        format!("ws://{}", self.addr)
    }

    /// Clients that connected so far.
    pub fn clients(&self) -> u64 {
        self.latch.clients.load(Ordering::Relaxed)
    }

    /// Subscriptions made so far, by any client.
    pub fn subscriptions(&self) -> u64 {
        self.latch.subscriptions.load(Ordering::Relaxed)
    }

    /// Messages dropped so far because a client read them too slowly.
    pub fn client_dropped(&self) -> u64 {
        self.latch.counts.dropped.load(Ordering::Relaxed)
    }

    pub(super) fn spawn_writer(
        &self,
        layout: &Arc<Layout>,
        model: &Model,
        urdf: Option<Arc<str>>,
        rx: (Receiver<Box<Sample>>, Receiver<Note>),
        free: SyncSender<Box<Sample>>,
    ) -> Result<JoinHandle<WriterReport>, Diagnostic> {
        let out = LiveOut {
            context: self.context.clone(),
            latch: self.latch.clone(),
            channels: Vec::new(),
        };
        spawn_writer(out, layout, model, urdf, rx, free, "imp-live")
            .map_err(|e| super::server_error(&self.addr, &e))
    }

    /// A new channel of the server (`imp view`): see [`make_channel`].
    pub(super) fn channel(
        &self,
        topic: &str,
        encoding: &str,
        schema: Option<Schema>,
    ) -> Result<Arc<RawChannel>, String> {
        make_channel(&self.context, &self.latch.counts, topic, encoding, schema)
    }

    /// Sends `data` to a client when it subscribes to `ch` (and now to those subscribed).
    pub(super) fn latch(&self, ch: &Arc<RawChannel>, data: &[u8], t_ns: u64) {
        latch_message(&self.latch, ch, data, t_ns);
    }

    pub(super) fn with_handle(&self, f: impl FnOnce(&foxglove::WebSocketServerHandle)) {
        if let Ok(h) = self.handle.lock()
            && let Some(h) = h.as_ref()
        {
            f(h);
        }
    }
}

impl Drop for LiveServer {
    fn drop(&mut self) {
        // The run's last messages are still on their way: a moment for the server to pass them
        // to the front, and up to a second for the front to write them (a stalled client's
        // queue never empties).
        std::thread::sleep(Duration::from_millis(100));
        let deadline = Instant::now() + Duration::from_secs(1);
        while self.latch.counts.queued.load(Ordering::Relaxed) > 0 && Instant::now() < deadline {
            std::thread::sleep(Duration::from_millis(10));
        }
        let handle = self.handle.get_mut().ok().and_then(Option::take);
        if let Some(h) = handle {
            // Closes the connections; the runtime's drop then ends the tasks.
            drop(h.stop());
        }
    }
}

fn latch_message(latch: &Latch, ch: &Arc<RawChannel>, data: &[u8], t_ns: u64) {
    if let Ok(mut last) = latch.last.lock() {
        last.insert(ch.id(), (ch.clone(), data.to_vec(), t_ns));
    }
}

/// A mesh a client asks for: `package://` (or a path relative to the URDF) resolved as the
/// simulator resolves it; any other URI is refused.
fn fetch_mesh(
    packages: &crate::model::resolve::PackagePath,
    base: Option<&std::path::Path>,
    uri: &str,
) -> Result<Vec<u8>, String> {
    if !uri.starts_with("package://") {
        return Err(format!("imp serves only package:// assets, not `{uri}`"));
    }
    let path = packages.resolve(uri, base).map_err(|e| e.to_string())?;
    std::fs::read(&path).map_err(|e| format!("{}: {e}", path.display()))
}

/// The server's channels as the recording writer's output.
struct LiveOut {
    context: Arc<Context>,
    latch: Arc<Latch>,
    /// Per channel id: the channel and whether a late subscriber gets its last message.
    channels: Vec<(Arc<RawChannel>, bool)>,
}

/// A channel of messages in `encoding` (`cdr` for ROS 2) with an optional schema, registered
/// with the front once the SDK has advertised it to every client connected.
fn make_channel(
    context: &Arc<Context>,
    front: &super::proxy::Counts,
    topic: &str,
    encoding: &str,
    schema: Option<Schema>,
) -> Result<Arc<RawChannel>, String> {
    let ch = ChannelBuilder::new(topic)
        .context(context)
        .message_encoding(encoding)
        .schema(schema)
        .build_raw()
        .map_err(|e| e.to_string())?;
    front.register(ch.id().into());
    Ok(ch)
}

impl Out for LiveOut {
    fn add_channel(
        &mut self,
        def: &'static MsgDef,
        topic: &str,
        latched: bool,
    ) -> Result<u16, String> {
        // As `ros2 bag` and `foxglove_bridge` declare a ROS 2 topic.
        let schema = Schema::new(def.schema_name(), "ros2msg", def.full_text().into_bytes());
        let ch = make_channel(
            &self.context,
            &self.latch.counts,
            topic,
            "cdr",
            Some(schema),
        )?;
        let id = u16::try_from(self.channels.len()).map_err(|e| e.to_string())?;
        // A late client also gets the phase being run.
        self.channels.push((ch, latched || topic == "/imp/phase"));
        Ok(id)
    }

    fn write(&mut self, ch: u16, _seq: u32, t_ns: u64, data: &[u8]) -> Result<(), String> {
        let Some((channel, latched)) = self.channels.get(usize::from(ch)) else {
            return Err(format!("no live channel {ch}"));
        };
        let meta = PartialMetadata {
            log_time: Some(t_ns),
        };
        channel.log_with_meta(data, meta);
        if *latched {
            latch_message(&self.latch, channel, data, t_ns);
        }
        Ok(())
    }

    fn finish(&mut self) -> Result<(), String> {
        Ok(())
    }
}
