//! Frame sequences (`mirage run GRAPH --frames A..B`): which frames, what each frame's files are
//! called, and which of them a rerun may skip.
//!
//! A frame is complete when every one of its output files exists: outputs are written to
//! temporary files (`.mirage-<pid>-*.tmp`) and renamed into place together once all are encoded
//! ([`crate::output`]), so a file under its final name is always whole, and a reader (or a farm's
//! next task) can tell a complete frame by its files alone. A frame left with some files and not
//! others (a kill between two renames) is rendered again, whole.

use crate::MirageError;
use std::path::{Path, PathBuf};

/// Frames `first` to `last`, both included (`A..B` on the command line, or one frame `N`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct FrameRange {
    pub first: i64,
    pub last: i64,
}

impl FrameRange {
    pub fn frames(self) -> impl Iterator<Item = i64> {
        self.first..=self.last
    }
}

impl std::str::FromStr for FrameRange {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        let number = |t: &str| t.trim().parse::<i64>().map_err(|_| format!("`{t}` is not a frame number (expected A..B, both included, or N)"));
        let (first, last) = match s.split_once("..") {
            Some((a, b)) => (number(a)?, number(b.strip_prefix('=').unwrap_or(b))?),
            None => (number(s)?, number(s)?),
        };
        if last < first {
            return Err(format!("the range {first}..{last} is empty: the last frame comes before the first"));
        }
        Ok(FrameRange { first, last })
    }
}

/// The file of `frame` for an output file name: its last run of `#` replaced by the frame number,
/// zero-padded to the run's length (`beauty.####.png` → `beauty.0007.png`); a name without `#`
/// gets `.####` before its extension (`beauty.png` → `beauty.0007.png`).
pub fn frame_file(name: &str, frame: i64) -> String {
    let Some(end) = name.rfind('#') else {
        let (stem, ext) = match name.rfind('.') {
            Some(dot) if dot > 0 => name.split_at(dot),
            _ => (name, ""),
        };
        return frame_file(&format!("{stem}.####{ext}"), frame);
    };
    let start = name[..end].trim_end_matches('#').len();
    let width = end + 1 - start;
    format!("{}{frame:0width$}{}", &name[..start], &name[end + 1..])
}

/// How a frame's files are named: by each output's own file name ([`frame_file`]), or by a
/// pattern given on the command line, in which `{name}` is the output's file name without its
/// extension and `{ext}` its extension, and the last run of `#` the frame number
/// (`shot_{name}_###.{ext}`).
#[derive(Clone, Debug, Default)]
pub struct FrameNames {
    pattern: Option<String>,
}

impl FrameNames {
    /// A pattern names files inside `--out` only: no path separators, no `..`, and a run of `#`.
    pub fn pattern(pattern: &str) -> Result<Self, MirageError> {
        let refuse = |why: &str| Err(MirageError::User(format!("--frame-pattern `{pattern}`: {why}")));
        if pattern.contains(['/', '\\']) || pattern.contains("..") {
            return refuse("a file name inside --out, without `/`, `\\` or `..`");
        }
        if !pattern.contains('#') {
            return refuse("needs a run of `#` for the frame number");
        }
        Ok(FrameNames { pattern: Some(pattern.to_string()) })
    }

    /// The file of `frame` for the output file `file`.
    pub fn file(&self, file: &str, frame: i64) -> String {
        let Some(pattern) = &self.pattern else { return frame_file(file, frame) };
        let (name, ext) = match file.rfind('.') {
            Some(dot) if dot > 0 => (&file[..dot], &file[dot + 1..]),
            _ => (file, ""),
        };
        frame_file(&pattern.replace("{name}", name).replace("{ext}", ext), frame)
    }

    /// The files of `frame` in `dir`, one per output file name.
    pub fn files<'a>(&self, dir: &Path, names: impl IntoIterator<Item = &'a str>, frame: i64) -> Vec<PathBuf> {
        names.into_iter().map(|n| dir.join(self.file(n, frame))).collect()
    }
}

/// Whether every file of a frame is present (and a regular file): the frame is complete.
pub fn complete(files: &[PathBuf]) -> bool {
    files.iter().all(|f| std::fs::metadata(f).is_ok_and(|m| m.is_file()))
}

/// The frame's time in seconds at `fps` frames per second: what the scene's animation and the
/// accumulation's shutter read.
pub fn frame_time(frame: i64, fps: f64) -> Result<f32, MirageError> {
    let t = frame as f64 / fps;
    if !(fps.is_finite() && fps > 0.0) {
        return Err(MirageError::User(format!("--fps must be a positive number of frames per second, not {fps}")));
    }
    Ok(t as f32)
}

