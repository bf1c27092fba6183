//! Writing a run's outputs: each file appears whole or not at all.

use crate::MirageError;
use mirage_core::RgbaImage;
use mirage_core::color::{Alpha, Transfer};
use mirage_core::io::write_image;
use mirage_graph::{Plan, PortType};
use std::path::{Path, PathBuf};

/// Writes every output of `plan` into `dir` (created if missing); returns the paths.
pub fn write_outputs(plan: &Plan, images: &[(String, RgbaImage)], dir: &Path) -> Result<Vec<PathBuf>, MirageError> {
    std::fs::create_dir_all(dir).map_err(|e| MirageError::Environment(format!("cannot create output directory `{}`: {e}", dir.display())))?;
    let mut written = Vec::new();
    for out in &plan.outputs {
        let Some((_, image)) = images.iter().find(|(n, _)| *n == out.name) else {
            return Err(MirageError::Internal(format!("output `{}` was not produced", out.name)));
        };
        let (transfer, alpha) = match out.ty {
            PortType::Color { alpha, transfer } => (transfer, alpha),
            _ => (Transfer::Linear, Alpha::Straight),
        };
        let path = dir.join(&out.file);
        write_image(&path, image, out.format, transfer, alpha).map_err(|e| MirageError::Environment(e.to_string()))?;
        written.push(path);
    }
    Ok(written)
}
