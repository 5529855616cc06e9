//! A counting global allocator, for tests that prove a code path does not allocate.
//!
//! ```ignore
//! use compliant_testkit::alloc::{CountingAlloc, allocations_in};
//! #[global_allocator]
//! static ALLOC: CountingAlloc = CountingAlloc;
//!
//! let n = allocations_in(|| { /* the control tick */ });
//! assert_eq!(n, 0);
//! ```
//!
//! Counts are per thread, so tests running in parallel do not disturb each other.

#![allow(unsafe_code)] // a GlobalAlloc impl is unsafe by definition; it only forwards to System.

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;

thread_local! {
    static COUNT: Cell<usize> = const { Cell::new(0) };
}

/// Forwards to the system allocator and counts allocations (and reallocations) per thread.
pub struct CountingAlloc;

// SAFETY: every method forwards to `System` unchanged; the counter is a const-initialized
// thread-local `Cell` without destructor, which never allocates.
unsafe impl GlobalAlloc for CountingAlloc {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        let _ = COUNT.try_with(|c| c.set(c.get() + 1));
        // SAFETY: forwarded with the caller's layout.
        unsafe { System.alloc(layout) }
    }

    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        // SAFETY: forwarded with the caller's pointer and layout.
        unsafe { System.dealloc(ptr, layout) }
    }

    unsafe fn alloc_zeroed(&self, layout: Layout) -> *mut u8 {
        let _ = COUNT.try_with(|c| c.set(c.get() + 1));
        // SAFETY: forwarded with the caller's layout.
        unsafe { System.alloc_zeroed(layout) }
    }

    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        let _ = COUNT.try_with(|c| c.set(c.get() + 1));
        // SAFETY: forwarded with the caller's arguments.
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

/// Number of allocations made on this thread so far (only meaningful when [`CountingAlloc`] is
/// the global allocator of the test binary).
pub fn allocations() -> usize {
    COUNT.with(|c| c.get())
}

/// Run `f` and return how many allocations it made on this thread.
pub fn allocations_in<F: FnOnce()>(f: F) -> usize {
    let before = allocations();
    f();
    allocations() - before
}

/// Whether [`CountingAlloc`] is the global allocator of this binary (an allocation is counted).
pub fn is_counting() -> bool {
    allocations_in(|| drop(std::hint::black_box(Box::new(0u64)))) > 0
}
