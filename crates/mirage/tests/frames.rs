//! Frame sequences as a render farm runs them: `mirage run GRAPH --frames A..B` names each
//! frame's files, skips complete frames, and a run killed part-way then rerun leaves the same
//! bytes as one that was never interrupted, on both backends.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};
use std::time::{Duration, Instant};

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

/// The motion-blur example: the torus spins and the box slides, so every frame differs; two
/// outputs per frame (a PNG and an EXR), written as a set.
const GRAPH: &str = "graphs/accum_motion_blur.ron";

fn run_frames(backend: &str, range: &str, out: &Path) -> Command {
    let mut c = Command::new(env!("CARGO_BIN_EXE_mirage"));
    c.args(["run", GRAPH, "--backend", backend, "--frames", range, "--fps", "4", "--out"]).arg(out).current_dir(root());
    c
}

fn text(o: &Output) -> String {
    format!("{}{}", String::from_utf8_lossy(&o.stdout), String::from_utf8_lossy(&o.stderr))
}

/// Asserts that `a` and `b` hold the same files with the same bytes, naming what differs.
fn same_files(a: &Path, b: &Path, what: &str) {
    let (fa, fb) = (files(a), files(b));
    let names = |f: &[(String, Vec<u8>)]| f.iter().map(|(n, _)| n.clone()).collect::<Vec<_>>();
    assert_eq!(names(&fa), names(&fb), "{what}: the same files");
    let differ: Vec<&String> = fa.iter().zip(&fb).filter(|(x, y)| x.1 != y.1).map(|(x, _)| &x.0).collect();
    assert!(differ.is_empty(), "{what}: these files differ: {differ:?}");
}

/// Every file in `dir`, by name, with its bytes.
fn files(dir: &Path) -> Vec<(String, Vec<u8>)> {
    let mut f: Vec<(String, Vec<u8>)> = std::fs::read_dir(dir).unwrap().map(|e| e.unwrap()).map(|e| (e.file_name().into_string().unwrap(), std::fs::read(e.path()).unwrap())).collect();
    f.sort();
    f
}

#[test]
fn frames_are_named_by_number_and_each_is_its_own_moment() {
    let dir = tempfile::tempdir().unwrap();
    let o = run_frames("cpu", "0..2", dir.path()).output().unwrap();
    assert!(o.status.success(), "{}", text(&o));
    let names: Vec<String> = files(dir.path()).into_iter().map(|(n, _)| n).collect();
    assert_eq!(names, ["beauty.0000.png", "beauty.0001.png", "beauty.0002.png", "linear.0000.exr", "linear.0001.exr", "linear.0002.exr"]);
    assert!(text(&o).contains("frames 0..2: 3 rendered, 0 skipped (complete), 0 failed"), "{}", text(&o));
    // Each frame is rendered at frame / fps: the same as `--time` of that moment, and frames differ.
    let single = tempfile::tempdir().unwrap();
    let o = Command::new(env!("CARGO_BIN_EXE_mirage")).args(["run", GRAPH, "--backend", "cpu", "--time", "0.5", "--out"]).arg(single.path()).current_dir(root()).output().unwrap();
    assert!(o.status.success(), "{}", text(&o));
    let frame2 = std::fs::read(dir.path().join("beauty.0002.png")).unwrap();
    assert_eq!(std::fs::read(single.path().join("beauty.png")).unwrap(), frame2, "frame 2 at 4 fps is time 0.5");
    assert_ne!(std::fs::read(dir.path().join("beauty.0001.png")).unwrap(), frame2, "the scene moves between frames");
}

