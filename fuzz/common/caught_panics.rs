//! The panic hook of the targets whose reader turns a panic of a parser that is not ours
//! (burn's) into an error with `catch_unwind`.
//!
//! libfuzzer-sys's hook aborts at the panic, before the reader's `catch_unwind` is reached;
//! this one only prints the first three panics. A panic that escapes the reader still aborts
//! (it leaves the target through libfuzzer-sys's own `catch_unwind`) and is reported as a
//! crash.

use std::sync::atomic::{AtomicUsize, Ordering};

static CAUGHT: AtomicUsize = AtomicUsize::new(0);

/// Replaces the panic hook (call once, before the first input).
pub fn install() {
    std::panic::set_hook(Box::new(|info| {
        if CAUGHT.fetch_add(1, Ordering::Relaxed) < 3 {
            eprintln!("panic inside the reader (caught as an error): {info}");
        }
    }));
}
