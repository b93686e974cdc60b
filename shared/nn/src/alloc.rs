//! The C allocator told to keep freed memory. Every operation of burn's CPU backend returns a
//! new tensor, many of them larger than glibc's threshold (128 KiB at first) for serving an
//! allocation with its own `mmap`: such a buffer goes back to the kernel when it is freed, and
//! the next one of its size comes as fresh pages, each a page fault and a zeroing. A model's
//! frame allocates the same sizes over and over, so kept memory is reused instead. Measured on
//! the small policy, one thread: 8.9-10.2 ms to 6.3-6.4 ms a frame (docs/performance.md,
//! section 10). Costs the process its peak working set as resident memory, which a model
//! node reaches on its first frame anyway.

/// Serves allocations of up to 32 MiB (glibc's largest setting) from the heap and returns a
/// heap's free top to the kernel only beyond 1 GiB. Call once, early, in a process that runs
/// models; a no-op where the C library is not glibc.
pub fn keep_freed_memory() {
    #[cfg(all(target_os = "linux", target_env = "gnu"))]
    {
        // SAFETY: mallopt only changes the allocator's thresholds; any value is valid for
        // these two parameters, and it is called before the model's threads start.
        unsafe {
            libc::mallopt(libc::M_MMAP_THRESHOLD, 32 << 20);
            libc::mallopt(libc::M_TRIM_THRESHOLD, 1 << 30);
        }
    }
}
