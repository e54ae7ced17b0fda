//! The `--live` port: a TCP front for the SDK's server that also accepts the
//! `foxglove.websocket.v1` subprotocol (Lichtblick, `foxglove_bridge` clients), whose messages
//! are those of the SDK's `foxglove.sdk.v1`.
//!
//! Each connection's HTTP upgrade request is read, its offered subprotocol renamed when it offers
//! only `foxglove.websocket.v1`, and passed to the SDK's server on a loopback port; the answer's
//! subprotocol is renamed back. From then on the client's frames go to the server unchanged as
//! long as the SDK's parser takes them (the first that is not the protocol closes the
//! connection, as does one cut off by a disconnect), and the server's frames go to the client through a bounded queue: the front always reads the
//! server (so the SDK never drops anything itself), and when a slow or stalled client's queue is
//! full, the next message-data frame is dropped and counted. Other frames (advertisements,
//! status, assets) are never dropped. A request that is not one (garbage, too long, cut short)
//! closes that connection only.
//!
//! A subscription is passed on only once its channel is registered: the SDK sends a channel's
//! advertisement before it records the channel as advertised to that client, and a quick
//! client's subscription that arrives in between is refused as "unknown channel".

use std::collections::{HashSet, VecDeque};
use std::net::SocketAddr;
use std::sync::atomic::{AtomicU64, AtomicUsize, Ordering};
use std::sync::{Arc, Mutex, PoisonError};
use std::time::Duration;
use tokio::io::{AsyncReadExt, AsyncWriteExt};
use tokio::net::{TcpListener, TcpStream};
use tokio::sync::Notify;

/// The subprotocol of `foxglove_bridge` and the ws-protocol clients.
pub const LEGACY: &str = "foxglove.websocket.v1";
/// The SDK's name for the same protocol.
pub const SDK: &str = "foxglove.sdk.v1";

/// Longest upgrade request or answer read, and the time a client has to send it.
const MAX_HEAD: usize = 16 * 1024;
const HEAD_TIMEOUT: Duration = Duration::from_secs(5);

/// Bytes of server frames queued for one client: at 1 kHz, about two seconds of a 7-joint run.
const QUEUE_BYTES: usize = 2 * 1024 * 1024;
/// Frames that are never dropped may exceed the queue by this much; beyond it the client is
/// closed (it has stopped reading for good).
const HARD_LIMIT: usize = 8 * QUEUE_BYTES;

/// How long a subscription waits for its channel to be registered; past that it is passed on
/// (and the SDK answers an unknown channel with an error status).
const REGISTER_WAIT: Duration = Duration::from_secs(1);

/// What the front counts over all its connections, and the channels it may subscribe to.
#[derive(Default)]
pub struct Counts {
    /// Message frames dropped because a client read too slowly.
    pub dropped: AtomicU64,
    /// Bytes queued for clients and not yet written.
    pub queued: AtomicUsize,
    /// The SDK's ids of the channels whose creation has returned: advertised, and recorded as
    /// advertised, to every client connected.
    pub registered: Mutex<HashSet<u64>>,
}

impl Counts {
    /// Records that channel `id` is ready for subscriptions.
    pub fn register(&self, id: u64) {
        self.registered
            .lock()
            .unwrap_or_else(PoisonError::into_inner)
            .insert(id);
    }

    fn is_registered(&self, id: u64) -> bool {
        self.registered
            .lock()
            .unwrap_or_else(PoisonError::into_inner)
            .contains(&id)
    }

    /// Waits (up to [`REGISTER_WAIT`]) until every channel of `ids` is registered.
    async fn wait_registered(&self, ids: &[u64]) {
        let deadline = tokio::time::Instant::now() + REGISTER_WAIT;
        while !ids.iter().all(|&id| self.is_registered(id))
            && tokio::time::Instant::now() < deadline
        {
            tokio::time::sleep(Duration::from_millis(1)).await;
        }
    }
}

/// Accepts on `listener` forever, passing each connection to the server at `inner`.
pub async fn serve(listener: TcpListener, inner: SocketAddr, counts: Arc<Counts>) {
    loop {
        let Ok((client, _)) = listener.accept().await else {
            continue;
        };
        let counts = counts.clone();
        tokio::spawn(async move {
            // A connection that fails (garbage, a client gone) is closed; nothing else to do.
            let _ = forward(client, inner, &counts).await;
        });
    }
}

