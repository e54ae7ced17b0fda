//! `imp lsp`: a Language Server Protocol server over stdio (built on `lsp-server` and
//! `lsp-types`). Diagnostics as `imp check` gives them, hover, go to definition, references,
//! completion, semantic tokens, the document outline and formatting through `imp fmt`. Bad input (malformed
//! JSON-RPC, unknown methods, a document closed twice, edits out of range) gets a protocol
//! error or an error message, never a crash.

mod completion;
mod diagnostics;
mod handlers;
mod hover;
mod includes;
mod names;
mod semantic;
mod state;
mod stiffness;
mod symbols;
mod text;
pub mod transport;

pub use diagnostics::docs_link;
use lsp_server::{Connection, ErrorCode, Message, Notification, Request, Response};
use lsp_types as lt;
use state::World;

/// JSON-RPC: the server got a request before `initialize`.
const SERVER_NOT_INITIALIZED: i32 = -32002;

/// What the server supports.
pub fn capabilities() -> lt::ServerCapabilities {
    lt::ServerCapabilities {
        text_document_sync: Some(lt::TextDocumentSyncCapability::Kind(
            lt::TextDocumentSyncKind::INCREMENTAL,
        )),
        hover_provider: Some(lt::HoverProviderCapability::Simple(true)),
        definition_provider: Some(lt::OneOf::Left(true)),
        references_provider: Some(lt::OneOf::Left(true)),
        document_symbol_provider: Some(lt::OneOf::Left(true)),
        document_formatting_provider: Some(lt::OneOf::Left(true)),
        semantic_tokens_provider: Some(
            lt::SemanticTokensServerCapabilities::SemanticTokensOptions(semantic::options()),
        ),
        completion_provider: Some(lt::CompletionOptions {
            trigger_characters: Some(vec![" ".into()]),
            ..lt::CompletionOptions::default()
        }),
        ..lt::ServerCapabilities::default()
    }
}

/// Serves one client on `conn` until it sends `exit` or hangs up. `Err` carries a message when
/// the client exited without `shutdown` (the protocol's exit code 1).
pub fn serve(conn: &Connection) -> Result<(), String> {
    let mut world = World::new();
    let mut initialized = false;
    let mut shut_down = false;
    for msg in &conn.receiver {
        match msg {
            Message::Request(req) => {
                let resp = if !initialized && req.method != "initialize" {
                    error(
                        &req,
                        SERVER_NOT_INITIALIZED,
                        "the server is not initialized",
                    )
                } else if shut_down {
                    error(
                        &req,
                        ErrorCode::InvalidRequest as i32,
                        "the server is shut down",
                    )
                } else {
                    match req.method.as_str() {
                        "initialize" if initialized => error(
                            &req,
                            ErrorCode::InvalidRequest as i32,
                            "the server is already initialized",
                        ),
                        "initialize" => {
                            initialized = true;
                            Response::new_ok(req.id.clone(), initialize_result())
                        }
                        "shutdown" => {
                            shut_down = true;
                            Response::new_ok(req.id.clone(), serde_json::Value::Null)
                        }
                        _ => guarded(|| handlers::request(&world, &req)).unwrap_or_else(|| {
                            error(
                                &req,
                                ErrorCode::InternalError as i32,
                                "internal error while answering (a bug in imp lsp; please report it)",
                            )
                        }),
                    }
                };
                if conn.sender.send(Message::Response(resp)).is_err() {
                    return Ok(());
                }
            }
            Message::Notification(n) if n.method == "exit" => {
                return if shut_down {
                    Ok(())
                } else {
                    Err("exit without shutdown".into())
                };
            }
            Message::Notification(n) => {
                if initialized {
                    let method = n.method.clone();
                    let outs = guarded(|| handlers::notification(&mut world, n)).unwrap_or_else(|| {
                        vec![show_error(format!(
                            "internal error while handling `{method}` (a bug in imp lsp; please report it)"
                        ))]
                    });
                    for out in outs {
                        if conn.sender.send(out).is_err() {
                            return Ok(());
                        }
                    }
                }
            }
            // Replies to requests the server never sends.
            Message::Response(_) => {}
        }
    }
    Ok(())
}

/// Runs `f`; a panic inside it (a bug) becomes `None` so that the server keeps serving.
fn guarded<T>(f: impl FnOnce() -> T) -> Option<T> {
    std::panic::catch_unwind(std::panic::AssertUnwindSafe(f)).ok()
}

fn initialize_result() -> lt::InitializeResult {
    lt::InitializeResult {
        capabilities: capabilities(),
        server_info: Some(lt::ServerInfo {
            name: "imp".into(),
            version: Some(env!("CARGO_PKG_VERSION").into()),
        }),
    }
}

fn error(req: &Request, code: i32, message: &str) -> Response {
    Response::new_err(req.id.clone(), code, message.to_string())
}

/// A `window/showMessage` error, for a notification that cannot be answered.
fn show_error(message: String) -> Message {
    Message::Notification(Notification::new(
        "window/showMessage".into(),
        lt::ShowMessageParams {
            typ: lt::MessageType::ERROR,
            message,
        },
    ))
}
