//! The stdio transport: `Content-Length` framed JSON-RPC in and out. Unlike `lsp_server`'s own
//! stdio threads, a body that is not JSON, or JSON that is no JSON-RPC message, is answered with
//! a JSON-RPC error (`-32700` parse error, `-32600` invalid request) and reading goes on.

use lsp_server::{Connection, Message};
use std::io::{BufRead, Write};
use std::sync::{Arc, Mutex};
use std::thread::JoinHandle;

/// Most bytes one message may have (a script is far smaller).
const MAX_BODY: usize = 64 << 20;

/// A connection over stdin and stdout, and the threads that move its messages.
pub fn stdio() -> (Connection, Vec<JoinHandle<()>>) {
    let out = Arc::new(Mutex::new(std::io::stdout()));
    let (to_server, server_rx) = crossbeam_channel::unbounded::<Message>();
    let (server_tx, from_server) = crossbeam_channel::unbounded::<Message>();
    let writer_out = out.clone();
    let writer = std::thread::spawn(move || {
        for msg in from_server {
            let Ok(mut w) = writer_out.lock() else { return };
            if msg.write(&mut *w).is_err() {
                return;
            }
        }
    });
    let reader = std::thread::spawn(move || {
        let stdin = std::io::stdin();
        let mut input = stdin.lock();
        loop {
            match read_frame(&mut input) {
                Frame::Eof => break,
                Frame::Body(body) => match parse(&body) {
                    Ok(msg) => {
                        let exit = matches!(&msg, Message::Notification(n) if n.method == "exit");
                        if to_server.send(msg).is_err() || exit {
                            break;
                        }
                    }
                    Err(reply) => write_raw(&out, &reply),
                },
                Frame::BadHeader(why) => {
                    write_raw(&out, &error_json(None, -32700, &why));
                }
            }
        }
    });
    (
        Connection {
            sender: server_tx,
            receiver: server_rx,
        },
        vec![reader, writer],
    )
}

enum Frame {
    Eof,
    Body(Vec<u8>),
    BadHeader(String),
}

/// Reads one `Content-Length` framed body.
fn read_frame(input: &mut impl BufRead) -> Frame {
    let mut length: Option<usize> = None;
    let mut saw_header = false;
    loop {
        let mut line = String::new();
        match input.read_line(&mut line) {
            Ok(0) | Err(_) => return Frame::Eof,
            Ok(_) => {}
        }
        let l = line.trim_end();
        if l.is_empty() {
            if saw_header {
                break;
            }
            continue;
        }
        saw_header = true;
        if let Some((name, value)) = l.split_once(':')
            && name.trim().eq_ignore_ascii_case("content-length")
        {
            length = value.trim().parse().ok();
        }
    }
    let Some(n) = length.filter(|&n| n <= MAX_BODY) else {
        return Frame::BadHeader("missing or bad Content-Length header".into());
    };
    let mut body = vec![0; n];
    if input.read_exact(&mut body).is_err() {
        return Frame::Eof;
    }
    Frame::Body(body)
}

/// The message in `body`, or the error reply to send.
fn parse(body: &[u8]) -> Result<Message, String> {
    let value: serde_json::Value = serde_json::from_slice(body)
        .map_err(|e| error_json(None, -32700, &format!("parse error: {e}")))?;
    let id = value.get("id").cloned();
    serde_json::from_value::<Message>(value).map_err(|e| {
        error_json(
            id.filter(|i| i.is_string() || i.is_number()),
            -32600,
            &format!("invalid request: {e}"),
        )
    })
}

fn error_json(id: Option<serde_json::Value>, code: i32, message: &str) -> String {
    serde_json::json!({
        "jsonrpc": "2.0",
        "id": id.unwrap_or(serde_json::Value::Null),
        "error": { "code": code, "message": message },
    })
    .to_string()
}

fn write_raw(out: &Mutex<std::io::Stdout>, body: &str) {
    if let Ok(mut w) = out.lock() {
        let _ = write!(w, "Content-Length: {}\r\n\r\n{body}", body.len()).and_then(|_| w.flush());
    }
}
