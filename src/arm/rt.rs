//! Real-time scheduling for the thread that runs the control loop (the vendors' drivers ask for
//! the same: SCHED_FIFO, see the Elite CS SDK's servoj guide). Best effort: without the
//! privilege the thread stays on the normal scheduler and the caller is told why.

/// Puts the calling thread on SCHED_FIFO at `priority` (1..99). Linux only; elsewhere, or
/// without CAP_SYS_NICE, returns why it did not.
pub fn make_current_thread_realtime(priority: i32) -> Result<(), String> {
    #[cfg(target_os = "linux")]
    {
        let param = libc::sched_param { sched_priority: priority.clamp(1, 99) };
        // SAFETY: sched_setscheduler reads `param` only; pid 0 is the calling thread.
        let rc = unsafe { libc::sched_setscheduler(0, libc::SCHED_FIFO, &param) };
        if rc == 0 { Ok(()) } else { Err(std::io::Error::last_os_error().to_string()) }
    }
    #[cfg(not(target_os = "linux"))]
    {
        let _ = priority;
        Err("real-time scheduling is only implemented on Linux".into())
    }
}
