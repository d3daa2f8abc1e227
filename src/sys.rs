//! The operating-system calls luz makes through libc, each behind a safe function, so that
//! `unsafe` stays out of the modules that use them.

use std::os::unix::process::CommandExt;
use std::process::{Child, Command};

/// Sends SIGTERM to a child that has not been reaped yet (so its pid is still its own).
pub fn terminate(child: &Child) {
    // SAFETY: kill(2) takes any pid and signal; the child is unreaped, so the pid is not reused.
    unsafe { libc::kill(child.id() as i32, libc::SIGTERM) };
}

/// Makes the child started by `cmd` run under RLIMIT_AS = `memory_bytes` and, when given,
/// RLIMIT_CPU = `cpu_seconds` (soft; hard 5 s later, so SIGXCPU comes before SIGKILL).
pub fn limit_child(cmd: &mut Command, cpu_seconds: Option<u64>, memory_bytes: u64) {
    let hook = move || {
        if let Some(cpu) = cpu_seconds {
            let cpu = libc::rlimit {
                rlim_cur: cpu,
                rlim_max: cpu + 5,
            };
            // SAFETY: setrlimit is async-signal-safe and reads a valid local struct.
            unsafe { libc::setrlimit(libc::RLIMIT_CPU, &cpu) };
        }
        let mem = libc::rlimit {
            rlim_cur: memory_bytes,
            rlim_max: memory_bytes,
        };
        // SAFETY: as above.
        unsafe { libc::setrlimit(libc::RLIMIT_AS, &mem) };
        Ok(())
    };
    // SAFETY: the hook runs in the child between fork and exec; it allocates nothing and only
    // calls setrlimit, which is async-signal-safe.
    unsafe { cmd.pre_exec(hook) };
}

/// User + system CPU seconds of this process so far (0 if the call fails).
pub fn process_cpu_seconds() -> f64 {
    let mut u = std::mem::MaybeUninit::<libc::rusage>::zeroed();
    // SAFETY: getrusage writes one rusage struct through a valid pointer.
    let rc = unsafe { libc::getrusage(libc::RUSAGE_SELF, u.as_mut_ptr()) };
    if rc != 0 {
        return 0.0;
    }
    // SAFETY: initialised by the successful call above.
    let u = unsafe { u.assume_init() };
    let tv = |t: libc::timeval| t.tv_sec as f64 + t.tv_usec as f64 * 1e-6;
    tv(u.ru_utime) + tv(u.ru_stime)
}
