//! The C ABI called from Rust through its extern functions: bad input of every kind, tick order, two threads, the allocation-free tick, and the committed header.

use super::*;
use std::ffi::CStr;
use std::path::{Path, PathBuf};
use std::ptr::{null, null_mut};

#[path = "../../tests/support/counting_alloc.rs"]
mod counting_alloc;

const ARM: [&CStr; 7] = [
    c"panda_joint1",
    c"panda_joint2",
    c"panda_joint3",
    c"panda_joint4",
    c"panda_joint5",
    c"panda_joint6",
    c"panda_joint7",
];
const READY: [f64; 7] = [0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785];

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("..")
}

fn last_error() -> String {
    // SAFETY: imp_last_error never returns null.
    unsafe { CStr::from_ptr(imp_last_error()) }
        .to_string_lossy()
        .into_owned()
}

fn cpath(p: &Path) -> CString {
    CString::new(p.to_str().unwrap()).unwrap()
}

/// Loads `path` (with `urdf`, if given): the status and the program.
fn load(path: &Path, urdf: Option<&Path>) -> (ImpStatus, *mut ImpProgram) {
    let mut program = null_mut();
    unsafe {
        let opts = imp_options_new();
        if let Some(u) = urdf {
            assert_eq!(imp_options_set_urdf(opts, cpath(u).as_ptr()), IMP_OK);
        }
        let status = imp_program_load(cpath(path).as_ptr(), opts, &mut program);
        imp_options_free(opts);
        (status, program)
    }
}

/// A script in a temporary file, named after the test.
fn script(name: &str, text: &str) -> PathBuf {
    let path = std::env::temp_dir().join(format!("libimp-{}-{name}.imp", std::process::id()));
    std::fs::write(&path, text).unwrap();
    path
}

/// A Panda that holds its start pose for `secs`.
fn hold_script(name: &str, secs: f64) -> PathBuf {
    script(
        name,
        &format!(
            r#"robot panda = urdf("package://example-robot-data/robots/panda_description/urdf/panda.urdf") {{
    arm hand = chain(panda_link0 -> panda_hand_tcp)
    rate 1 kHz
    start hand = [0, -0.785, 0, -2.356, 0, 1.571, 0.785] rad
}}
element hold = cartesian(hand) {{
    stiffness diag(500 N/m, 500 N/m, 500 N/m, 20 Nm/rad, 20 Nm/rad, 20 Nm/rad)
    damping diag(40 Ns/m, 40 Ns/m, 40 Ns/m, 2 Nms/rad, 2 Nms/rad, 2 Nms/rad)
    reference start
}}
probe press = tip_force(hand).z
task t {{
    phase stay for {secs} s {{ add hold }}
}}
"#
        ),
    )
}

/// The program of `path`, which must load.
fn program(path: &Path) -> *mut ImpProgram {
    let (status, program) = load(path, None);
    assert_eq!(status, IMP_OK, "{}", last_error());
    program
}

/// The program of [`hold_script`].
fn hold_program(name: &str, secs: f64) -> *mut ImpProgram {
    program(&hold_script(name, secs))
}

/// Frees a controller and its program.
fn free(ctrl: *mut ImpController, program: *mut ImpProgram) {
    unsafe {
        imp_controller_free(ctrl);
        imp_program_free(program);
    }
}

/// A started controller for the arm's seven joints.
fn controller(program: *mut ImpProgram) -> *mut ImpController {
    let names: Vec<*const c_char> = ARM.iter().map(|s| s.as_ptr()).collect();
    let mut ctrl = null_mut();
    unsafe {
        assert_eq!(
            imp_controller_new(program, names.as_ptr(), names.len(), &mut ctrl),
            IMP_OK,
            "{}",
            last_error()
        );
        assert_eq!(imp_controller_start(ctrl, 10.0, READY.as_ptr(), 7), IMP_OK);
    }
    ctrl
}

