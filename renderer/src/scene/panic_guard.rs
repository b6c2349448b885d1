//! Containing parser panics (the last line of defence for untrusted files).
//!
//! `catch_unwind` stops the unwinding, but the default panic hook would still
//! print "thread panicked at ..." for what is, to vkgate, just a bad file.
//! A process-wide hook is installed once; it stays silent for threads that
//! are inside [`contain`] and defers to the previous hook everywhere else, so
//! real panics elsewhere (tests, the harness) are reported as before.

use std::cell::Cell;
use std::panic::{self, AssertUnwindSafe};
use std::sync::Once;

thread_local! {
    static CONTAINED: Cell<u32> = const { Cell::new(0) };
}

fn install_hook() {
    static ONCE: Once = Once::new();
    ONCE.call_once(|| {
        let previous = panic::take_hook();
        panic::set_hook(Box::new(move |info| {
            if CONTAINED.with(Cell::get) == 0 {
                previous(info);
            }
        }));
    });
}

/// A contained panic: its message.
#[derive(Debug, PartialEq, Eq)]
pub(crate) struct Panicked(pub String);

/// Runs `f`, turning a panic into `Err(Panicked(message))`.
pub(crate) fn contain<T>(f: impl FnOnce() -> T) -> Result<T, Panicked> {
    install_hook();
    CONTAINED.with(|c| c.set(c.get() + 1));
    // The closure's state is discarded on panic, so unwind safety holds.
    let result = panic::catch_unwind(AssertUnwindSafe(f));
    CONTAINED.with(|c| c.set(c.get().saturating_sub(1)));
    result.map_err(|payload| {
        Panicked(
            payload
                .downcast_ref::<&str>()
                .map(|s| (*s).to_owned())
                .or_else(|| payload.downcast_ref::<String>().cloned())
                .unwrap_or_else(|| "unknown panic".to_owned()),
        )
    })
}

#[cfg(test)]
mod tests {
    #[test]
    fn panics_become_errors_and_the_thread_goes_on() {
        let r: Result<(), super::Panicked> = super::contain(|| panic!("boom {}", 42));
        assert_eq!(r, Err(super::Panicked("boom 42".to_owned())));
        assert_eq!(super::contain(|| 7), Ok(7));
        assert_eq!(super::CONTAINED.with(std::cell::Cell::get), 0);
    }
}
