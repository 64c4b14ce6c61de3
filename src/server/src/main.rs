//! `neurosym-server`: the forecast service (and `neurosym-server probe`, its container health
//! check); the command line lives in the library (`neurosym_server::main`).

fn main() -> std::process::ExitCode {
    neurosym_server::main()
}
