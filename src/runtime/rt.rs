//! Real-time settings for the thread that ticks, on request: a SCHED_FIFO priority with all
//! memory locked and the stack prefaulted (`--rt-priority N`), and a CPU pin (`--cpu K`).
//! Without permission, the error says how to grant it.

use crate::diagnostics::Diagnostic;

/// What `imp run` was asked for.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct RtRequest {
    /// SCHED_FIFO priority, 1 to 99.
    pub priority: Option<i32>,
    /// The CPU to pin the thread to.
    pub cpu: Option<usize>,
}

/// The code of every real-time setup error.
pub const RT_SETUP: &str = "imp::rt-setup";

fn err(message: String, help: &str) -> Diagnostic {
    Diagnostic::error(RT_SETUP, message).with_help(help.to_string())
}

/// Stack prefaulted before the loop starts, so that a tick does not fault in a new page.
const PREFAULT_STACK: usize = 256 * 1024;

#[inline(never)]
fn prefault_stack() {
    let mut buf = [0u8; PREFAULT_STACK];
    // Touch every page; black_box keeps the writes.
    for i in (0..PREFAULT_STACK).step_by(4096) {
        buf[i] = 1;
    }
    std::hint::black_box(&mut buf);
}

/// Applies `req` to the calling thread. Call it on the thread that will tick, before the loop.
#[cfg(target_os = "linux")]
pub fn apply(req: &RtRequest) -> Result<(), Diagnostic> {
    if let Some(cpu) = req.cpu {
        // SAFETY: a zeroed cpu_set_t is an empty set; CPU_SET stays within it for cpu < CPU_SETSIZE.
        let n = std::thread::available_parallelism().map_or(1, |n| n.get());
        if cpu >= n || cpu >= libc::CPU_SETSIZE as usize {
            return Err(err(
                format!("--cpu {cpu}: this machine has CPUs 0 to {}", n - 1),
                "pick a CPU the machine has (see `nproc`)",
            ));
        }
        let rc = unsafe {
            let mut set: libc::cpu_set_t = std::mem::zeroed();
            libc::CPU_SET(cpu, &mut set);
            libc::sched_setaffinity(0, std::mem::size_of::<libc::cpu_set_t>(), &set)
        };
        if rc != 0 {
            let e = std::io::Error::last_os_error();
            return Err(err(
                format!("cannot pin the control loop to CPU {cpu}: {e}"),
                "the CPU may be outside this process's cpuset (a container's --cpuset-cpus)",
            ));
        }
    }
    let Some(priority) = req.priority else {
        return Ok(());
    };
    if !(1..=99).contains(&priority) {
        return Err(err(
            format!("--rt-priority {priority}: SCHED_FIFO priorities are 1 to 99"),
            "use, e.g., --rt-priority 80 (below the kernel's own threads at 99)",
        ));
    }
    // SAFETY: plain syscalls on this process and thread with valid arguments.
    if unsafe { libc::mlockall(libc::MCL_CURRENT | libc::MCL_FUTURE) } != 0 {
        let e = std::io::Error::last_os_error();
        return Err(err(
            format!("cannot lock the run's memory (mlockall): {e}"),
            "allow locked memory: `ulimit -l unlimited`, a `memlock` line in /etc/security/limits.conf for your user, or CAP_IPC_LOCK (`sudo setcap cap_ipc_lock,cap_sys_nice+ep $(which imp)`)",
        ));
    }
    prefault_stack();
    let param = libc::sched_param {
        sched_priority: priority,
    };
    // SAFETY: param is a valid sched_param for SCHED_FIFO.
    if unsafe { libc::sched_setscheduler(0, libc::SCHED_FIFO, &param) } != 0 {
        let e = std::io::Error::last_os_error();
        return Err(err(
            format!("cannot run the control loop at SCHED_FIFO priority {priority}: {e}"),
            "allow real-time priority: `ulimit -r 99`, an `rtprio` line in /etc/security/limits.conf for your user (e.g. `@realtime - rtprio 99`), or CAP_SYS_NICE (`sudo setcap cap_sys_nice+ep $(which imp)`; in a container, --cap-add SYS_NICE)",
        ));
    }
    Ok(())
}

/// Real-time scheduling is Linux's here.
#[cfg(not(target_os = "linux"))]
pub fn apply(req: &RtRequest) -> Result<(), Diagnostic> {
    if req.priority.is_some() || req.cpu.is_some() {
        return Err(err(
            "--rt-priority and --cpu are supported on Linux only".into(),
            "run without them",
        ));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bad_requests_are_errors_with_a_help_line() {
        let d = apply(&RtRequest {
            priority: Some(120),
            cpu: None,
        })
        .unwrap_err();
        assert_eq!(d.code, RT_SETUP);
        assert!(d.help.is_some());
        let d = apply(&RtRequest {
            priority: None,
            cpu: Some(100_000),
        })
        .unwrap_err();
        assert!(d.message.contains("CPUs 0 to"), "{}", d.message);
        assert!(apply(&RtRequest::default()).is_ok());
    }
}
