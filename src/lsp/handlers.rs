//! The requests and notifications the server handles, each turned into its reply or its
//! outgoing messages (diagnostics, error messages).

use super::state::{Doc, World};
use super::{completion, diagnostics, hover, names, semantic, show_error, symbols, text};
use lsp_server::{ErrorCode, Message, Notification, Request, Response};
use lsp_types as lt;
use serde::de::DeserializeOwned;

type Reply = Result<serde_json::Value, (i32, String)>;

fn invalid(msg: impl Into<String>) -> (i32, String) {
    (ErrorCode::InvalidParams as i32, msg.into())
}

fn params<P: DeserializeOwned>(req: &Request) -> Result<P, (i32, String)> {
    serde_json::from_value(req.params.clone())
        .map_err(|e| invalid(format!("bad params for `{}`: {e}", req.method)))
}

fn json(v: impl serde::Serialize) -> Reply {
    serde_json::to_value(v).map_err(|e| (ErrorCode::InternalError as i32, e.to_string()))
}

/// The open document `uri` and the byte offset of `pos` in it.
fn locate<'w>(
    world: &'w World,
    uri: &lt::Uri,
    pos: lt::Position,
) -> Result<(&'w Doc, usize), (i32, String)> {
    let doc = world
        .docs
        .get(uri.as_str())
        .ok_or_else(|| invalid(format!("`{}` is not open", uri.as_str())))?;
    Ok((doc, offset(doc, pos)?))
}

/// The byte offset of `pos` in `doc`.
fn offset(doc: &Doc, pos: lt::Position) -> Result<usize, (i32, String)> {
    doc.index.offset(&doc.text, pos).ok_or_else(|| {
        invalid(format!(
            "position {}:{} lies outside the document",
            pos.line, pos.character
        ))
    })
}

/// The open document `uri`.
fn open_doc<'w>(world: &'w World, uri: &lt::Uri) -> Result<&'w Doc, (i32, String)> {
    world
        .docs
        .get(uri.as_str())
        .ok_or_else(|| invalid("the document is not open"))
}

/// The semantic tokens that start inside the requested range.
fn semantic_range(world: &World, req: &Request) -> Reply {
    let p: lt::SemanticTokensRangeParams = params(req)?;
    let doc = open_doc(world, &p.text_document.uri)?;
    let (from, to) = (offset(doc, p.range.start)?, offset(doc, p.range.end)?);
    json(lt::SemanticTokensRangeResult::Tokens(lt::SemanticTokens {
        result_id: None,
        data: semantic::encode(doc, from, to),
    }))
}

/// Answers one request (not `initialize` or `shutdown`).
pub fn request(world: &World, req: &Request) -> Response {
    let reply = match req.method.as_str() {
        "textDocument/hover" => hover_reply(world, req),
        "textDocument/definition" => definition(world, req),
        "textDocument/references" => references(world, req),
        "textDocument/completion" => params::<lt::CompletionParams>(req).and_then(|p| {
            let (doc, at) = locate(
                world,
                &p.text_document_position.text_document.uri,
                p.text_document_position.position,
            )?;
            json(lt::CompletionResponse::Array(completion::complete(doc, at)))
        }),
        "textDocument/documentSymbol" => params::<lt::DocumentSymbolParams>(req).and_then(|p| {
            let doc = open_doc(world, &p.text_document.uri)?;
            json(lt::DocumentSymbolResponse::Nested(symbols::outline(doc)))
        }),
        "textDocument/semanticTokens/full" => {
            params::<lt::SemanticTokensParams>(req).and_then(|p| {
                let doc = open_doc(world, &p.text_document.uri)?;
                json(lt::SemanticTokensResult::Tokens(lt::SemanticTokens {
                    result_id: None,
                    data: semantic::encode(doc, 0, doc.text.len() + 1),
                }))
            })
        }
        "textDocument/semanticTokens/range" => semantic_range(world, req),
        "textDocument/formatting" => formatting(world, req),
        m => Err((
            ErrorCode::MethodNotFound as i32,
            format!("unknown method `{m}`"),
        )),
    };
    match reply {
        Ok(v) => Response::new_ok(req.id.clone(), v),
        Err((code, msg)) => Response::new_err(req.id.clone(), code, msg),
    }
}

fn hover_reply(world: &World, req: &Request) -> Reply {
    let p: lt::HoverParams = params(req)?;
    let tdp = p.text_document_position_params;
    let (doc, at) = locate(world, &tdp.text_document.uri, tdp.position)?;
    match hover::hover(doc, at) {
        None => Ok(serde_json::Value::Null),
        Some((md, (s, e))) => json(lt::Hover {
            contents: lt::HoverContents::Markup(lt::MarkupContent {
                kind: lt::MarkupKind::Markdown,
                value: md,
            }),
            range: Some(doc.index.range(&doc.text, s, e)),
        }),
    }
}

fn definition(world: &World, req: &Request) -> Reply {
    let p: lt::GotoDefinitionParams = params(req)?;
    let tdp = p.text_document_position_params;
    let (doc, at) = locate(world, &tdp.text_document.uri, tdp.position)?;
    let path = super::state::file_path(tdp.text_document.uri.as_str());
    if let Some(loc) = path
        .as_deref()
        .and_then(|p| super::includes::include_at(&doc.ast, p, at))
    {
        return json(lt::GotoDefinitionResponse::Scalar(loc));
    }
    let Some((s, e)) = names::word_at(&doc.text, at) else {
        return Ok(serde_json::Value::Null);
    };
    let word = &doc.text[s..e];
    let mut locs: Vec<lt::Location> = names::definitions(&doc.ast)
        .iter()
        .filter(|d| d.name == word)
        .map(|d| {
            lt::Location::new(
                tdp.text_document.uri.clone(),
                doc.index.range(
                    &doc.text,
                    d.name_span.start as usize,
                    d.name_span.end as usize,
                ),
            )
        })
        .collect();
    if locs.is_empty()
        && let Some(p) = &path
    {
        locs = super::includes::definitions_in_includes(&doc.ast, p, word);
    }
    if locs.is_empty() {
        return Ok(serde_json::Value::Null);
    }
    json(lt::GotoDefinitionResponse::Array(locs))
}