/// One tick at host time `t` at the ready pose: the status, τ and the phase.
fn tick(ctrl: *mut ImpController, t: f64, q: &[f64; 7]) -> (ImpStatus, [f64; 7], i32) {
    let qd = [0.0; 7];
    let w = [0.0, 0.0, 2.0, 0.0, 0.0, 0.0];
    let mut tau = [f64::NAN; 7];
    let mut phase = -1;
    let status = unsafe {
        imp_controller_tick(
            ctrl,
            t,
            q.as_ptr(),
            qd.as_ptr(),
            7,
            w.as_ptr(),
            1,
            tau.as_mut_ptr(),
            &mut phase,
        )
    };
    (status, tau, phase)
}

#[test]
fn header_is_current() {
    let generated = include_str!(concat!(env!("OUT_DIR"), "/imp.h"));
    let path = root().join("include/imp.h");
    if std::env::var_os("IMP_UPDATE_HEADER").is_some() {
        std::fs::write(&path, generated).unwrap();
    }
    let committed = std::fs::read_to_string(&path).unwrap_or_default();
    assert!(
        committed == generated,
        "include/imp.h is not what cbindgen makes of libimp/src: run \
         `IMP_UPDATE_HEADER=1 cargo test -p libimp header_is_current` and commit it"
    );
}

#[test]
fn a_script_that_does_not_check_is_a_load_error_with_its_diagnostics() {
    let path = script(
        "bad",
        "robot r = urdf(\"nowhere.urdf\") { arm a = chain(x -> y) }\nelement e = springy(a) {}\n",
    );
    let (status, program) = load(&path, None);
    assert_eq!(status, IMP_ERR_LOAD);
    assert!(program.is_null());
    let text = last_error();
    assert!(text.contains("imp::"), "{text}");
    let json: serde_json::Value =
        serde_json::from_str(&unsafe { CStr::from_ptr(imp_last_error_json()) }.to_string_lossy())
            .unwrap();
    let diags = json["diagnostics"].as_array().unwrap();
    assert!(
        !diags.is_empty() && diags.iter().all(|d| d["code"].is_string()),
        "{json}"
    );
}

#[test]
fn params_set_through_the_options_reach_the_program_and_bad_ones_are_load_errors() {
    let path = root().join("tasks/panda_wipe.imp");
    let with = |name: &CStr, value: &CStr| -> (ImpStatus, *mut ImpProgram) {
        let mut program = null_mut();
        unsafe {
            let opts = imp_options_new();
            assert_eq!(
                imp_options_set_param(opts, name.as_ptr(), value.as_ptr()),
                IMP_OK
            );
            let status = imp_program_load(cpath(&path).as_ptr(), opts, &mut program);
            imp_options_free(opts);
            (status, program)
        }
    };
    let (status, program) = with(c"table_z", c"12 cm");
    assert_eq!(status, IMP_OK, "{}", last_error());
    let p = unsafe { &*program };
    let table_z = p
        .shared
        .loaded
        .schedule
        .params
        .iter()
        .find(|x| x.name.node == "table_z");
    assert_eq!(table_z.map(|x| (x.value[0], x.set)), Some((0.12, true)));
    unsafe { imp_program_free(program) };
    let (status, program) = with(c"table_zz", c"12 cm");
    assert_eq!(status, IMP_ERR_LOAD);
    assert!(program.is_null());
    assert!(
        last_error().contains("imp::unknown-param"),
        "{}",
        last_error()
    );
    let (status, _) = with(c"table_z", c"12 N");
    assert_eq!(status, IMP_ERR_LOAD);
    assert!(
        unsafe { imp_options_set_param(null_mut(), c"a".as_ptr(), c"1".as_ptr()) } == IMP_ERR_NULL
    );
}

#[test]
fn a_urdf_that_does_not_load_is_a_load_error() {
    let urdf = std::env::temp_dir().join(format!("libimp-{}-bad.urdf", std::process::id()));
    std::fs::write(&urdf, "<robot name='x'><link name='a'/><joint").unwrap();
    let (status, program) = load(&root().join("tasks/panda_wipe.imp"), Some(&urdf));
    assert_eq!(status, IMP_ERR_LOAD);
    assert!(program.is_null());
    assert!(last_error().contains("imp::urdf"), "{}", last_error());
}

