//! Re-checking an edited script as the language server does on every keystroke (issue 15):
//! `tasks/shoeshine.imp` parsed and checked with its model already in the connection's cache.
//! Target: under 20 ms; measured 5.6 ms (criterion's mean, 5.35-5.92 ms) with
//! `cargo bench --bench lsp --no-default-features` on this 2-core machine shared with other
//! builds, 61 ms in the unoptimised dev profile. Needs `source scripts/env.sh` so that the
//! Baxter URDF resolves.

use criterion::{Criterion, criterion_group, criterion_main};
use imp::check::model_cache::ModelCache;
use imp::check::{CheckOptions, check_with};
use imp::model::resolve::PackagePath;
use std::hint::black_box;
use std::path::Path;

fn recheck(c: &mut Criterion) {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let path = root.join("tasks/shoeshine.imp");
    let text = std::fs::read_to_string(&path).expect("tasks/shoeshine.imp");
    let cache = ModelCache::default();
    let opts = CheckOptions {
        file_name: path.display().to_string(),
        packages: PackagePath::from_env(),
        base_dir: Some(root.join("tasks")),
        models: Some(cache.clone()),
        ..CheckOptions::default()
    };
    let first = check_with(&text, &opts);
    assert!(
        first.model.is_some(),
        "the Baxter URDF did not resolve; `source scripts/env.sh` first: {:#?}",
        first.diagnostics
    );
    c.bench_function("lsp_recheck_shoeshine_model_cached", |b| {
        b.iter(|| {
            let r = check_with(black_box(&text), &opts);
            let ast = imp::syntax::parse(black_box(&text));
            (r.diagnostics.len(), ast.0.items.len())
        })
    });
    assert_eq!(cache.loads(), 1, "the URDF was read again");
}

criterion_group!(benches, recheck);
criterion_main!(benches);
