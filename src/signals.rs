//! SIGINT and SIGTERM: the first one stops the render at the end of the current pass (its
//! work is written as after Ctrl-C, exit 3); a second one quits at once with 128 + its number
//! (130 for SIGINT, 143 for SIGTERM). Batch schedulers (Slurm, Kubernetes, HTCondor) send
//! SIGTERM on preemption, so SIGTERM must save exactly like the first Ctrl-C.

use std::sync::OnceLock;

use luz::render::Cancel;

/// The token the handler sets: the one the render's settings hold.
static TOKEN: OnceLock<Cancel> = OnceLock::new();

extern "C" fn on_signal(sig: libc::c_int) {
    // Only async-signal-safe calls here: atomics, write(2) and _exit(2). The token is set
    // before the handler is installed, so `get` is one atomic load.
    let already = TOKEN.get().is_none_or(Cancel::cancel);
    if already {
        // SAFETY: _exit is async-signal-safe and takes any status.
        unsafe { libc::_exit(128 + sig) };
    }
    let msg: &[u8] = if sig == libc::SIGTERM {
        b"\nluz: terminated: finishing the current pass and saving (send again to quit)\n"
    } else {
        b"\nluz: interrupted: finishing the current pass (Ctrl-C again to quit)\n"
    };
    // SAFETY: write(2) is async-signal-safe; msg is a valid static buffer of that length.
    unsafe { libc::write(2, msg.as_ptr().cast(), msg.len()) };
}

/// Installs the handler for SIGINT and SIGTERM, which sets `token` (the first call's token
/// stays the one set).
pub fn install(token: &Cancel) -> std::io::Result<()> {
    let _ = TOKEN.set(token.clone());
    for sig in [libc::SIGINT, libc::SIGTERM] {
        // SAFETY: a zeroed sigaction is a valid starting value; the handler is an
        // `extern "C" fn(c_int)` that only makes async-signal-safe calls; the mask is
        // initialised by sigemptyset before use.
        let rc = unsafe {
            let mut sa: libc::sigaction = std::mem::zeroed();
            sa.sa_sigaction = on_signal as extern "C" fn(libc::c_int) as usize;
            sa.sa_flags = libc::SA_RESTART;
            libc::sigemptyset(&mut sa.sa_mask);
            libc::sigaction(sig, &sa, std::ptr::null_mut())
        };
        if rc != 0 {
            return Err(std::io::Error::last_os_error());
        }
    }
    Ok(())
}
