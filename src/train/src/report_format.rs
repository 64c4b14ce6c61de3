//! `--format` of the reporting subcommands (`eval`, `tune-cv`): a Markdown table or JSON.

use clap::ValueEnum;

/// Output formats.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum Format {
    /// A Markdown table.
    Table,
    /// One JSON object.
    Json,
}
