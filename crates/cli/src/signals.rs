//! Signals: a cut pipe ends the process quietly, and an interrupted or terminated render leaves
//! no temporary output file behind.

/// Installs the handlers; call first thing in `main`.
pub fn install() {
    #[cfg(unix)]
    {
        use signal_hook::consts::{SIGHUP, SIGINT, SIGTERM};
        // Rust ignores SIGPIPE, so a write to a closed pipe (`octoray info S | head -1`) fails
        // and `println!` panics; with the default action the process ends quietly instead, as
        // any command-line tool does.
        // SAFETY: setting a signal's disposition to its default, before any thread starts.
        unsafe {
            libc::signal(libc::SIGPIPE, libc::SIG_DFL);
        }
        // The signals are taken on a thread of their own (no work in signal context): it
        // removes the temporary files being written, then ends the process with the signal's
        // own default action, so the exit status still tells what ended it.
        if let Ok(mut signals) = signal_hook::iterator::Signals::new([SIGINT, SIGTERM, SIGHUP]) {
            std::thread::spawn(move || {
                if let Some(sig) = signals.forever().next() {
                    octoray::formats::output::remove_partials();
                    let _ = signal_hook::low_level::emulate_default_handler(sig);
                    std::process::exit(128 + sig);
                }
            });
        }
    }
}
