//! `imp view FILE.mcap`: a recording served over the Foxglove WebSocket protocol at its
//! recorded pace (or `--speed`), with Foxglove's play, pause, seek and speed controls.
//!
//! The file is read whole; each of its channels becomes a server channel with the same topic,
//! schema and encoding. Playback starts when the first client has subscribed; a loop on the
//! calling thread then sends every message whose log time the playback clock has passed, and
//! Foxglove's playback requests move that clock.

use super::server::{LiveServer, Playback};
use crate::diagnostics::Diagnostic;
use foxglove::websocket::{PlaybackCommand, PlaybackState, PlaybackStatus};
use foxglove::{PartialMetadata, RawChannel, Schema};
use std::net::SocketAddr;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex, PoisonError};
use std::time::{Duration, Instant};

/// How often the loop looks at the clock: a 1 kHz recording goes out in batches of ~5.
const STEP: Duration = Duration::from_millis(5);
/// After the first subscription, the time a client has to send the rest of its subscriptions
/// before playback starts.
const SETTLE: Duration = Duration::from_millis(300);

/// `imp view`'s arguments.
#[derive(Clone, Debug)]
pub struct ViewOptions {
    pub path: PathBuf,
    pub addr: SocketAddr,
    pub speed: f64,
    /// Stop when the file has been played to its end (else serve until Ctrl-C).
    pub once: bool,
    /// Where `package://` meshes are looked for besides the package path.
    pub mesh_base: Option<PathBuf>,
}

/// One message of the file: its channel (index into [`Recording::channels`]), time and bytes.
struct Msg {
    channel: usize,
    t_ns: u64,
    data: Vec<u8>,
}

/// The file's messages in log-time order and the server's channels for them.
struct Recording {
    channels: Vec<ChannelDef>,
    messages: Vec<Msg>,
}

/// A channel of the file: topic, schema, message encoding, and whether it was latched
/// (rosbag2's `transient_local` durability).
struct ChannelDef {
    topic: String,
    schema: Option<Schema>,
    encoding: String,
    latched: bool,
}

/// The playback clock: recording time `t0` at wall time `wall0`, advancing at `speed` while
/// playing; `pos` is the next message to send.
struct Player {
    pos: usize,
    playing: bool,
    speed: f64,
    t0: u64,
    wall0: Instant,
    start: u64,
    end: u64,
    /// Set by a seek: the latched messages are sent again (Foxglove clears its panels).
    resend_latched: bool,
}

impl Player {
    fn now(&self) -> u64 {
        if !self.playing {
            return self.t0;
        }
        let dt = self.wall0.elapsed().as_secs_f64() * self.speed * 1e9;
        (self.t0 + dt as u64).min(self.end)
    }

    /// Restarts the clock at its current time, before a change of speed or state.
    fn anchor(&mut self) {
        self.t0 = self.now();
        self.wall0 = Instant::now();
    }

    fn status(&self) -> PlaybackStatus {
        if self.playing {
            PlaybackStatus::Playing
        } else if self.t0 >= self.end {
            PlaybackStatus::Ended
        } else {
            PlaybackStatus::Paused
        }
    }

    fn state(&self, did_seek: bool, request_id: Option<String>) -> PlaybackState {
        PlaybackState {
            status: self.status(),
            current_time: self.now(),
            playback_speed: self.speed as f32,
            did_seek,
            request_id,
        }
    }
}

fn view_error(path: &Path, e: &dyn std::fmt::Display) -> Diagnostic {
    Diagnostic::error(
        "imp::record-io",
        format!("cannot read the recording `{}`: {e}", path.display()),
    )
    .with_help("give imp view an MCAP file, e.g. one written by `imp run --record run.mcap`")
}

/// Reads the whole file: its channels and its messages sorted by log time.
fn read(path: &Path) -> Result<Recording, Diagnostic> {
    let bytes = std::fs::read(path).map_err(|e| view_error(path, &e))?;
    let stream = mcap::MessageStream::new(&bytes).map_err(|e| view_error(path, &e))?;
    let mut ids: Vec<u16> = Vec::new();
    let mut rec = Recording {
        channels: Vec::new(),
        messages: Vec::new(),
    };
    for m in stream {
        let m = m.map_err(|e| view_error(path, &e))?;
        let channel = match ids.iter().position(|&id| id == m.channel.id) {
            Some(k) => k,
            None => {
                ids.push(m.channel.id);
                let schema = m
                    .channel
                    .schema
                    .as_ref()
                    .map(|s| Schema::new(s.name.clone(), s.encoding.clone(), s.data.to_vec()));
                rec.channels.push(ChannelDef {
                    topic: m.channel.topic.clone(),
                    schema,
                    encoding: m.channel.message_encoding.clone(),
                    latched: m
                        .channel
                        .metadata
                        .get("offered_qos_profiles")
                        .is_some_and(|q| q.contains("durability: 1")),
                });
                ids.len() - 1
            }
        };
        rec.messages.push(Msg {
            channel,
            t_ns: m.log_time,
            data: m.data.into_owned(),
        });
    }
    rec.messages.sort_by_key(|m| m.t_ns);
    Ok(rec)
}

