//! `neurosym-train annotate`: writes what a planner should ask a model for (`purpose`) into its
//! manifest, so that `neurosym models` can say it (e.g. "per-person modes" for `default`, "joint
//! samples" for `default-joint`). Nothing else in the file changes.

use std::path::PathBuf;

use anyhow::{Context, Result, ensure};
use clap::Args;
use neurosym_nets::model_file::{model_file_bytes, read_model_file, write_atomically};

/// Arguments of `neurosym-train annotate`.
#[derive(Debug, Args)]
pub struct AnnotateArgs {
    /// The model file (replaced atomically).
    #[arg(long)]
    pub model: PathBuf,
    /// What to ask this model for, one line.
    #[arg(long)]
    pub purpose: String,
}

/// Runs `annotate`.
pub fn run(args: &AnnotateArgs) -> Result<()> {
    let purpose = args.purpose.trim();
    ensure!(
        !purpose.is_empty() && !purpose.contains('\n'),
        "--purpose must be one non-empty line"
    );
    let file = read_model_file(&args.model)
        .with_context(|| format!("reading {}", args.model.display()))?;
    let mut manifest = file.manifest.clone();
    manifest.purpose = Some(purpose.to_string());
    write_atomically(&args.model, &model_file_bytes(&manifest, &file.tensors)?)?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use neurosym_nets::model_file::Manifest;

    use super::*;

    #[test]
    fn the_purpose_is_written_and_the_tensors_kept() -> Result<()> {
        let dir = tempfile::tempdir()?;
        let path = dir.path().join("m.safetensors");
        let shipped = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("../../models/darnn-cafe-h8.safetensors");
        std::fs::copy(&shipped, &path)?;
        let args = AnnotateArgs {
            model: path.clone(),
            purpose: "joint samples".into(),
        };
        run(&args)?;
        let (before, after) = (read_model_file(&shipped)?, read_model_file(&path)?);
        assert_eq!(after.manifest.purpose.as_deref(), Some("joint samples"));
        assert_eq!(after.tensors.len(), before.tensors.len());
        assert_eq!(
            Manifest {
                purpose: None,
                ..after.manifest
            },
            before.manifest
        );
        assert!(
            run(&AnnotateArgs {
                model: path,
                purpose: "two\nlines".into()
            })
            .is_err()
        );
        Ok(())
    }
}
