//! Criterion bench (b): one full control tick of the shoeshine composition on Baxter — joint kinematics, both arms' chain poses and LOCAL_WORLD_ALIGNED Jacobians, per-arm Cartesian (6×6 gains) and joint elements, the 40 N/m two-hand spring, and saturation on the sums. Bench (a) lives in `benches/model.rs`.

#[path = "../tests/control_support/mod.rs"]
mod control_support;

use criterion::{Criterion, criterion_group, criterion_main};
use std::hint::black_box;

fn bench_shoeshine_tick(c: &mut Criterion) {
    let mut s = control_support::shoeshine();
    s.tick();
    let mut k = 0usize;
    c.bench_function("b_shoeshine_tick", |b| {
        b.iter(|| {
            k = (k + 1) % 64;
            // Vary the state so nothing is cached between iterations.
            s.cdata.q[1] += if k < 32 { 1e-5 } else { -1e-5 };
            s.cdata.qdot[2] = 1e-3 * k as f64;
            black_box(s.tick());
            black_box(&s.cdata.tau);
        })
    });
}

criterion_group!(benches, bench_shoeshine_tick);
criterion_main!(benches);
