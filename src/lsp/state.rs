//! The server's state: the open documents, each with its text, line index, syntax tree and
//! check result, and the model cache shared by all of them for the connection.

use super::text::LineIndex;
use crate::check::model_cache::ModelCache;
use crate::check::{CheckOptions, CheckResult, check_with};
use crate::model::resolve::PackagePath;
use crate::syntax::Ast;
use std::collections::HashMap;
use std::path::PathBuf;

/// One open document, analysed.
pub struct Doc {
    pub text: String,
    pub version: i32,
    pub index: LineIndex,
    pub ast: Ast,
    pub check: CheckResult,
}

/// Everything the server keeps between messages.
#[derive(Default)]
pub struct World {
    pub docs: HashMap<String, Doc>,
    pub models: ModelCache,
    pub packages: PackagePath,
}

impl World {
    pub fn new() -> Self {
        World {
            packages: PackagePath::from_env(),
            ..World::default()
        }
    }

    /// Parses and checks `text` as the document `uri`.
    pub fn analyse(&self, uri: &str, text: String, version: i32) -> Doc {
        let path = file_path(uri);
        let opts = CheckOptions {
            file_name: path
                .as_ref()
                .map_or_else(|| uri.to_string(), |p| p.display().to_string()),
            urdf_override: None,
            packages: self.packages.clone(),
            base_dir: path.as_ref().and_then(|p| p.parent().map(PathBuf::from)),
            models: Some(self.models.clone()),
            xacro_args: Vec::new(),
            params: Vec::new(),
        };
        let check = check_with(&text, &opts);
        let (ast, _) = crate::syntax::parse(&text);
        Doc {
            index: LineIndex::new(&text),
            text,
            version,
            ast,
            check,
        }
    }
}

/// The local path of a `file://` URI (percent-decoded), if it is one.
pub fn file_path(uri: &str) -> Option<PathBuf> {
    let rest = uri.strip_prefix("file://")?;
    let path = rest.find('/').map(|i| &rest[i..])?;
    let bytes = path.as_bytes();
    let mut out = Vec::with_capacity(bytes.len());
    let mut i = 0;
    while i < bytes.len() {
        if bytes[i] == b'%'
            && let Some(h) = path.get(i + 1..i + 3)
            && let Ok(b) = u8::from_str_radix(h, 16)
        {
            out.push(b);
            i += 3;
            continue;
        }
        out.push(bytes[i]);
        i += 1;
    }
    String::from_utf8(out).ok().map(PathBuf::from)
}
