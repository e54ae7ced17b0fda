//! Criterion: one control tick of tasks/panda_wipe.imp through the C ABI (`imp_controller_tick`: the checks, the in-use flag, the panic guard and the trace ring) beside the same tick as Rust calls it (`runtime::run::Session::tick` on a `HostBackend`, with the same trace row every 10th tick). docs/measurements.md gives the ratio.
//!
//! The ABI is compiled into this bench from libimp's sources (a cdylib has no Rust interface to
//! link); the call is the same `extern "C"` function the shared library exports.
#![allow(dead_code, unused_imports)]

#[path = "../src/lib.rs"]
mod abi;

use criterion::{Criterion, criterion_group, criterion_main};
use imp_core::pipeline::{LoadOptions, load};
use imp_core::runtime::host::HostBackend;
use imp_core::runtime::run::{RunOptions, Session};
use std::ffi::{CString, c_char};
use std::hint::black_box;
use std::path::Path;

const JOINTS: [&str; 7] = [
    "panda_joint1",
    "panda_joint2",
    "panda_joint3",
    "panda_joint4",
    "panda_joint5",
    "panda_joint6",
    "panda_joint7",
];
const READY: [f64; 7] = [0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785];
/// The task time between iterations: small, so that every iteration is in the approach phase
/// (a moving reference), however many criterion runs.
const DT: f64 = 1e-8;

fn script() -> std::path::PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../tasks/panda_wipe.imp")
}

/// The state of iteration `k`: varied, so that nothing is cached between iterations.
fn state(k: u64, q: &mut [f64; 7], qd: &mut [f64; 7]) {
    let s = (k % 64) as f64;
    *q = READY;
    q[1] += 1e-5 * s;
    qd[2] = 1e-3 * s;
}

fn bench_rust(c: &mut Criterion) {
    let loaded = load(&script(), &LoadOptions::default()).expect("panda_wipe loads");
    let opts = RunOptions::default();
    let mut backend = HostBackend::new(JOINTS.iter().map(|s| s.to_string()).collect());
    let mut session =
        Session::new(&loaded.schedule, &loaded.model, &mut backend, &opts).expect("session");
    let (mut q, mut qd, mut tau) = ([0.0; 7], [0.0; 7], [0.0; 7]);
    let w = [0.0, 0.0, 1.0, 0.0, 0.0, 0.0];
    let mut k = 0u64;
    c.bench_function("panda_wipe_tick_rust", |b| {
        b.iter(|| {
            state(k, &mut q, &mut qd);
            let t = k as f64 * DT;
            backend.set_state(t, &q, &qd);
            backend.set_wrenches(Some(&w));
            let flow = session.tick(&mut backend, t).expect("tick");
            backend.torques(&mut tau);
            // The trace row the ABI puts in its ring every 10th tick (`imp run` writes it).
            if k.is_multiple_of(10) {
                black_box(session.trace_row());
            }
            k += 1;
            let _ = black_box((flow, &tau));
        })
    });
    assert!(!session.safe_stop(), "the Rust tick ran into a safe stop");
}

fn bench_abi(c: &mut Criterion) {
    let path = CString::new(script().to_str().unwrap()).unwrap();
    let names: Vec<CString> = JOINTS.iter().map(|s| CString::new(*s).unwrap()).collect();
    let ptrs: Vec<*const c_char> = names.iter().map(|s| s.as_ptr()).collect();
    let (mut program, mut ctrl) = (std::ptr::null_mut(), std::ptr::null_mut());
    unsafe {
        assert_eq!(
            abi::imp_program_load(path.as_ptr(), std::ptr::null(), &mut program),
            0
        );
        assert_eq!(
            abi::imp_controller_new(program, ptrs.as_ptr(), 7, &mut ctrl),
            0
        );
        assert_eq!(abi::imp_controller_start(ctrl, 0.0, READY.as_ptr(), 7), 0);
    }
    let (mut q, mut qd, mut tau) = ([0.0; 7], [0.0; 7], [0.0; 7]);
    let w = [0.0, 0.0, 1.0, 0.0, 0.0, 0.0];
    let mut buf = vec![0 as c_char; 1 << 20];
    let mut written = 0;
    let mut k = 0u64;
    c.bench_function("panda_wipe_tick_c_abi", |b| {
        b.iter(|| {
            state(k, &mut q, &mut qd);
            let mut phase = 0;
            let status = unsafe {
                abi::imp_controller_tick(
                    ctrl,
                    k as f64 * DT,
                    q.as_ptr(),
                    qd.as_ptr(),
                    7,
                    w.as_ptr(),
                    1,
                    tau.as_mut_ptr(),
                    &mut phase,
                )
            };
            assert_eq!(status, abi::IMP_RUNNING);
            k += 1;
            // The host drains the ring off the real-time thread; here, every 1000 ticks.
            if k.is_multiple_of(1000) {
                unsafe {
                    abi::imp_controller_drain_trace(ctrl, buf.as_mut_ptr(), buf.len(), &mut written)
                };
            }
            black_box(&tau);
        })
    });
    unsafe {
        abi::imp_controller_free(ctrl);
        abi::imp_program_free(program);
    }
}

criterion_group!(benches, bench_rust, bench_abi);
criterion_main!(benches);
