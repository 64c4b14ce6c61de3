//! `neurosym`: the NeuroSyM command-line client. The command line lives in the library
//! (`neurosym_client::cli::main`), the subcommands' logic in `neurosym_client::cli` and
//! `neurosym_client::load`.

fn main() -> std::process::ExitCode {
    neurosym_client::cli::main()
}