/// What a sequence did, frame by frame.
#[derive(Default, Debug)]
pub struct Summary {
    pub rendered: Vec<i64>,
    pub skipped: Vec<i64>,
    pub failed: Vec<(i64, MirageError)>,
}

impl Summary {
    /// One line: how many frames were rendered, skipped and failed, then which.
    pub fn line(&self) -> String {
        let failed: Vec<i64> = self.failed.iter().map(|(f, _)| *f).collect();
        let mut s = format!("{} rendered, {} skipped (complete), {} failed", self.rendered.len(), self.skipped.len(), failed.len());
        let which: Vec<String> = [("rendered", &self.rendered), ("skipped", &self.skipped), ("failed", &failed)]
            .into_iter()
            .filter(|(_, f)| !f.is_empty())
            .map(|(what, f)| format!("{what} {}", ranges(f)))
            .collect();
        if !which.is_empty() {
            s.push_str(&format!(" ({})", which.join("; ")));
        }
        s
    }
}

/// Frame numbers in increasing order as ranges: `0..3, 5, 7..9`.
fn ranges(frames: &[i64]) -> String {
    let mut out: Vec<String> = Vec::new();
    let mut i = 0;
    while i < frames.len() {
        let mut j = i;
        while j + 1 < frames.len() && frames[j + 1] == frames[j] + 1 {
            j += 1;
        }
        out.push(if i == j { frames[i].to_string() } else { format!("{}..{}", frames[i], frames[j]) });
        i = j + 1;
    }
    out.join(", ")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ranges_include_both_ends_and_refuse_what_is_not_one() {
        assert_eq!("1..4".parse::<FrameRange>().unwrap().frames().collect::<Vec<_>>(), [1, 2, 3, 4]);
        assert_eq!("1..=4".parse::<FrameRange>(), "1..4".parse());
        assert_eq!("7".parse::<FrameRange>().unwrap().frames().collect::<Vec<_>>(), [7]);
        assert_eq!("-2..1".parse::<FrameRange>().unwrap().frames().count(), 4);
        assert!("4..1".parse::<FrameRange>().unwrap_err().contains("empty"));
        assert!("a..3".parse::<FrameRange>().unwrap_err().contains("`a`"));
        assert!("".parse::<FrameRange>().is_err());
    }

    #[test]
    fn frame_files_replace_the_last_run_of_hashes_or_number_before_the_extension() {
        assert_eq!(frame_file("beauty.####.png", 7), "beauty.0007.png");
        assert_eq!(frame_file("beauty.#.png", 1234), "beauty.1234.png", "a frame wider than the run is not cut");
        assert_eq!(frame_file("shot#1/beauty.###.exr", 12), "shot#1/beauty.012.exr", "only the last run");
        assert_eq!(frame_file("beauty.png", 7), "beauty.0007.png");
        assert_eq!(frame_file("depth", 3), "depth.0003");
        assert_eq!(frame_file(".hidden", 3), ".hidden.0003");
    }

    #[test]
    fn a_pattern_names_every_output_inside_the_output_folder() {
        let names = FrameNames::pattern("shot_{name}_###.{ext}").unwrap();
        assert_eq!(names.file("beauty.png", 7), "shot_beauty_007.png");
        assert_eq!(names.file("linear.exr", 12), "shot_linear_012.exr");
        assert_eq!(FrameNames::default().file("beauty.png", 7), "beauty.0007.png");
        for bad in ["../{name}.#.{ext}", "a/{name}.#", "{name}.{ext}", "..#"] {
            assert!(FrameNames::pattern(bad).is_err(), "{bad}");
        }
    }

    #[test]
    fn the_summary_says_which_frames_in_ranges() {
        let s = Summary { rendered: vec![3, 4, 5, 8], skipped: vec![0, 1, 2, 6], failed: vec![(7, MirageError::User("x".into()))] };
        assert_eq!(s.line(), "4 rendered, 4 skipped (complete), 1 failed (rendered 3..5, 8; skipped 0..2, 6; failed 7)");
        assert_eq!(Summary::default().line(), "0 rendered, 0 skipped (complete), 0 failed");
    }

    #[test]
    fn a_frames_time_is_its_number_over_the_rate() {
        assert_eq!(frame_time(48, 24.0).unwrap(), 2.0);
        assert!(frame_time(1, 0.0).is_err());
        assert!(frame_time(1, f64::NAN).is_err());
    }
}