#[test]
fn null_pointers_are_errors() {
    unsafe {
        let mut program = null_mut();
        assert_eq!(imp_program_load(null(), null(), &mut program), IMP_ERR_NULL);
        assert_eq!(
            imp_program_load(c"x.imp".as_ptr(), null(), null_mut()),
            IMP_ERR_NULL
        );
        let mut ctrl = null_mut();
        assert_eq!(
            imp_controller_new(null(), null(), 0, &mut ctrl),
            IMP_ERR_NULL
        );
        assert_eq!(
            imp_controller_tick(
                null_mut(),
                0.0,
                null(),
                null(),
                0,
                null(),
                0,
                null_mut(),
                null_mut()
            ),
            IMP_ERR_NULL
        );
        assert_eq!(
            imp_controller_start(null_mut(), 0.0, null(), 0),
            IMP_ERR_NULL
        );
        assert!(imp_controller_phase_name(null(), 0).is_null());
        imp_controller_free(null_mut());
        imp_program_free(null_mut());
    }
}

#[test]
fn joint_names_the_arms_do_not_have_are_refused() {
    let program = hold_program("names", 0.1);
    let mut ctrl = null_mut();
    let mut unknown = ARM;
    unknown[1] = c"elbow";
    let twice: Vec<&CStr> = std::iter::once(ARM[0]).chain(ARM).collect();
    // A name the URDF does not have, an arm joint missing, a joint twice.
    let cases: [&[&CStr]; 3] = [&unknown, &ARM[..6], &twice];
    for names in cases {
        let ptrs: Vec<*const c_char> = names.iter().map(|s| s.as_ptr()).collect();
        let status = unsafe { imp_controller_new(program, ptrs.as_ptr(), ptrs.len(), &mut ctrl) };
        assert_eq!(status, IMP_ERR_JOINTS, "{names:?}");
        assert!(ctrl.is_null());
        assert!(
            last_error().contains("panda_joint7"),
            "the help lists the joints: {}",
            last_error()
        );
    }
    // The host's order is its own: reversed names bind, and τ comes back in that order.
    let reversed: Vec<*const c_char> = ARM.iter().rev().map(|s| s.as_ptr()).collect();
    let mut rev = null_mut();
    unsafe {
        assert_eq!(
            imp_controller_new(program, reversed.as_ptr(), 7, &mut rev),
            IMP_OK
        );
        let mut q = READY;
        q.reverse();
        assert_eq!(imp_controller_start(rev, 0.0, q.as_ptr(), 7), IMP_OK);
        let fwd = controller(program);
        assert_eq!(tick(fwd, 10.0, &READY).0, IMP_RUNNING);
        assert_eq!(tick(rev, 0.0, &q).0, IMP_RUNNING);
        // Off the start pose (the reference), so that the torques are not zero.
        let mut off = READY;
        off[1] += 0.05;
        let (_, tau_fwd, _) = tick(fwd, 10.001, &off);
        let mut off_rev = off;
        off_rev.reverse();
        let (_, mut tau_rev, _) = tick(rev, 0.001, &off_rev);
        tau_rev.reverse();
        assert!(tau_fwd.iter().any(|t| t.abs() > 1e-3), "{tau_fwd:?}");
        assert_eq!(tau_fwd, tau_rev);
        imp_controller_free(fwd);
        imp_controller_free(rev);
        imp_program_free(program);
    }
}