/// Answers a playback request: seek first, then speed, then play or pause.
fn control(
    player: &Mutex<Player>,
    messages: &[Msg],
    req: foxglove::websocket::PlaybackControlRequest,
) -> PlaybackState {
    let mut p = player.lock().unwrap_or_else(PoisonError::into_inner);
    let did_seek = req.seek_time.is_some();
    if let Some(t) = req.seek_time {
        let t = t.clamp(p.start, p.end);
        p.t0 = t;
        p.wall0 = Instant::now();
        p.pos = messages.partition_point(|m| m.t_ns < t);
        p.resend_latched = true;
    }
    if req.playback_speed.is_finite() && req.playback_speed > 0.0 {
        p.anchor();
        p.speed = f64::from(req.playback_speed);
    }
    p.anchor();
    match req.playback_command {
        // Play at the end starts again from the beginning.
        PlaybackCommand::Play if p.t0 >= p.end => {
            p.t0 = p.start;
            p.pos = 0;
            p.resend_latched = true;
            p.playing = true;
        }
        PlaybackCommand::Play => p.playing = true,
        PlaybackCommand::Pause => p.playing = false,
    }
    p.state(did_seek, Some(req.request_id))
}

/// Serves `opts.path`, from when the first client subscribes, until Ctrl-C (`interrupt`) or, with `once`, the end of the file.
/// Returns the number of messages sent.
pub fn view(opts: &ViewOptions, interrupt: &AtomicBool) -> Result<u64, Diagnostic> {
    let rec = Arc::new(read(&opts.path)?);
    let start = rec.messages.first().map_or(0, |m| m.t_ns);
    let end = rec.messages.last().map_or(0, |m| m.t_ns);
    let player = Arc::new(Mutex::new(Player {
        pos: 0,
        playing: true,
        speed: opts.speed,
        t0: start,
        wall0: Instant::now(),
        start,
        end,
        resend_latched: false,
    }));
    let handler = {
        let (player, rec) = (player.clone(), rec.clone());
        Box::new(move |req| Some(control(&player, &rec.messages, req)))
    };
    let playback = Playback {
        start_ns: start,
        end_ns: end,
        handler,
    };
    let server = LiveServer::start_with(opts.addr, opts.mesh_base.clone(), Some(playback))?;
    eprintln!(
        "serving {} on {} (Foxglove: Open connection, Foxglove WebSocket)",
        opts.path.display(),
        server.url()
    );
    let channels = rec
        .channels
        .iter()
        .map(|c| {
            server
                .channel(&c.topic, &c.encoding, c.schema.clone())
                .map_err(|e| view_error(&opts.path, &e))
        })
        .collect::<Result<Vec<Arc<RawChannel>>, _>>()?;
    play(&server, &rec, &channels, &player, opts.once, interrupt)
}

/// The playback loop: sends what the clock has passed, the time, and the end of the file.
fn play(
    server: &LiveServer,
    rec: &Recording,
    channels: &[Arc<RawChannel>],
    player: &Mutex<Player>,
    once: bool,
    interrupt: &AtomicBool,
) -> Result<u64, Diagnostic> {
    let send = |m: &Msg| {
        let meta = PartialMetadata {
            log_time: Some(m.t_ns),
        };
        if let Some(ch) = channels.get(m.channel) {
            ch.log_with_meta(&m.data, meta);
        }
    };
    // A client that connects later gets the latched messages when it subscribes.
    for m in rec
        .messages
        .iter()
        .filter(|m| rec.channels[m.channel].latched)
    {
        if let Some(ch) = channels.get(m.channel) {
            server.latch(ch, &m.data, m.t_ns);
        }
    }
    while server.subscriptions() == 0 {
        if interrupt.load(Ordering::Relaxed) {
            return Ok(0);
        }
        std::thread::sleep(STEP);
    }
    std::thread::sleep(SETTLE);
    {
        let mut p = player.lock().unwrap_or_else(PoisonError::into_inner);
        p.wall0 = Instant::now();
    }
    let mut sent = 0u64;
    let mut ended = false;
    while !interrupt.load(Ordering::Relaxed) {
        let (from, to, now, resend, state) = {
            let mut p = player.lock().unwrap_or_else(PoisonError::into_inner);
            let now = p.now();
            let from = p.pos;
            let to = from + rec.messages[from..].partition_point(|m| m.t_ns <= now);
            p.pos = to;
            let resend = std::mem::take(&mut p.resend_latched);
            if p.playing && now >= p.end && to == rec.messages.len() {
                p.anchor();
                p.playing = false;
            }
            (from, to, now, resend, p.state(false, None))
        };
        if resend {
            for m in rec
                .messages
                .iter()
                .filter(|m| rec.channels[m.channel].latched)
            {
                send(m);
            }
        }
        for m in &rec.messages[from..to] {
            if !(resend && rec.channels[m.channel].latched) {
                send(m);
            }
        }
        sent += (to - from) as u64;
        server.with_handle(|h| h.broadcast_time(now));
        let at_end = state.status == PlaybackStatus::Ended;
        if at_end && !ended {
            server.with_handle(|h| h.broadcast_playback_state(state));
        }
        ended = at_end;
        if ended && once {
            break;
        }
        std::thread::sleep(STEP);
    }
    Ok(sent)
}