/// The header of a WebSocket frame: its first byte (FIN and opcode), where its payload starts,
/// its length in all, and the client's mask.
#[derive(Debug, PartialEq)]
pub struct Frame {
    pub b0: u8,
    pub head: usize,
    pub len: usize,
    pub mask: Option<[u8; 4]>,
}

/// The frame at the start of `buf`, once all of it is there.
pub fn parse_frame(buf: &[u8]) -> Option<Frame> {
    let (&b0, &b1) = (buf.first()?, buf.get(1)?);
    let (mut len, mut head) = (u64::from(b1 & 0x7f), 2usize);
    if len == 126 {
        len = u64::from(u16::from_be_bytes([*buf.get(2)?, *buf.get(3)?]));
        head = 4;
    } else if len == 127 {
        let b: [u8; 8] = buf.get(2..10)?.try_into().ok()?;
        len = u64::from_be_bytes(b);
        head = 10;
    }
    let mask = if b1 & 0x80 != 0 {
        let m: [u8; 4] = buf.get(head..head + 4)?.try_into().ok()?;
        head += 4;
        Some(m)
    } else {
        None
    };
    let total = head.checked_add(usize::try_from(len).ok()?)?;
    if buf.len() < total {
        return None;
    }
    Some(Frame {
        b0,
        head,
        len: total,
        mask,
    })
}

/// One complete server frame at the start of `buf`: its length, and whether it may be dropped
/// (a whole binary frame whose first byte is the protocol's message-data opcode, 1).
pub fn frame(buf: &[u8]) -> Option<(usize, bool)> {
    let f = parse_frame(buf)?;
    let droppable = f.b0 == 0x82 && buf.get(f.head) == Some(&1);
    Some((f.len, droppable))
}

/// The largest frame a client may send (its fetch and subscribe requests are small).
const MAX_CLIENT_FRAME: usize = 1024 * 1024;

/// A whole client frame, when it is one the protocol has (a text frame the SDK parses as a JSON
/// request, a binary one it parses as a binary request; fragments and control frames pass):
/// the channels it subscribes to (none for any other request). `None` when it is not.
pub fn client_frame(buf: &[u8], f: &Frame) -> Option<Vec<u64>> {
    use foxglove::ws_protocol::client::ClientMessage;
    let mut payload = buf[f.head..f.len].to_vec();
    if let Some(m) = f.mask {
        for (i, b) in payload.iter_mut().enumerate() {
            *b ^= m[i % 4];
        }
    }
    match f.b0 {
        0x81 => match ClientMessage::parse_json(std::str::from_utf8(&payload).ok()?).ok()? {
            ClientMessage::Subscribe(s) => {
                Some(s.subscriptions.iter().map(|s| s.channel_id).collect())
            }
            _ => Some(Vec::new()),
        },
        0x82 => ClientMessage::parse_binary(&payload)
            .ok()
            .map(|_| Vec::new()),
        _ => Some(Vec::new()),
    }
}

/// Passes the client's frames to the server (a subscription once its channels are registered),
/// and ends the connection at the first one that is not the protocol (or too large).
async fn check_up(
    mut from: tokio::net::tcp::OwnedReadHalf,
    mut to: tokio::net::tcp::OwnedWriteHalf,
    counts: &Counts,
) -> std::io::Result<()> {
    let mut pending = Vec::new();
    let mut chunk = vec![0u8; 16 * 1024];
    loop {
        let mut start = 0;
        while let Some(f) = parse_frame(&pending[start..]) {
            let buf = &pending[start..];
            let Some(channels) = client_frame(buf, &f) else {
                return Err(std::io::Error::other(
                    "the client sent something not the protocol",
                ));
            };
            if !channels.is_empty() {
                counts.wait_registered(&channels).await;
            }
            to.write_all(&buf[..f.len]).await?;
            start += f.len;
        }
        pending.drain(..start);
        if pending.len() > MAX_CLIENT_FRAME {
            return Err(std::io::Error::other("the client sent a frame too large"));
        }
        let n = from.read(&mut chunk).await?;
        if n == 0 {
            return Ok(());
        }
        pending.extend_from_slice(&chunk[..n]);
    }
}