#[test]
fn wrong_lengths_non_finite_values_and_time_going_back_are_errors_that_latch_a_safe_stop() {
    let program = hold_program("lengths", 5.0);
    let mut nan_q = READY;
    nan_q[3] = f64::NAN;
    let zero = [0.0; 7];
    let inf_w = [0.0, 0.0, f64::INFINITY, 0.0, 0.0, 0.0];
    let two_arms = [0.0; 12];
    // What each bad tick passes: t, q, qd (null: none), n, the wrenches and n_arms.
    type Bad<'a> = (f64, &'a [f64; 7], *const f64, usize, &'a [f64], usize);
    let (t, z) = (10.002, zero.as_ptr());
    let cases: [(&str, ImpStatus, Bad); 6] = [
        ("n", IMP_ERR_LENGTH, (t, &READY, z, 6, &[], 0)),
        ("n_arms", IMP_ERR_LENGTH, (t, &READY, z, 7, &two_arms, 2)),
        ("NaN q", IMP_ERR_NON_FINITE, (t, &nan_q, z, 7, &[], 0)),
        (
            "inf wrench",
            IMP_ERR_NON_FINITE,
            (t, &READY, z, 7, &inf_w, 1),
        ),
        ("time back", IMP_ERR_TIME, (10.0005, &READY, z, 7, &[], 0)),
        ("null qd", IMP_ERR_NULL, (t, &READY, null(), 7, &[], 0)),
    ];
    let bad = |c, tau: &mut [f64; 7], (t, q, qd, n, w, n_arms): Bad| unsafe {
        let w = if w.is_empty() { null() } else { w.as_ptr() };
        imp_controller_tick(
            c,
            t,
            q.as_ptr(),
            qd,
            n,
            w,
            n_arms,
            tau.as_mut_ptr(),
            null_mut(),
        )
    };
    for (what, want, args) in cases {
        let ctrl = controller(program);
        assert_eq!(
            tick(ctrl, 10.0, &READY).0,
            IMP_RUNNING,
            "{what}: {}",
            last_error()
        );
        assert_eq!(tick(ctrl, 10.001, &READY).0, IMP_RUNNING, "{what}");
        let mut tau = [f64::NAN; 7];
        assert_eq!(bad(ctrl, &mut tau, args), want, "{what}");
        assert!(!last_error().is_empty());
        if what != "n" {
            assert_eq!(tau, [0.0; 7], "{what}: a refused tick writes zero torques");
        }
        // Latched: the next good tick is the safe stop's hold.
        assert_eq!(tick(ctrl, 10.003, &READY).0, IMP_SAFE_STOP, "{what}");
        let mut json = null_mut();
        unsafe {
            assert_eq!(imp_controller_summary_json(ctrl, &mut json), IMP_OK);
            let summary: serde_json::Value =
                serde_json::from_str(&CStr::from_ptr(json).to_string_lossy()).unwrap();
            imp_string_free(json);
            assert_eq!(summary["safety"]["safe_stop"], true, "{what}");
            assert!(
                summary["safety"]["reason"]
                    .as_str()
                    .unwrap()
                    .contains("host"),
                "{summary}"
            );
            imp_controller_free(ctrl);
        }
    }
    unsafe { imp_program_free(program) };
}

#[test]
fn ticks_before_start_and_after_the_end_are_order_errors() {
    let program = hold_program("order", 0.02);
    let names: Vec<*const c_char> = ARM.iter().map(|s| s.as_ptr()).collect();
    let mut ctrl = null_mut();
    unsafe {
        assert_eq!(
            imp_controller_new(program, names.as_ptr(), 7, &mut ctrl),
            IMP_OK
        );
        assert_eq!(tick(ctrl, 0.0, &READY).0, IMP_ERR_ORDER);
        assert!(last_error().contains("before"), "{}", last_error());
        assert_eq!(
            imp_controller_start(ctrl, 0.0, READY.as_ptr(), 6),
            IMP_ERR_LENGTH
        );
        assert_eq!(imp_controller_start(ctrl, 0.0, READY.as_ptr(), 7), IMP_OK);
        assert_eq!(
            imp_controller_start(ctrl, 0.0, READY.as_ptr(), 7),
            IMP_ERR_ORDER
        );
    }
    let mut k: usize = 0;
    let last = loop {
        let (status, tau, phase) = tick(ctrl, k as f64 * 1e-3, &READY);
        assert_eq!(phase, 0);
        if status != IMP_RUNNING {
            assert_eq!(tau, [0.0; 7]);
            break status;
        }
        k += 1;
        assert!(k < 100, "the 20 ms phase never ended");
    };
    assert_eq!(last, IMP_SUCCEEDED);
    assert!((20..=22).contains(&k), "ended after {k} ticks");
    assert_eq!(tick(ctrl, 1.0, &READY).0, IMP_ERR_ORDER);
    assert!(last_error().contains("after"), "{}", last_error());
    unsafe {
        let name = CStr::from_ptr(imp_controller_phase_name(ctrl, 0));
        assert_eq!(name.to_str().unwrap(), "stay");
        assert!(imp_controller_phase_name(ctrl, 1).is_null());
        // The trace: a header and a row every 10th tick, the tip force as the host gave it.
        let mut buf = vec![0 as c_char; 1 << 16];
        let mut written = 0;
        assert_eq!(
            imp_controller_drain_trace(ctrl, buf.as_mut_ptr(), buf.len(), &mut written),
            IMP_OK
        );
        let text = CStr::from_ptr(buf.as_ptr()).to_str().unwrap();
        assert_eq!(text.len(), written);
        let lines: Vec<&str> = text.lines().collect();
        assert!(
            lines[0].starts_with("t,phase,q.panda_joint1,"),
            "{}",
            lines[0]
        );
        assert_eq!(lines.len(), 1 + k.div_ceil(10), "{k} ticks: {text}");
        let col = lines[0]
            .split(',')
            .position(|c| c == "probe.press")
            .unwrap();
        assert!(
            lines
                .iter()
                .skip(1)
                .all(|l| l.split(',').nth(col) == Some("2.0")),
            "{text}"
        );
        assert!(lines[1].starts_with("0.0,stay,"));
    }
    free(ctrl, program);
}

