//! `mirage watch`: a graph runs again when it or an image it reads changes, and a broken edit
//! is reported without ending the watch.

use mirage::core::color::{Alpha, Transfer};
use mirage::core::io::{FileFormat, load_image, write_image};
use mirage::core::RgbaImage;
use std::path::Path;
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

/// Kills the watch when the test ends, however it ends.
struct Watching(Child);
impl Drop for Watching {
    fn drop(&mut self) {
        let _ = self.0.kill();
        let _ = self.0.wait();
    }
}

/// Waits up to a minute for `ok` (the machine is shared: a run may take a while to start).
fn wait_for(what: &str, mut ok: impl FnMut() -> bool) {
    let start = Instant::now();
    while !ok() {
        assert!(start.elapsed() < Duration::from_secs(60), "gave up waiting for {what}");
        std::thread::sleep(Duration::from_millis(50));
    }
}

fn plate(dir: &Path, value: f32) {
    write_image(&dir.join("plate.exr"), &RgbaImage::filled(4, 4, [value, value, value, 1.0]), FileFormat::EXR, Transfer::Linear, Alpha::Premultiplied).unwrap();
}

fn graph(dir: &Path, over: &str) {
    let text = format!(r#"Graph(size: (4, 4), nodes: {{ "plate": ImageFile(path: "plate.exr"), "mark": Pattern(pattern: Constant(color: {over})), "o": Over(src: "mark", dst: "plate") }}, outputs: {{ "o": "o" }})"#);
    std::fs::write(dir.join("g.ron"), text).unwrap();
}

#[test]
fn a_watched_graph_runs_again_on_every_change_and_survives_a_broken_edit() {
    let dir = tempfile::tempdir().unwrap();
    plate(dir.path(), 0.25);
    graph(dir.path(), "(0, 0, 0, 0)");
    // The log in the watched folder, read every 50 ms: a stream of events on a file that is
    // not watched must not hold a run back (it once kept the debounce waiting for good).
    let log = dir.path().join("watch.log");
    let child = Command::new(env!("CARGO_BIN_EXE_mirage"))
        .args(["watch", "g.ron", "--backend", "cpu", "--out", "out"])
        .current_dir(dir.path())
        .stdout(Stdio::null())
        .stderr(std::fs::File::create(&log).unwrap())
        .spawn()
        .expect("starts mirage watch");
    let _watching = Watching(child);
    let output = dir.path().join("out/o.exr");
    let red = || load_image(&output).ok().map(|i| i.pixels()[0][0]);
    wait_for("the first run", || red() == Some(0.25));

    // An image the graph reads, replaced (written beside it and renamed, as mirage writes).
    plate(dir.path(), 0.75);
    wait_for("a run after the image changed", || red() == Some(0.75));

    // A broken edit: reported, and the watch goes on.
    std::fs::write(dir.path().join("g.ron"), "Graph(size: (4, 4), nodes: { \"o\": Patern }, outputs: { \"o\": \"o\" })").unwrap();
    wait_for("the error", || std::fs::read_to_string(&log).is_ok_and(|l| l.contains("unknown node kind `Patern`")));
    graph(dir.path(), "(1, 0, 0, 1)");
    wait_for("a run after the graph was fixed", || red() == Some(1.0));
}

/// What the watch watches: besides the graph file, every file its scene names (a texture, an
/// OBJ mesh, the environment) and every path parameter; a file the graph does not name is not.
#[test]
fn the_watched_files_are_every_file_the_graph_and_its_scene_name() {
    let dir = tempfile::tempdir().unwrap();
    let d = std::path::absolute(dir.path()).unwrap();
    plate(&d, 0.5);
    write_image(&d.join("bricks.png"), &RgbaImage::filled(2, 2, [0.5, 0.5, 0.5, 1.0]), FileFormat::Png8, Transfer::Srgb, Alpha::Straight).unwrap();
    write_image(&d.join("sky.exr"), &RgbaImage::filled(4, 2, [1.0; 4]), FileFormat::EXR, Transfer::Linear, Alpha::Premultiplied).unwrap();
    std::fs::write(d.join("tri.obj"), "v 0 0 -2\nv 1 0 -2\nv 0 1 -2\nf 1 2 3\n").unwrap();
    std::fs::write(d.join("unrelated.png"), b"not read").unwrap();
    let graph = r#"Graph(size: (4, 4),
        scene: Scene(
            cameras: { "main": (position: (0, 0, 0), look_at: (0, 0, -1), fov_y: 45, near: 0.1, far: 10) },
            materials: { "m": (texture: "bricks.png") },
            objects: { "tri": (mesh: Obj(path: "tri.obj"), material: "m") },
            environment: "sky.exr",
        ),
        nodes: { "plate": ImageFile(path: "plate.exr"), "g": Raster, "lit": Shade(gbuffer: "g", model: Unlit), "o": Over(src: "lit", dst: "plate") },
        outputs: { "o": "o" })"#;
    std::fs::write(d.join("g.ron"), graph).unwrap();
    let loaded = mirage::load_graph(d.join("g.ron"), &mirage::Registry::with_builtins(), &[], &mirage::Limits::default()).unwrap_or_else(|e| panic!("{e}"));
    let watched = mirage::watch::files_read(&loaded);
    let expected: std::collections::BTreeSet<_> = ["g.ron", "plate.exr", "bricks.png", "tri.obj", "sky.exr"].iter().map(|f| d.join(f)).collect();
    assert_eq!(watched, expected);
}
