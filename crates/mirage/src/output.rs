//! Writing a run's outputs as a set: every output is encoded into a temporary file beside its
//! target first, and only when all are complete are they renamed into place.
//!
//! The guarantee: a run that fails or is killed while encoding leaves every earlier output as it
//! was. Renaming is one `rename(2)` per output, after targets were checked to be renameable onto,
//! so a set can only be split by a kill or a failure in that last step of microseconds.
//! Temporary files a killed run left behind (their process is gone) are removed by the next run
//! into the same directory.

use crate::MirageError;
use crate::rendered::{Output, OutputImage};
use mirage_core::io::{Content, FileFormat, TEMP_PREFIX, stage_exr_layers, stage_image};
use mirage_graph::Plan;
use std::path::{Path, PathBuf};

/// Writes every output of a run into `dir` (created if missing), each as its plan output's file
/// format; returns the paths.
pub fn write_outputs(plan: &Plan, outputs: &[Output], dir: &Path) -> Result<Vec<PathBuf>, MirageError> {
    write_outputs_named(plan, outputs, dir, &|file| file.to_string())
}

/// [`write_outputs`] with each output's file name passed through `name` (a frame's number).
pub fn write_outputs_named(plan: &Plan, outputs: &[Output], dir: &Path, name: &dyn Fn(&str) -> String) -> Result<Vec<PathBuf>, MirageError> {
    let env = |what: String| MirageError::Environment(what);
    std::fs::create_dir_all(dir).map_err(|e| env(format!("cannot create output directory `{}`: {e}", dir.display())))?;
    remove_stale_temporaries(dir);
    let mut staged = Vec::with_capacity(plan.outputs.len());
    // Outputs that name one file are the layers of one EXR (validation made sure they may be).
    let mut seen = std::collections::HashSet::new();
    for file in plan.outputs.iter().map(|o| o.file.as_str()).filter(|f| seen.insert(*f)) {
        let members: Vec<_> = plan.outputs.iter().filter(|o| o.file == file).collect();
        let mut layers = Vec::with_capacity(members.len());
        for out in &members {
            let Some(output) = outputs.iter().find(|o| o.name == out.name) else {
                return Err(MirageError::Internal(format!("output `{}` was not produced", out.name)));
            };
            let content = match output.image {
                OutputImage::Color { transfer, alpha, .. } => Content::Color { transfer, alpha },
                // Depth, scalars and G-buffer attributes are data: no alpha arithmetic on the way out.
                _ => Content::Data,
            };
            layers.push((out.name.as_str(), output.image.pixels(), content));
        }
        let path = dir.join(name(file));
        if let Ok(meta) = std::fs::symlink_metadata(&path)
            && !meta.is_file()
        {
            return Err(env(format!("cannot write output `{}`: `{}` exists and is not a regular file", members[0].name, path.display())));
        }
        let stage = match (members[0].format, &layers[..]) {
            (format, [(_, image, content)]) => stage_image(&path, image, format, *content),
            (FileFormat::Exr(encoding), layers) => stage_exr_layers(&path, layers, encoding),
            (format, _) => return Err(MirageError::Internal(format!("{} outputs write `{file}` as {format}", layers.len()))),
        };
        staged.push(stage.map_err(|e| env(e.to_string()))?);
    }
    let written = staged.iter().map(|s| s.path().to_path_buf()).collect();
    for s in staged {
        s.commit().map_err(|e| env(e.to_string()))?;
    }
    Ok(written)
}

/// Makes `dir` (and its parents) where it is missing and checks that a file can be written in
/// it: before a run renders anything, so that a bad `--out` fails at once.
pub fn ensure_writable_dir(dir: &Path) -> Result<(), MirageError> {
    let env = |what: String| MirageError::Environment(what);
    std::fs::create_dir_all(dir).map_err(|e| env(format!("cannot create output directory `{}`: {e}", dir.display())))?;
    let probe = dir.join(format!("{TEMP_PREFIX}{}-probe.tmp", std::process::id()));
    std::fs::write(&probe, b"").map_err(|e| env(format!("cannot write into output directory `{}`: {e}", dir.display())))?;
    let _ = std::fs::remove_file(&probe);
    Ok(())
}

/// Removes `.mirage-<pid>-*.tmp` files in `dir` whose process no longer runs. Best effort: a
/// file that cannot be removed is left, and another live run's files are never touched.
fn remove_stale_temporaries(dir: &Path) {
    let Ok(entries) = std::fs::read_dir(dir) else { return };
    for entry in entries.flatten() {
        let name = entry.file_name();
        let Some(pid) = name.to_str().and_then(temporary_owner) else { continue };
        if !process_exists(pid) && entry.file_type().is_ok_and(|t| t.is_file()) {
            let _ = std::fs::remove_file(entry.path());
        }
    }
}

/// The process id in a temporary file's name `.mirage-<pid>-<random>.tmp`.
fn temporary_owner(name: &str) -> Option<u32> {
    let rest = name.strip_prefix(TEMP_PREFIX)?.strip_suffix(".tmp")?;
    rest.split_once('-')?.0.parse().ok()
}

#[cfg(unix)]
fn process_exists(pid: u32) -> bool {
    let Ok(pid) = libc::pid_t::try_from(pid) else { return false };
    // Signal 0 checks for existence; EPERM means it exists under another user.
    pid > 0 && (unsafe { libc::kill(pid, 0) } == 0 || std::io::Error::last_os_error().raw_os_error() == Some(libc::EPERM))
}

#[cfg(not(unix))]
fn process_exists(_pid: u32) -> bool {
    true
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn temporary_names_give_their_owner() {
        assert_eq!(temporary_owner(".mirage-1234-a8Xk2.tmp"), Some(1234));
        assert_eq!(temporary_owner(".mirage-a8Xk2.tmp"), None, "the old unowned form is left alone");
        assert_eq!(temporary_owner("beauty.png"), None);
        assert!(process_exists(std::process::id()));
        assert!(!process_exists(u32::MAX));
    }
}
