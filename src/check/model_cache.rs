//! A cache of loaded robot models, keyed by URDF path and checked against the file's
//! modification time and size, so that a long-lived client (the language server) reads a URDF
//! once and again only when the file changes.

use crate::diagnostics::Diagnostic;
use crate::model::Model;
use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::sync::{Arc, Mutex};
use std::time::SystemTime;

/// Loaded models by path; cloning the cache shares it.
#[derive(Clone, Debug, Default)]
pub struct ModelCache {
    inner: Arc<Mutex<HashMap<PathBuf, Entry>>>,
    loads: Arc<Mutex<usize>>,
}

#[derive(Debug)]
struct Entry {
    stamp: (Option<SystemTime>, u64),
    model: Model,
}

fn stamp(path: &Path) -> Option<(Option<SystemTime>, u64)> {
    let m = std::fs::metadata(path).ok()?;
    Some((m.modified().ok(), m.len()))
}

impl ModelCache {
    /// The model in `path`: the cached one while the file is unchanged, else `load()`'s.
    pub fn get_or_load(
        &self,
        path: &Path,
        load: impl FnOnce() -> Result<Model, Diagnostic>,
    ) -> Result<Model, Diagnostic> {
        let now = stamp(path);
        if let (Some(now), Ok(map)) = (now, self.inner.lock())
            && let Some(e) = map.get(path)
            && e.stamp == now
        {
            return Ok(e.model.clone());
        }
        let model = load()?;
        if let Ok(mut n) = self.loads.lock() {
            *n += 1;
        }
        if let (Some(now), Ok(mut map)) = (now, self.inner.lock()) {
            map.insert(
                path.to_path_buf(),
                Entry {
                    stamp: now,
                    model: model.clone(),
                },
            );
        }
        Ok(model)
    }

    /// How many times a URDF was read (for tests of the cache).
    pub fn loads(&self) -> usize {
        self.loads.lock().map_or(0, |n| *n)
    }
}
