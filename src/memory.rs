//! Giving freed memory back, for runs of days.
//!
//! A decision builds its wake pairs and batches in buffers of megabytes whose sizes follow the
//! wind. glibc's malloc serves them from the heap once the first is freed (it raises its mmap
//! threshold) and keeps the freed pages, so the resident memory of a 500-turbine controller
//! rose in steps for hours, each time the wind made a larger decision than any before.

/// Hands the heap's free pages back to the system; the session calls it after each decision,
/// once that decision's buffers are freed. A no-op where the allocator is not glibc's.
pub fn release_free_memory() {
    #[cfg(all(target_os = "linux", target_env = "gnu"))]
    // SAFETY: malloc_trim only returns free pages; it is safe to call at any time.
    unsafe {
        libc::malloc_trim(0);
    }
}
