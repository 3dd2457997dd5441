//! The backstop behind the estimates of [`super::estimate`]: a global allocator that counts the
//! heap bytes in use and ends the process with one line on stderr and exit code 2 when they pass
//! the memory limit, instead of letting the kernel kill it (or Rust abort) when the machine runs
//! out.
//!
//! The estimates count what this crate allocates; they cannot count what a solver allocates for
//! itself (Clarabel's KKT system and its LDLᵀ factor, faer's workspaces). Those are checked here
//! as they happen. The binary installs [`MemoryGuard`] as its `#[global_allocator]` and arms it
//! with [`arm`] once the limits are known; the library's own tests run on the system allocator
//! and are not affected.
//!
//! Cost: allocations are counted per thread and added to the shared count in steps of
//! [`FLUSH`] bytes (an allocation of that size or more is added at once, and checked before it
//! is made), so the count may lag the truth by less than [`FLUSH`] per thread, and the hot path
//! is a thread-local addition.
//!
//! When the limit is passed, nothing is unwound: the message is written with `write(2)` and the
//! process ends with `_exit(2)` (no destructors, no atexit handlers, no stdio locks taken, so no
//! thread that holds a lock can block the exit). The report is printed last, after every file
//! of `--out`, and each of those files is written to a temporary name and renamed only when
//! complete (see [`crate::report::figures`]), so no file is left truncated under its name.

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;
use std::sync::atomic::{AtomicBool, AtomicIsize, AtomicUsize, Ordering};
use std::sync::OnceLock;

/// Per-thread batching step of the shared count (bytes).
pub const FLUSH: isize = 1 << 20;

/// Heap bytes in use (flushed part).
static IN_USE: AtomicIsize = AtomicIsize::new(0);
/// The limit in bytes (`usize::MAX`: not armed).
static LIMIT: AtomicUsize = AtomicUsize::new(usize::MAX);
/// Set once the limit has been passed: later allocations go through unchecked while the message
/// is written.
static TRIPPED: AtomicBool = AtomicBool::new(false);
/// The line written when the limit is passed (built by [`arm`], so that writing it allocates
/// nothing).
static MESSAGE: OnceLock<Vec<u8>> = OnceLock::new();

thread_local! {
    /// This thread's allocations not yet added to [`IN_USE`] (no destructor: usable while the
    /// thread is torn down).
    static PENDING: Cell<isize> = const { Cell::new(0) };
}

/// The global allocator of the `nse-check` binary: [`System`], counted.
pub struct MemoryGuard;

/// Arms the guard: from now on the process ends with `message` (one line) and exit code 2 when
/// the heap bytes in use pass `limit`. Only the first call arms it.
pub fn arm(limit: u64, message: &str) {
    let line = format!("nse-check: {message}\n").into_bytes();
    if MESSAGE.set(line).is_ok() {
        LIMIT.store(
            usize::try_from(limit).unwrap_or(usize::MAX),
            Ordering::Release,
        );
    }
}

/// Adds `delta` bytes to this thread's pending count and, past [`FLUSH`], to the shared count;
/// checks the limit on growth.
fn account(delta: isize) {
    let pending = PENDING
        .try_with(|p| {
            let v = p.get() + delta;
            if v.abs() >= FLUSH {
                p.set(0);
                v
            } else {
                p.set(v);
                0
            }
        })
        .unwrap_or(delta);
    if pending == 0 {
        return;
    }
    let before = IN_USE.fetch_add(pending, Ordering::Relaxed);
    if pending > 0 && passes(before, pending, LIMIT.load(Ordering::Relaxed)) {
        trip();
    }
}

/// Whether `in_use` bytes plus a new allocation of `size` bytes pass `limit`.
fn passes(in_use: isize, size: isize, limit: usize) -> bool {
    let total = in_use.saturating_add(size);
    total > 0 && total as usize > limit
}

/// Before a large allocation (≥ [`FLUSH`]): trips when it would pass the limit, so that a
/// request larger than the machine (which the system allocator refuses, and Rust then aborts
/// on) ends with the guard's line instead.
fn admit(size: isize) {
    if size >= FLUSH
        && !TRIPPED.load(Ordering::Relaxed)
        && passes(
            IN_USE.load(Ordering::Relaxed),
            size,
            LIMIT.load(Ordering::Relaxed),
        )
    {
        trip();
    }
}

#[cold]
fn trip() {
    if TRIPPED.swap(true, Ordering::AcqRel) {
        return;
    }
    if let Some(line) = MESSAGE.get() {
        // SAFETY: writing a valid buffer to file descriptor 2, then ending the process
        unsafe {
            libc::write(2, line.as_ptr().cast(), line.len());
        }
    }
    // SAFETY: `_exit` ends the process at once; nothing after it runs
    unsafe { libc::_exit(2) }
}

fn size(layout: Layout) -> isize {
    isize::try_from(layout.size()).unwrap_or(isize::MAX)
}

// SAFETY: every method forwards to `System` with the same arguments; the counting has no effect
// on the memory returned.
unsafe impl GlobalAlloc for MemoryGuard {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        admit(size(layout));
        let p = System.alloc(layout);
        if !p.is_null() && !TRIPPED.load(Ordering::Relaxed) {
            account(size(layout));
        }
        p
    }

    unsafe fn alloc_zeroed(&self, layout: Layout) -> *mut u8 {
        admit(size(layout));
        let p = System.alloc_zeroed(layout);
        if !p.is_null() && !TRIPPED.load(Ordering::Relaxed) {
            account(size(layout));
        }
        p
    }

    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        System.dealloc(ptr, layout);
        if !TRIPPED.load(Ordering::Relaxed) {
            account(-size(layout));
        }
    }

    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        admit(isize::try_from(new_size).unwrap_or(isize::MAX) - size(layout));
        let p = System.realloc(ptr, layout, new_size);
        if !p.is_null() && !TRIPPED.load(Ordering::Relaxed) {
            account(isize::try_from(new_size).unwrap_or(isize::MAX) - size(layout));
        }
        p
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_limit_is_passed_only_above_it() {
        assert!(!passes(0, 100, 100));
        assert!(passes(0, 101, 100));
        assert!(passes(60, 41, 100));
        // frees never pass it, and a count below zero (frees of memory counted elsewhere) is 0
        assert!(!passes(200, -150, 100));
        assert!(!passes(-50, 120, 100));
        // no overflow at the extremes
        assert!(passes(isize::MAX, isize::MAX, isize::MAX as usize - 1));
        assert!(!passes(0, isize::MAX, usize::MAX));
    }
}
