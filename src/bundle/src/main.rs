//! `neurosym-bundle`: `neurosym-server` and the `neurosym` CLI in one executable (busybox style),
//! so that the container image carries one copy of what they share (zenoh, tokio, serde, ...).
//! The name it is run by picks the program: `neurosym` (the image's symlink) runs the CLI,
//! any other name (the image installs it as `neurosym-server`) the server. Arguments, exit codes
//! and output are exactly those of the two binaries, whose command lines it calls.

use std::ffi::OsStr;
use std::path::Path;
use std::process::ExitCode;

/// The name that runs the CLI.
const CLI_NAME: &str = "neurosym";

fn main() -> ExitCode {
    let argv0 = std::env::args_os().next().unwrap_or_default();
    if runs_cli(&argv0) {
        neurosym_client::cli::main()
    } else {
        neurosym_server::main()
    }
}

/// Whether the program was started as `neurosym` (by any path).
fn runs_cli(argv0: &OsStr) -> bool {
    Path::new(argv0).file_name() == Some(OsStr::new(CLI_NAME))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_name_picks_the_program() {
        assert!(runs_cli(OsStr::new("neurosym")));
        assert!(runs_cli(OsStr::new("/usr/local/bin/neurosym")));
        assert!(!runs_cli(OsStr::new("/usr/local/bin/neurosym-server")));
        assert!(!runs_cli(OsStr::new("neurosym-bundle")));
        assert!(!runs_cli(OsStr::new("")));
    }
}