#[test]
fn a_second_thread_gets_busy_and_racing_ticks_stay_consistent() {
    let program = hold_program("threads", 10.0);
    let ctrl = controller(program);
    // Held by another call: the tick is refused, nothing else happens.
    unsafe { &*ctrl }
        .busy
        .store(true, std::sync::atomic::Ordering::SeqCst);
    assert_eq!(tick(ctrl, 10.0, &READY).0, IMP_ERR_BUSY);
    unsafe { &*ctrl }
        .busy
        .store(false, std::sync::atomic::Ordering::SeqCst);
    // Two threads ticking at once: every call is a status or busy or a time error (the other
    // thread's tick came first), never a crash.
    let clock = std::sync::atomic::AtomicU64::new(0);
    let addr = ctrl as usize;
    std::thread::scope(|s| {
        for _ in 0..2 {
            s.spawn(|| {
                for _ in 0..2000 {
                    let k = clock.fetch_add(1, std::sync::atomic::Ordering::SeqCst);
                    let (status, _, _) =
                        tick(addr as *mut ImpController, 10.0 + k as f64 * 1e-4, &READY);
                    assert!(
                        [IMP_RUNNING, IMP_SAFE_STOP, IMP_ERR_BUSY, IMP_ERR_TIME].contains(&status),
                        "{status}"
                    );
                }
            });
        }
    });
    free(ctrl, program);
}

#[test]
fn the_counter_sees_allocations() {
    let n = counting_alloc::count_allocs(|| drop(std::hint::black_box(vec![1.0; 100])));
    assert!(n >= 1, "the counting allocator must see a Vec allocation");
}

#[test]
fn a_tick_allocates_nothing() {
    let program = self::program(&root().join("tasks/panda_wipe.imp"));
    let ctrl = controller(program);
    let mut buf = vec![0 as c_char; 1 << 20];
    let mut written = 0;
    // 4 s of ticks: the approach and into the press, with its phase change, a row every 10th
    // tick; the trace is drained (off the counted region) as a host would.
    for chunk in 0..40 {
        let n = counting_alloc::count_allocs(|| {
            for k in 0..100 {
                let t = 10.0 + (chunk * 100 + k) as f64 * 1e-3;
                let mut q = READY;
                q[0] += 1e-4 * k as f64;
                assert_eq!(tick(ctrl, t, &q).0, IMP_RUNNING);
            }
        });
        assert_eq!(
            n,
            0,
            "ticks {}..{} allocated {n} times",
            chunk * 100,
            chunk * 100 + 100
        );
        unsafe { imp_controller_drain_trace(ctrl, buf.as_mut_ptr(), buf.len(), &mut written) };
    }
    let (_, _, phase) = tick(ctrl, 14.0, &READY);
    assert_eq!(phase, 1, "the run reached the press");
    free(ctrl, program);
}