#[test]
fn a_killed_sequence_rerun_skips_complete_frames_and_ends_with_the_uninterrupted_bytes() {
    for backend in ["cpu", "gpu"] {
        let range = "0..9";
        let whole = tempfile::tempdir().unwrap();
        let o = run_frames(backend, range, whole.path()).output().unwrap();
        assert!(o.status.success(), "{backend}: {}", text(&o));

        // Kill a run once its third frame is on disk.
        let killed = tempfile::tempdir().unwrap();
        let mut child = run_frames(backend, range, killed.path()).stdout(std::process::Stdio::null()).stderr(std::process::Stdio::null()).spawn().unwrap();
        let started = Instant::now();
        while !killed.path().join("linear.0002.exr").exists() && started.elapsed() < Duration::from_secs(60) {
            std::thread::sleep(Duration::from_millis(2));
        }
        child.kill().unwrap();
        child.wait().unwrap();
        let before = files(killed.path());
        let complete: Vec<&str> = ["0000", "0001", "0002"].into_iter().filter(|f| before.iter().any(|(n, _)| n == &format!("linear.{f}.exr"))).collect();
        assert_eq!(complete.len(), 3, "{backend}: frames 0 to 2 were written before the kill");
        let mtimes = |dir: &Path| -> Vec<(String, std::time::SystemTime)> {
            let mut m: Vec<_> = std::fs::read_dir(dir).unwrap().map(|e| e.unwrap()).map(|e| (e.file_name().into_string().unwrap(), e.metadata().unwrap().modified().unwrap())).collect();
            m.sort();
            m
        };
        let first_three: Vec<_> = mtimes(killed.path()).into_iter().filter(|(n, _)| n.contains(".0000.") || n.contains(".0001.") || n.contains(".0002.")).collect();

        let o = run_frames(backend, range, killed.path()).output().unwrap();
        assert!(o.status.success(), "{backend}: {}", text(&o));
        for f in 0..3 {
            assert!(text(&o).contains(&format!("frame {f}: complete, skipped")), "{backend}: {}", text(&o));
        }
        // Where the kill fell decides how many more were complete; all ten frames are there now.
        assert!(text(&o).contains("0 failed"), "{backend}: {}", text(&o));
        same_files(killed.path(), whole.path(), &format!("{backend}: the rerun ends with the uninterrupted run's bytes (and no temporary file)"));
        let after: Vec<_> = mtimes(killed.path()).into_iter().filter(|(n, _)| n.contains(".0000.") || n.contains(".0001.") || n.contains(".0002.")).collect();
        assert_eq!(after, first_three, "{backend}: complete frames were not written again");

        // A frame missing one of its files is incomplete: rendered again, whole.
        std::fs::remove_file(killed.path().join("linear.0004.exr")).unwrap();
        let o = run_frames(backend, range, killed.path()).output().unwrap();
        assert!(text(&o).contains("1 rendered, 9 skipped (complete), 0 failed (rendered 4; skipped 0..3, 5..9)"), "{backend}: {}", text(&o));
        same_files(killed.path(), whole.path(), backend);

        // --force renders what is complete.
        let o = run_frames(backend, "3..4", killed.path()).arg("--force").output().unwrap();
        assert!(text(&o).contains("2 rendered, 0 skipped (complete), 0 failed"), "{backend}: {}", text(&o));
    }
}

#[test]
fn a_frame_pattern_on_the_command_line_names_every_output() {
    let dir = tempfile::tempdir().unwrap();
    let o = run_frames("cpu", "1..2", dir.path()).args(["--frame-pattern", "shot_{name}_##.{ext}"]).output().unwrap();
    assert!(o.status.success(), "{}", text(&o));
    let names: Vec<String> = files(dir.path()).into_iter().map(|(n, _)| n).collect();
    assert_eq!(names, ["shot_beauty_01.png", "shot_beauty_02.png", "shot_linear_01.exr", "shot_linear_02.exr"]);
    let o = run_frames("cpu", "1..2", dir.path()).args(["--frame-pattern", "../{name}.#.{ext}"]).output().unwrap();
    assert!(o.status.code() == Some(1) && text(&o).contains("inside --out"), "{}", text(&o));
    assert_eq!(files(dir.path()).len(), 4, "nothing more written");
}

#[test]
fn bad_ranges_and_rates_are_the_users_mistakes() {
    let dir = tempfile::tempdir().unwrap();
    for (args, says) in [
        (vec!["--frames", "5..2"], "empty"),
        (vec!["--frames", "x"], "not a frame number"),
        (vec!["--frames", "1..2", "--fps", "0"], "--fps must be a positive number"),
        (vec!["--frames", "1..2", "--time", "1"], "cannot be used with"),
        (vec!["--fps", "30"], "--frames"),
    ] {
        let o = Command::new(env!("CARGO_BIN_EXE_mirage")).args(["run", GRAPH, "--backend", "cpu", "--out"]).arg(dir.path()).args(&args).current_dir(root()).output().unwrap();
        assert_eq!(o.status.code(), Some(1), "{args:?}: {}", text(&o));
        assert!(text(&o).contains(says), "{args:?}: {}", text(&o));
    }
    assert!(std::fs::read_dir(dir.path()).unwrap().next().is_none(), "nothing written");
}