/// The frames waiting for one client.
#[derive(Default)]
struct Queue {
    frames: VecDeque<Vec<u8>>,
    bytes: usize,
    closed: bool,
}

/// Reads the server's frames into the queue; drops message frames that do not fit.
async fn pump(
    mut from: tokio::net::tcp::OwnedReadHalf,
    mut pending: Vec<u8>,
    queue: &Mutex<Queue>,
    ready: &Notify,
    counts: &Counts,
) -> std::io::Result<()> {
    let mut chunk = vec![0u8; 64 * 1024];
    loop {
        let mut start = 0;
        while let Some((n, droppable)) = frame(&pending[start..]) {
            let f = pending[start..start + n].to_vec();
            start += n;
            let mut q = queue.lock().unwrap_or_else(PoisonError::into_inner);
            if droppable && q.bytes + n > QUEUE_BYTES {
                counts.dropped.fetch_add(1, Ordering::Relaxed);
                continue;
            }
            if q.bytes + n > HARD_LIMIT {
                return Err(std::io::Error::other("the client stopped reading"));
            }
            q.bytes += n;
            counts.queued.fetch_add(n, Ordering::Relaxed);
            q.frames.push_back(f);
            drop(q);
            ready.notify_one();
        }
        pending.drain(..start);
        let n = from.read(&mut chunk).await?;
        if n == 0 {
            return Ok(());
        }
        pending.extend_from_slice(&chunk[..n]);
    }
}

/// Writes the queued frames to the client until the queue is closed and empty.
async fn drain(
    mut to: tokio::net::tcp::OwnedWriteHalf,
    queue: &Mutex<Queue>,
    ready: &Notify,
    counts: &Counts,
) -> std::io::Result<()> {
    loop {
        let next = {
            let mut q = queue.lock().unwrap_or_else(PoisonError::into_inner);
            let f = q.frames.pop_front();
            if let Some(f) = &f {
                q.bytes -= f.len();
            }
            (f, q.closed)
        };
        match next {
            (Some(f), _) => {
                let r = to.write_all(&f).await;
                counts.queued.fetch_sub(f.len(), Ordering::Relaxed);
                r?;
            }
            (None, true) => return to.shutdown().await,
            (None, false) => ready.notified().await,
        }
    }
}

/// Reads up to the end of an HTTP head (`\r\n\r\n`): the head, and any bytes after it.
async fn read_head(s: &mut TcpStream) -> std::io::Result<(String, Vec<u8>)> {
    let mut buf = Vec::with_capacity(1024);
    let mut chunk = [0u8; 2048];
    loop {
        if let Some(end) = buf.windows(4).position(|w| w == b"\r\n\r\n") {
            let rest = buf.split_off(end + 4);
            let head = String::from_utf8(buf).map_err(std::io::Error::other)?;
            return Ok((head, rest));
        }
        if buf.len() > MAX_HEAD {
            return Err(std::io::Error::other("the HTTP head is too long"));
        }
        let n = s.read(&mut chunk).await?;
        if n == 0 {
            return Err(std::io::Error::other(
                "the connection closed in the HTTP head",
            ));
        }
        buf.extend_from_slice(&chunk[..n]);
    }
}

/// Renames subprotocol `from` to `to` in the head's `Sec-WebSocket-Protocol` lines.
pub fn rename(head: &str, from: &str, to: &str) -> String {
    head.split("\r\n")
        .map(|line| match line.split_once(':') {
            Some((name, value)) if name.trim().eq_ignore_ascii_case("sec-websocket-protocol") => {
                let value: Vec<&str> = value
                    .split(',')
                    .map(|p| if p.trim() == from { to } else { p.trim() })
                    .collect();
                format!("{name}: {}", value.join(", "))
            }
            _ => line.to_string(),
        })
        .collect::<Vec<_>>()
        .join("\r\n")
}

/// Whether the head offers only the legacy name (no `foxglove.sdk.*`).
pub fn legacy_only(head: &str) -> bool {
    let offered: Vec<&str> = head
        .split("\r\n")
        .filter_map(|line| line.split_once(':'))
        .filter(|(name, _)| name.trim().eq_ignore_ascii_case("sec-websocket-protocol"))
        .flat_map(|(_, v)| v.split(','))
        .map(str::trim)
        .collect();
    offered.contains(&LEGACY) && !offered.iter().any(|p| p.starts_with("foxglove.sdk."))
}

