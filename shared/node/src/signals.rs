//! SIGINT/SIGTERM handling: set a flag and wake the event loop through an eventfd, so a node
//! drops its shared-memory ports on the way out (the default exit path would skip that).

use std::sync::atomic::{AtomicBool, AtomicI32, Ordering};

static STOP: AtomicBool = AtomicBool::new(false);
static WAKE_FD: AtomicI32 = AtomicI32::new(-1);
static EXTERNAL: AtomicBool = AtomicBool::new(false);

extern "C" fn on_signal(_: libc::c_int) {
    STOP.store(true, Ordering::SeqCst);
    wake();
}

/// Installs the handlers once and returns the wake-up eventfd the event loop polls.
pub fn install() -> i32 {
    let fd = WAKE_FD.load(Ordering::SeqCst);
    if fd >= 0 {
        return fd;
    }
    // SAFETY: eventfd has no memory-safety preconditions; a failure returns -1, handled below.
    let fd = unsafe { libc::eventfd(0, libc::EFD_NONBLOCK | libc::EFD_CLOEXEC) };
    WAKE_FD.store(fd, Ordering::SeqCst);
    on_termination(on_signal);
    fd
}

/// Routes SIGINT and SIGTERM to `handler`, which must be async-signal-safe (touch atomics,
/// call write(2)); used by nodes and by the launcher.
pub fn on_termination(handler: extern "C" fn(libc::c_int)) {
    // SAFETY: sigaction with a zeroed, then filled action struct; the handler's safety is the
    // caller's contract above.
    unsafe {
        let mut action: libc::sigaction = std::mem::zeroed();
        action.sa_sigaction = handler as *const () as usize;
        libc::sigemptyset(&mut action.sa_mask);
        libc::sigaction(libc::SIGINT, &action, std::ptr::null_mut());
        libc::sigaction(libc::SIGTERM, &action, std::ptr::null_mut());
    }
}

/// Wakes the event loop (from a signal handler or another thread).
pub fn wake() {
    let fd = WAKE_FD.load(Ordering::SeqCst);
    if fd >= 0 {
        let one: u64 = 1;
        // SAFETY: writes 8 bytes from a live local to an eventfd we own.
        unsafe { libc::write(fd, &one as *const u64 as *const libc::c_void, 8) };
    }
}

/// Resets the eventfd counter after a wake-up was seen.
pub fn clear() {
    let fd = WAKE_FD.load(Ordering::SeqCst);
    if fd >= 0 {
        let mut v: u64 = 0;
        // SAFETY: reads 8 bytes into a live local from a non-blocking eventfd we own.
        unsafe { libc::read(fd, &mut v as *mut u64 as *mut libc::c_void, 8) };
    }
}

/// Wakes the event loop on behalf of another thread that has work for the node (a network
/// callback): `recv_timeout` returns early once.
pub fn wake_external() {
    EXTERNAL.store(true, Ordering::SeqCst);
    wake();
}

/// Whether [`wake_external`] was called since the last check.
pub fn take_external() -> bool {
    EXTERNAL.swap(false, Ordering::SeqCst)
}

/// Whether SIGINT or SIGTERM arrived (or [`request_stop`] was called).
pub fn stop_requested() -> bool {
    STOP.load(Ordering::SeqCst)
}

/// Asks the event loop to end as if a signal had arrived.
pub fn request_stop() {
    STOP.store(true, Ordering::SeqCst);
    wake();
}
