//! SIGINT and SIGTERM during `compliant run`: a clean stop.
//!
//! # Design
//! [`install`] registers handlers that only set a flag (nothing else is safe in a signal
//! handler). The runner polls [`requested`]: before each trial, and once per tick in the trial
//! loop (outside the control tick, which is unchanged), so a trial in flight is abandoned within
//! one tick. The run then writes the trials that finished, commits them as an interrupted run
//! directory, stores them in the database, removes its staging directory and exits with
//! [`ExitCode::Interrupted`](crate::exit::ExitCode::Interrupted) (130); `--resume` runs the rest.
//!
//! A second signal while the first is being handled ends the process at once with code 130
//! (for a stop that hangs); SLURM sends one SIGTERM at its time limit and SIGKILL after
//! `KillWait`.
//!
//! Without [`install`] (the library used from tests or another binary) the flag is never set.

use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::sync::{Arc, OnceLock};

struct Flags {
    requested: Arc<AtomicBool>,
    signal: Arc<AtomicUsize>,
}

static FLAGS: OnceLock<Flags> = OnceLock::new();

fn flags() -> &'static Flags {
    FLAGS.get_or_init(|| Flags {
        requested: Arc::new(AtomicBool::new(false)),
        signal: Arc::new(AtomicUsize::new(0)),
    })
}

/// The error a run returns (inside its chain) when it stopped for a signal.
#[derive(Debug, Clone, Copy, thiserror::Error)]
#[error("interrupted")]
pub struct Interrupted;

/// Install the SIGINT and SIGTERM handlers (idempotent).
///
/// # Errors
/// When the operating system refuses a handler.
pub fn install() -> std::io::Result<()> {
    use signal_hook::consts::{SIGINT, SIGTERM};
    use signal_hook::flag;
    static DONE: OnceLock<()> = OnceLock::new();
    if DONE.get().is_some() {
        return Ok(());
    }
    let f = flags();
    for sig in [SIGINT, SIGTERM] {
        // Registered first, so it sees the flag as it was before this signal: a second signal
        // exits at once.
        flag::register_conditional_shutdown(
            sig,
            crate::exit::ExitCode::Interrupted.code(),
            Arc::clone(&f.requested),
        )?;
        flag::register_usize(sig, Arc::clone(&f.signal), sig as usize)?;
        flag::register(sig, Arc::clone(&f.requested))?;
    }
    let _ = DONE.set(());
    Ok(())
}

/// Whether a stop was requested (a relaxed load: cheap enough for every tick).
#[inline]
pub fn requested() -> bool {
    flags().requested.load(Ordering::Relaxed)
}

/// `Err(Interrupted)` when a stop was requested.
///
/// # Errors
/// [`Interrupted`].
#[inline]
pub fn check() -> Result<(), Interrupted> {
    if requested() { Err(Interrupted) } else { Ok(()) }
}

/// Name of the signal that requested the stop (`"SIGTERM"`, `"SIGINT"`), if any.
pub fn signal_name() -> Option<&'static str> {
    match flags().signal.load(Ordering::Relaxed) {
        0 => None,
        s if s == signal_hook::consts::SIGINT as usize => Some("SIGINT"),
        s if s == signal_hook::consts::SIGTERM as usize => Some("SIGTERM"),
        _ => Some("a signal"),
    }
}

/// Whether `e` (or an error in its chain) is an [`Interrupted`].
pub fn is_interrupted(e: &anyhow::Error) -> bool {
    e.chain().any(|c| c.downcast_ref::<Interrupted>().is_some())
}
