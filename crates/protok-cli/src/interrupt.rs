//! Ctrl-C: a multi-frame job stops between frames, so what it leaves on disk is complete
//! frames only.
//!
//! The first Ctrl-C (SIGINT) asks the running job to stop after the frame it is on (the
//! loops poll [`requested`]); a second one stops at once, after removing the temporary file
//! being written, if any. Frames reach their final names only by a rename of a complete
//! file ([`crate::render_cmd::write_atomically`]), so neither way leaves a partial frame.
use std::path::PathBuf;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Mutex;

static REQUESTED: AtomicBool = AtomicBool::new(false);
static WRITING: Mutex<Option<PathBuf>> = Mutex::new(None);

/// The exit status after an interruption (128 + SIGINT, as shells report it).
pub const EXIT_INTERRUPTED: u8 = 130;

/// Installs the Ctrl-C handler (once per process; later calls do nothing).
pub fn install() {
    let _ = ctrlc::set_handler(|| {
        if REQUESTED.swap(true, Ordering::SeqCst) {
            if let Ok(Some(tmp)) = WRITING.lock().map(|w| w.clone()) {
                let _ = std::fs::remove_file(tmp);
            }
            eprintln!("protok: interrupted");
            std::process::exit(EXIT_INTERRUPTED as i32);
        }
        eprintln!("protok: stopping after the current frame (Ctrl-C again to stop now)");
    });
}

/// Whether Ctrl-C was pressed.
pub fn requested() -> bool {
    REQUESTED.load(Ordering::SeqCst)
}

/// Records the temporary file being written (`None` when done), for a second Ctrl-C to
/// remove.
pub(crate) fn writing(tmp: Option<PathBuf>) {
    if let Ok(mut w) = WRITING.lock() {
        *w = tmp;
    }
}