fn references(world: &World, req: &Request) -> Reply {
    let p: lt::ReferenceParams = params(req)?;
    let tdp = p.text_document_position;
    let (doc, at) = locate(world, &tdp.text_document.uri, tdp.position)?;
    let Some((s, e)) = names::word_at(&doc.text, at) else {
        return json(Vec::<lt::Location>::new());
    };
    let word = &doc.text[s..e];
    let defs = names::definitions(&doc.ast);
    let Some(def) = defs.iter().find(|d| d.name == word) else {
        return json(Vec::<lt::Location>::new());
    };
    let locs: Vec<lt::Location> = names::occurrences(&doc.text, word)
        .into_iter()
        .filter(|&(s, _)| p.context.include_declaration || s != def.name_span.start as usize)
        .map(|(s, e)| {
            lt::Location::new(
                tdp.text_document.uri.clone(),
                doc.index.range(&doc.text, s, e),
            )
        })
        .collect();
    json(locs)
}

fn formatting(world: &World, req: &Request) -> Reply {
    let p: lt::DocumentFormattingParams = params(req)?;
    let doc = open_doc(world, &p.text_document.uri)?;
    match crate::fmt::format_source(&doc.text) {
        Ok(out) if out == doc.text => json(Vec::<lt::TextEdit>::new()),
        Ok(out) => json(vec![lt::TextEdit {
            range: doc.index.range(&doc.text, 0, doc.text.len()),
            new_text: out,
        }]),
        Err(diags) => Err((
            ErrorCode::RequestFailed as i32,
            format!(
                "not formatted: {}",
                diags
                    .first()
                    .map_or("the script has errors".to_string(), |d| d.message.clone())
            ),
        )),
    }
}

fn publish(doc: &Doc, uri: &lt::Uri) -> Message {
    Message::Notification(Notification::new(
        "textDocument/publishDiagnostics".into(),
        lt::PublishDiagnosticsParams {
            uri: uri.clone(),
            diagnostics: diagnostics::to_lsp(doc, uri),
            version: Some(doc.version),
        },
    ))
}

/// Handles one notification; returns the messages to send.
pub fn notification(world: &mut World, n: Notification) -> Vec<Message> {
    let method = n.method.clone();
    let bad = |e: serde_json::Error| vec![show_error(format!("bad params for `{method}`: {e}"))];
    match n.method.as_str() {
        "textDocument/didOpen" => {
            match serde_json::from_value::<lt::DidOpenTextDocumentParams>(n.params) {
                Ok(p) => {
                    let uri = p.text_document.uri;
                    let doc =
                        world.analyse(uri.as_str(), p.text_document.text, p.text_document.version);
                    let out = publish(&doc, &uri);
                    world.docs.insert(uri.as_str().to_string(), doc);
                    vec![out]
                }
                Err(e) => bad(e),
            }
        }
        "textDocument/didChange" => {
            match serde_json::from_value::<lt::DidChangeTextDocumentParams>(n.params) {
                Ok(p) => change(world, p),
                Err(e) => bad(e),
            }
        }
        "textDocument/didClose" => {
            match serde_json::from_value::<lt::DidCloseTextDocumentParams>(n.params) {
                Ok(p) => {
                    let uri = p.text_document.uri;
                    if world.docs.remove(uri.as_str()).is_none() {
                        return vec![show_error(format!(
                            "`{}` was closed but is not open",
                            uri.as_str()
                        ))];
                    }
                    vec![Message::Notification(Notification::new(
                        "textDocument/publishDiagnostics".into(),
                        lt::PublishDiagnosticsParams {
                            uri,
                            diagnostics: vec![],
                            version: None,
                        },
                    ))]
                }
                Err(e) => bad(e),
            }
        }
        // A URDF (or anything) changed on disk: check every open document again; the model
        // cache reloads a model whose file changed.
        "workspace/didChangeWatchedFiles" | "textDocument/didSave" => recheck_all(world),
        _ => vec![],
    }
}

fn change(world: &mut World, p: lt::DidChangeTextDocumentParams) -> Vec<Message> {
    let uri = p.text_document.uri;
    let Some(doc) = world.docs.get(uri.as_str()) else {
        return vec![show_error(format!(
            "`{}` was changed but is not open",
            uri.as_str()
        ))];
    };
    match text::apply_changes(&doc.text, &p.content_changes) {
        Ok(new_text) => {
            let doc = world.analyse(uri.as_str(), new_text, p.text_document.version);
            let out = publish(&doc, &uri);
            world.docs.insert(uri.as_str().to_string(), doc);
            vec![out]
        }
        Err(why) => vec![show_error(format!(
            "edit of `{}` refused, the document is unchanged: {why}",
            uri.as_str()
        ))],
    }
}

fn recheck_all(world: &mut World) -> Vec<Message> {
    let uris: Vec<String> = world.docs.keys().cloned().collect();
    let mut out = Vec::new();
    for u in uris {
        let Some(old) = world.docs.get(&u) else {
            continue;
        };
        let doc = world.analyse(&u, old.text.clone(), old.version);
        if let Ok(uri) = u.parse::<lt::Uri>() {
            out.push(publish(&doc, &uri));
        }
        world.docs.insert(u, doc);
    }
    out
}
