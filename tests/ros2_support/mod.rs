//! Shared helpers of the ROS 2 network tests: run a test inside its own network namespace
//! (`unshare -n`, loopback only), bounded in time, a small robot peer built on ros2-client, and
//! the child processes (`imp sim-serve`, `imp run`, the Python peers) waited for, signalled and
//! stopped.
#![allow(dead_code)]

use std::process::{Child, Command, Output, Stdio};
use std::time::{Duration, Instant};

const CHILD_ENV: &str = "IMP_ROS2_NETNS_CHILD";

/// Serialises the namespaced children of one test binary.
static NETNS_LOCK: std::sync::Mutex<()> = std::sync::Mutex::new(());

/// Whether `unshare -n` with `ip link set lo up` works here (root on Linux).
fn netns_available() -> bool {
    Command::new("unshare")
        .args(["-n", "sh", "-c", "ip link set lo up"])
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .status()
        .map(|s| s.success())
        .unwrap_or(false)
}

/// Runs the calling test (`name`, as given to the test harness) again inside a fresh network
/// namespace with only `lo` up, killed after `timeout`. Returns `true` in the parent, which must
/// then return at once (the child's outcome has been asserted); returns `false` in the child,
/// or when namespaces are unavailable (then the test runs here, DDS bound to 127.0.0.1 by the
/// bridge's `loopback_only`).
pub fn reexec_in_netns(name: &str, timeout: Duration) -> bool {
    reexec_in_netns_args(name, timeout, &[])
}

/// [`reexec_in_netns`] with more test-harness arguments for the child (`--ignored` for an
/// ignored measurement).
pub fn reexec_in_netns_args(name: &str, timeout: Duration, extra: &[&str]) -> bool {
    if std::env::var_os(CHILD_ENV).is_some() {
        return false;
    }
    if !netns_available() {
        eprintln!(
            "note: `unshare -n` is not available; running `{name}` in this namespace with DDS bound to 127.0.0.1"
        );
        return false;
    }
    // One namespaced child at a time: the timed tests (1 kHz loops compared against the
    // simulator) must not compete with each other for the two cores.
    let _one_at_a_time = NETNS_LOCK.lock().unwrap_or_else(|e| e.into_inner());
    let exe = std::env::current_exe().expect("test executable path");
    let mut child = Command::new("unshare")
        .args(["-n", "sh", "-c", "ip link set lo up && exec \"$@\"", "sh"])
        .arg(exe)
        .args([name, "--exact", "--nocapture", "--test-threads=1"])
        .args(extra)
        .env(CHILD_ENV, "1")
        .stdout(Stdio::piped())
        .spawn()
        .expect("spawn the test inside unshare -n");
    let mut stdout = child.stdout.take().expect("child stdout");
    let reader = std::thread::spawn(move || {
        let mut s = String::new();
        let _ = std::io::Read::read_to_string(&mut stdout, &mut s);
        s
    });
    let deadline = Instant::now() + timeout;
    let status = loop {
        if let Some(status) = child.try_wait().expect("wait for the namespaced test") {
            break status;
        }
        if Instant::now() >= deadline {
            let _ = child.kill();
            let _ = child.wait();
            panic!("`{name}` did not finish within {timeout:?} inside its network namespace");
        }
        std::thread::sleep(Duration::from_millis(20));
    };
    let out = reader.join().unwrap_or_default();
    print!("{out}");
    assert!(
        status.success(),
        "`{name}` failed inside its network namespace: {status}"
    );
    // Guard against a filter that matched nothing (a renamed test would pass vacuously).
    assert!(
        out.contains("test result: ok. 1 passed"),
        "`{name}` did not run inside its network namespace"
    );
    true
}

/// The Python interpreter of the project venv (`$IMP_PYTHON` or `.venv/bin/python`), with
/// `cyclonedds` importable; panics with the fix when it is missing.
pub fn python_with_cyclonedds() -> std::path::PathBuf {
    let py = std::env::var_os("IMP_PYTHON")
        .map(std::path::PathBuf::from)
        .unwrap_or_else(|| {
            std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join(".venv/bin/python")
        });
    let ok = Command::new(&py)
        .args(["-c", "import cyclonedds.domain, cyclonedds.idl"])
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .status()
        .map(|s| s.success())
        .unwrap_or(false);
    assert!(
        ok,
        "{} cannot import cyclonedds: run `bash scripts/setup.sh` to create the project venv",
        py.display()
    );
    py
}

/// Path of a Python peer under `tests/peers/`.
pub fn peer_script(name: &str) -> std::path::PathBuf {
    std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/peers")
        .join(name)
}

/// Joint names `j0..j{n-1}`.
pub fn joint_names(n: usize) -> Vec<String> {
    (0..n).map(|i| format!("j{i}")).collect()
}

/// Waits until `cond` holds or `timeout` passes; returns whether it held.
pub fn wait_until(timeout: Duration, mut cond: impl FnMut() -> bool) -> bool {
    let deadline = Instant::now() + timeout;
    while Instant::now() < deadline {
        if cond() {
            return true;
        }
        std::thread::sleep(Duration::from_millis(10));
    }
    cond()
}

/// Sleeps until `deadline` (a 1 kHz loop's next tick); returns whether the tick was late.
pub fn sleep_until(deadline: Instant) -> bool {
    let now = Instant::now();
    if now >= deadline {
        return true;
    }
    std::thread::sleep(deadline - now);
    false
}

/// Waits for `child` at most `timeout` (killing it after, and failing with its stderr),
/// returning its output.
pub fn wait_bounded(mut child: Child, timeout: Duration, what: &str) -> Output {
    let deadline = Instant::now() + timeout;
    while child.try_wait().expect("wait").is_none() {
        if Instant::now() >= deadline {
            let _ = child.kill();
            let out = child.wait_with_output().expect("output");
            panic!(
                "{what} did not finish within {timeout:?}: {}",
                String::from_utf8_lossy(&out.stderr)
            );
        }
        std::thread::sleep(Duration::from_millis(20));
    }
    child.wait_with_output().expect("output")
}

/// Sends `sig` (such as `-INT`) to `child` with `kill`.
pub fn signal(child: &Child, sig: &str) {
    let sent = Command::new("kill")
        .args([sig, &child.id().to_string()])
        .status();
    assert!(
        sent.is_ok_and(|s| s.success()),
        "cannot signal {}",
        child.id()
    );
}

/// Stops `child` with SIGINT (sim-serve then writes its counters), waits for it at most 20 s
/// and checks that it exited successfully.
pub fn stop_with_sigint(child: Child, what: &str) -> Output {
    signal(&child, "-INT");
    let out = wait_bounded(child, Duration::from_secs(20), what);
    assert!(out.status.success(), "{what} failed: {:?}", out.status);
    out
}

/// A process's stderr as text.
pub fn stderr_of(out: &Output) -> String {
    String::from_utf8_lossy(&out.stderr).to_string()
}

/// cyclone_peer.py `inputs` on `domain`, publishing `plan` (a script's inputs: see its
/// docstring), its stdout and stderr piped.
pub fn start_inputs_peer(domain: u16, plan: &serde_json::Value) -> Child {
    Command::new(python_with_cyclonedds())
        .arg(peer_script("cyclone_peer.py"))
        .args(["inputs", "--domain", &domain.to_string()])
        .arg("--plan")
        .arg(plan.to_string())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("start cyclone_peer.py inputs")
}
