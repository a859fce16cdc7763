//! Catching a third-party parser's or decoder's panic without its message on stderr.
//!
//! re_mp4 and the pure-Rust H.264/HEVC decoders index past the end of damaged input instead of
//! returning an error; monocap catches those panics and reports a typed error naming the file.
//! The default panic hook would still print "thread … panicked at …/re_mp4…" first, which
//! reads like a crash. A hook installed once (chained to whatever hook was there) stays silent
//! while the current thread is inside [`catch_quietly`]; every other panic is reported as before.
//! An application that installs its own hook after the first decode replaces this one, and the
//! caught panics print again (nothing else changes).

use std::cell::Cell;
use std::panic::{self, AssertUnwindSafe};
use std::sync::Once;

thread_local! {
    /// How deep this thread is in `catch_quietly` calls.
    static QUIET: Cell<u32> = const { Cell::new(0) };
}

static HOOK: Once = Once::new();

/// Runs `f`, returning `Err` if it panicked, and keeps that panic's message off stderr.
pub(crate) fn catch_quietly<R>(f: impl FnOnce() -> R) -> std::thread::Result<R> {
    HOOK.call_once(|| {
        let previous = panic::take_hook();
        panic::set_hook(Box::new(move |info| {
            if QUIET.with(Cell::get) == 0 {
                previous(info);
            }
        }));
    });
    QUIET.with(|q| q.set(q.get() + 1));
    let result = panic::catch_unwind(AssertUnwindSafe(f));
    QUIET.with(|q| q.set(q.get() - 1));
    result
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_caught_panic_is_an_err_and_the_depth_unwinds() {
        assert_eq!(catch_quietly(|| 3).ok(), Some(3));
        let r: std::thread::Result<()> = catch_quietly(|| panic!("damaged input"));
        assert!(r.is_err());
        // Nested and after a panic, the thread is loud again outside.
        let inner = catch_quietly(|| catch_quietly(|| panic!("inner")).is_err());
        assert_eq!(inner.ok(), Some(true));
        assert_eq!(QUIET.with(Cell::get), 0);
    }
}