/// The kernel's send buffer for a client: fixed, so that what a slow client has not taken waits
/// in the counted queue rather than in a buffer the kernel grows to megabytes.
const SEND_BUFFER: libc::c_int = 256 * 1024;

fn set_send_buffer(s: &TcpStream) -> std::io::Result<()> {
    use std::os::fd::AsRawFd;
    let size = SEND_BUFFER;
    // SAFETY: a valid socket, and a pointer to a c_int of the size given.
    let r = unsafe {
        libc::setsockopt(
            s.as_raw_fd(),
            libc::SOL_SOCKET,
            libc::SO_SNDBUF,
            (&raw const size).cast(),
            std::mem::size_of::<libc::c_int>() as libc::socklen_t,
        )
    };
    if r == 0 {
        Ok(())
    } else {
        Err(std::io::Error::last_os_error())
    }
}

async fn forward(mut client: TcpStream, inner: SocketAddr, counts: &Counts) -> std::io::Result<()> {
    client.set_nodelay(true)?;
    set_send_buffer(&client)?;
    let (head, rest) = tokio::time::timeout(HEAD_TIMEOUT, read_head(&mut client))
        .await
        .map_err(std::io::Error::other)??;
    let legacy = legacy_only(&head);
    let head = if legacy {
        rename(&head, LEGACY, SDK)
    } else {
        head
    };
    let mut server = TcpStream::connect(inner).await?;
    server.set_nodelay(true)?;
    server.write_all(head.as_bytes()).await?;
    server.write_all(&rest).await?;
    let (answer, rest) = read_head(&mut server).await?;
    let answer = if legacy {
        rename(&answer, SDK, LEGACY)
    } else {
        answer
    };
    client.write_all(answer.as_bytes()).await?;
    let (client_rx, client_tx) = client.into_split();
    let (server_rx, server_tx) = server.into_split();
    let queue = Mutex::new(Queue::default());
    let ready = Notify::new();
    let up = check_up(client_rx, server_tx, counts);
    let down = async {
        let r = pump(server_rx, rest, &queue, &ready, counts).await;
        queue.lock().unwrap_or_else(PoisonError::into_inner).closed = true;
        ready.notify_one();
        r
    };
    // Whichever side ends first ends the connection: a client gone, or the server closing it
    // (after its frames are written).
    let r = tokio::select! {
        r = up => r.map(drop),
        r = async { tokio::try_join!(down, drain(client_tx, &queue, &ready, counts)).map(drop) } => r,
    };
    // What was queued and not written is no longer queued.
    let left = queue.lock().unwrap_or_else(PoisonError::into_inner).bytes;
    counts.queued.fetch_sub(left, Ordering::Relaxed);
    r
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn frames_are_split_and_only_message_data_may_be_dropped() {
        // A binary message-data frame with a 16-bit length, then a text frame, then half a frame.
        let mut buf = vec![0x82, 126, 0x01, 0x00];
        buf.push(1);
        buf.extend(std::iter::repeat_n(7u8, 255));
        buf.extend([0x81, 2, b'{', b'}']);
        buf.extend([0x82, 10, 1, 2]);
        assert_eq!(frame(&buf), Some((260, true)));
        assert_eq!(frame(&buf[260..]), Some((4, false)));
        assert_eq!(frame(&buf[264..]), None);
        // A binary frame that is not message data (a fetched asset, opcode 4).
        assert_eq!(frame(&[0x82, 2, 4, 0]), Some((4, false)));
        // A fragment of a longer message is never dropped on its own.
        assert_eq!(frame(&[0x02, 2, 1, 0]), Some((4, false)));
    }

    /// A masked client frame of `payload`.
    fn masked(b0: u8, payload: &[u8]) -> Vec<u8> {
        let m = [1u8, 2, 3, 4];
        let mut v = vec![b0, 0x80 | payload.len() as u8];
        v.extend(m);
        v.extend(payload.iter().enumerate().map(|(i, b)| b ^ m[i % 4]));
        v
    }

    #[test]
    fn client_frames_are_checked_with_the_sdk_parser() {
        let ok = masked(0x81, br#"{"op":"unsubscribe","subscriptionIds":[1]}"#);
        let f = parse_frame(&ok).unwrap();
        assert_eq!((f.head, f.len, f.mask), (6, ok.len(), Some([1, 2, 3, 4])));
        assert_eq!(client_frame(&ok, &f), Some(vec![]));
        for bad in [masked(0x81, b"{not json"), masked(0x82, b"\x63garbage")] {
            assert_eq!(client_frame(&bad, &parse_frame(&bad).unwrap()), None);
        }
        // A subscription names its channels.
        let sub = masked(
            0x81,
            br#"{"op":"subscribe","subscriptions":[{"id":1,"channelId":7},{"id":2,"channelId":9}]}"#,
        );
        assert_eq!(
            client_frame(&sub, &parse_frame(&sub).unwrap()),
            Some(vec![7, 9])
        );
        // A ping passes; a frame cut short is not complete yet.
        let ping = masked(0x89, b"");
        assert_eq!(
            client_frame(&ping, &parse_frame(&ping).unwrap()),
            Some(vec![])
        );
        assert_eq!(parse_frame(&ok[..ok.len() - 1]), None);
    }

    const HEAD: &str =
        "GET / HTTP/1.1\r\nHost: x\r\nSec-WebSocket-Protocol: foxglove.websocket.v1\r\n\r\n";

    #[test]
    fn the_legacy_name_is_renamed_in_the_subprotocol_line_only() {
        assert!(legacy_only(HEAD));
        let h = rename(HEAD, LEGACY, SDK);
        assert!(
            h.contains("Sec-WebSocket-Protocol: foxglove.sdk.v1\r\n"),
            "{h}"
        );
        assert!(h.starts_with("GET / HTTP/1.1\r\nHost: x\r\n"));
        assert!(h.ends_with("\r\n\r\n"));
        let both = "GET / HTTP/1.1\r\nsec-websocket-protocol: foxglove.websocket.v1, foxglove.sdk.v1\r\n\r\n";
        assert!(!legacy_only(both));
        assert!(!legacy_only(
            "GET / HTTP/1.1\r\nSec-WebSocket-Protocol: other\r\n\r\n"
        ));
    }

    /// Two ends of a loopback connection.
    async fn pair() -> (TcpStream, TcpStream) {
        let l = TcpListener::bind("127.0.0.1:0").await.unwrap();
        let a = TcpStream::connect(l.local_addr().unwrap()).await.unwrap();
        let (b, _) = l.accept().await.unwrap();
        (a, b)
    }

    #[test]
    fn a_subscription_waits_for_its_channels_to_be_registered() {
        let rt = tokio::runtime::Builder::new_current_thread()
            .enable_all()
            .build()
            .unwrap();
        rt.block_on(async {
            let (mut client, front_in) = pair().await;
            let (front_out, mut server) = pair().await;
            let counts = Arc::new(Counts::default());
            counts.register(7);
            let c = counts.clone();
            tokio::spawn(async move {
                let (rx, _) = front_in.into_split();
                let (_, tx) = front_out.into_split();
                let _ = check_up(rx, tx, &c).await;
            });
            let sub = masked(
                0x81,
                br#"{"op":"subscribe","subscriptions":[{"id":1,"channelId":7},{"id":2,"channelId":9}]}"#,
            );
            client.write_all(&sub).await.unwrap();
            // Channel 9 is not registered: nothing reaches the server.
            let mut buf = vec![0u8; sub.len()];
            let early = tokio::time::timeout(Duration::from_millis(200), server.read(&mut buf));
            assert!(early.await.is_err(), "passed on before channel 9 was registered");
            counts.register(9);
            let got = tokio::time::timeout(Duration::from_millis(500), server.read_exact(&mut buf));
            got.await.unwrap().unwrap();
            assert_eq!(buf, sub);
            // A request that subscribes to nothing passes at once.
            let other = masked(0x81, br#"{"op":"unsubscribe","subscriptionIds":[1]}"#);
            client.write_all(&other).await.unwrap();
            let mut buf = vec![0u8; other.len()];
            let got = tokio::time::timeout(Duration::from_millis(100), server.read_exact(&mut buf));
            got.await.unwrap().unwrap();
            assert_eq!(buf, other);
        });
    }
}
