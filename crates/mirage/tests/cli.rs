//! The `mirage` binary as a user runs it: exit codes, files written, errors located.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

fn mirage(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_mirage")).args(args).current_dir(root()).output().expect("the binary runs")
}

fn text(o: &Output) -> String {
    format!("{}{}", String::from_utf8_lossy(&o.stdout), String::from_utf8_lossy(&o.stderr))
}

#[test]
fn run_writes_the_outputs_on_each_backend() {
    for backend in ["cpu", "gpu"] {
        let dir = tempfile::tempdir().unwrap();
        let out = dir.path().to_str().unwrap();
        let o = mirage(&["run", "graphs/checker_over_gradient.ron", "--backend", backend, "--out", out]);
        assert!(o.status.success(), "{}", text(&o));
        let png = mirage_core::io::load_image(&dir.path().join("beauty.png")).unwrap();
        assert_eq!(png.size(), (256, 128));
        let exr = mirage_core::io::load_image(&dir.path().join("linear.exr")).unwrap();
        assert_eq!(exr.size(), (256, 128));
        assert!(text(&o).contains(if backend == "gpu" { "GPU backend on" } else { "CPU backend" }), "{}", text(&o));
    }
}

#[test]
fn auto_says_which_backend_it_used() {
    let dir = tempfile::tempdir().unwrap();
    let o = mirage(&["run", "graphs/checker_over_gradient.ron", "--out", dir.path().to_str().unwrap()]);
    assert!(o.status.success(), "{}", text(&o));
    assert!(text(&o).contains("running graphs/checker_over_gradient.ron on the"), "{}", text(&o));
}

#[test]
fn a_bad_graph_is_located_exits_1_and_leaves_old_outputs_alone() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("beauty.png"), b"old").unwrap();
    let o = mirage(&["run", "tests/graphs/bad/inputs/malformed.ron", "--backend", "cpu", "--out", dir.path().to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(1), "{}", text(&o));
    assert!(text(&o).contains("malformed.ron:7:5"), "{}", text(&o));
    assert_eq!(std::fs::read(dir.path().join("beauty.png")).unwrap(), b"old");
    assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 1, "nothing else written");
}

#[test]
fn a_run_that_fails_midway_writes_nothing() {
    let dir = tempfile::tempdir().unwrap();
    let graph = dir.path().join("g.ron");
    std::fs::write(dir.path().join("broken.png"), b"not a png").unwrap();
    std::fs::write(
        &graph,
        r#"Graph(size: (8, 8), nodes: { "p": ImageFile(path: "broken.png"), "t": Tonemap(input: "p") }, outputs: { "beauty": (from: "t", format: Png8) })"#,
    )
    .unwrap();
    let out = dir.path().join("out");
    let o = mirage(&["run", graph.to_str().unwrap(), "--backend", "cpu", "--out", out.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(1), "{}", text(&o));
    assert!(text(&o).contains("cannot read image"), "{}", text(&o));
    assert!(!out.join("beauty.png").exists());
}

#[test]
fn an_unwritable_output_directory_is_an_environment_error() {
    let o = mirage(&["run", "graphs/checker_over_gradient.ron", "--backend", "cpu", "--out", "/proc/mirage-cannot-write-here"]);
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
}

#[test]
fn plan_json_lists_the_culled_branch_and_a_sound_memory_report() {
    let o = mirage(&["plan", "graphs/unused_branch.ron", "--json"]);
    assert!(o.status.success(), "{}", text(&o));
    let plan: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let culled: Vec<&str> = plan["culled"].as_array().unwrap().iter().map(|v| v.as_str().unwrap()).collect();
    assert_eq!(culled, ["preview", "preview_tm"]);
    // Versioned, with typed values: numbers as numbers, enums as variants, types as objects.
    assert_eq!(plan["schema_version"], 3);
    assert_eq!(plan["outputs"][0]["format"], "Png8");
    let step = |node: &str| plan["steps"].as_array().unwrap().iter().find(|s| s["node"] == node).unwrap().clone();
    assert_eq!(step("ab")["params"]["t"], 0.25);
    assert_eq!(step("display")["params"]["curve"]["variant"], "Aces");
    assert_eq!(step("b")["params"]["pattern"]["fields"]["from"], serde_json::json!([1.0, 0.0, 0.0, 1.0]));
    assert_eq!(plan["resources"][0]["ty"], serde_json::json!({ "kind": "Color", "alpha": "premultiplied", "transfer": "linear" }));
    let m = &plan["memory"];
    let (naive, aliased, bound) = (m["naive_bytes"].as_u64().unwrap(), m["aliased_bytes"].as_u64().unwrap(), m["lower_bound_bytes"].as_u64().unwrap());
    assert!(aliased < naive, "{m}");
    assert!(aliased >= bound, "{m}");
    let dot = mirage(&["plan", "graphs/unused_branch.ron", "--dot"]);
    assert!(String::from_utf8_lossy(&dot.stdout).contains("\"preview\" [label=\"preview\\nMix\", style=dashed"), "{}", text(&dot));
}

#[test]
fn set_overrides_parameters_and_rejects_bad_ones() {
    let o = mirage(&["plan", "graphs/checker_over_gradient.ron", "--set", "display.exposure=2.5", "--json"]);
    assert!(o.status.success(), "{}", text(&o));
    assert!(String::from_utf8_lossy(&o.stdout).contains("\"exposure\": 2.5"), "typed: {}", text(&o));
    let o = mirage(&["plan", "graphs/checker_over_gradient.ron", "--set", "display.curve=Filmic"]);
    assert_eq!(o.status.code(), Some(1));
    assert!(text(&o).contains("--set display.curve:1:1") && text(&o).contains("no variant `Filmic`"), "{}", text(&o));
    let o = mirage(&["plan", "graphs/checker_over_gradient.ron", "--set", "dsplay.exposure=1"]);
    assert_eq!(o.status.code(), Some(1));
    assert!(text(&o).contains("did you mean `display`"), "{}", text(&o));
    let o = mirage(&["plan", "graphs/checker_over_gradient.ron", "--set", "display.exposure=99"]);
    assert_eq!(o.status.code(), Some(1));
    assert!(text(&o).contains("out of range"), "{}", text(&o));
}

#[test]
fn nodes_lists_every_kind_with_defaults() {
    let o = mirage(&["nodes", "--markdown"]);
    assert!(o.status.success());
    let md = String::from_utf8_lossy(&o.stdout);
    for kind in ["ImageFile", "Mix", "Over", "Pattern", "Tonemap"] {
        assert!(md.contains(&format!("## `{kind}`")), "{kind} missing");
    }
    assert!(md.contains("| `t` | float [0, 1] | `0.5` |"), "{md}");
    // Every row of every table has as many cells as its header: a `|` in a cell is escaped.
    let mut columns = None;
    for line in md.lines() {
        if !line.starts_with('|') {
            columns = None;
            continue;
        }
        let cells = line.replace("\\|", "").matches('|').count();
        let expected = *columns.get_or_insert(cells);
        assert_eq!(cells, expected, "a row of another width: {line}");
    }
    assert!(md.contains("Grid \\| Halton"), "the enum's choices, escaped");
}

#[test]
fn check_and_compare() {
    let o = mirage(&["check", "graphs/checker_over_gradient.ron", "graphs/unused_branch.ron"]);
    assert!(o.status.success(), "{}", text(&o));
    let o = mirage(&["check", "tests/graphs/bad/inputs/malformed.ron"]);
    assert_eq!(o.status.code(), Some(1));

    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().to_str().unwrap();
    assert!(mirage(&["run", "graphs/checker_over_gradient.ron", "--backend", "cpu", "--out", out]).status.success());
    let linear = dir.path().join("linear.exr");
    let o = mirage(&["compare", linear.to_str().unwrap(), linear.to_str().unwrap(), "--json"]);
    assert!(o.status.success(), "{}", text(&o));
    let m: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(m["rmse"].as_f64(), Some(0.0));
    assert_eq!(m["flip_mean"].as_f64(), Some(0.0));
    assert!(m["psnr"].is_null() && m["identical"] == true, "an infinite PSNR is null, never a string: {m}");
    // Two different images: every field a number.
    let beauty = dir.path().join("beauty.png");
    let o = mirage(&["compare", linear.to_str().unwrap(), beauty.to_str().unwrap(), "--json"]);
    let m: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert!(m["psnr"].as_f64().is_some_and(f64::is_finite) && m["identical"] == false, "{m}");
    let o = mirage(&["compare", linear.to_str().unwrap(), "graphs/no-such.exr"]);
    assert_eq!(o.status.code(), Some(1));
}

#[test]
fn test_command_reports_and_fails() {
    let o = mirage(&["test", "tests/graphs/bad"]);
    assert!(o.status.success(), "{}", text(&o));
    assert!(String::from_utf8_lossy(&o.stdout).contains(" passed, 0 failed"));
    let dir = tempfile::tempdir().unwrap();
    let t = dir.path().join("t.ron");
    std::fs::write(&t, r#"GraphTest(graph: Graph(size: (4, 4), nodes: { "p": Pattern }, outputs: { "o": "p" }), expect: [Pixel(output: "o", at: (0, 0), value: (1, 0, 0, 1), tolerance: 0.001)])"#).unwrap();
    let o = mirage(&["test", t.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(1), "{}", text(&o));
    assert!(text(&o).contains("cpu: `o` at (0, 0) is [0.5, 0.5, 0.5, 1.0]"), "{}", text(&o));
}

#[test]
fn bench_times_both_backends() {
    let o = mirage(&["bench", "graphs/unused_branch.ron", "--runs", "2"]);
    assert!(o.status.success(), "{}", text(&o));
    let out = String::from_utf8_lossy(&o.stdout);
    assert!(out.contains("CPU backend") && out.contains("GPU backend on") && out.contains("cpu/gpu time ratio"), "{out}");
}

/// Issue 10, finding 1: an output's name becomes its file name, so a name may not leave `--out`.
#[test]
fn output_names_cannot_escape_the_output_directory() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out");
    for (name, shown) in [("../escaped", "../escaped"), ("/abs/path/y", "/abs/path/y"), ("a\\u{0}b", "a\\0b"), ("sub\\\\x", "sub\\\\x")] {
        let graph = dir.path().join("g.ron");
        std::fs::write(&graph, format!("Graph(size: (4, 4), nodes: {{ \"bg\": Pattern }},\n    outputs: {{ \"{name}\": \"bg\" }})")).unwrap();
        for cmd in ["check", "run"] {
            let o = mirage(&[cmd, graph.to_str().unwrap(), "--backend", "cpu", "--out", out.to_str().unwrap()][..if cmd == "check" { 2 } else { 6 }]);
            assert_eq!(o.status.code(), Some(1), "{cmd} {name}: {}", text(&o));
            // An escaped name has no span of its own; ron places the error on its line.
            let at = if name.contains('\\') { "g.ron:2:" } else { "g.ron:2:17: output name" };
            assert!(text(&o).contains(at) && text(&o).contains(&format!("output name `{shown}` is not a plain file name")), "{cmd} {name}: {}", text(&o));
        }
    }
    assert!(!dir.path().join("escaped.exr").exists() && !out.exists(), "nothing was written");
}

/// Issue 10, finding 2: depth and G-buffer attributes are data, written to EXR as they are in
/// memory (they were multiplied by their fourth channel, as if straight alpha were premultiplied).
#[test]
fn gbuffer_outputs_are_written_as_data() {
    let dir = tempfile::tempdir().unwrap();
    let graph = dir.path().join("g.ron");
    std::fs::write(
        &graph,
        r#"Graph(size: (24, 16),
            scene: Scene(
                cameras: { "main": (position: (0, 0, 4), look_at: (0, 0, 0), fov_y: 30, near: 0.1, far: 10) },
                materials: { "m": (base_color: (0.8, 0.2, 0.1)) },
                objects: { "ball": (mesh: Sphere(radius: 0.5), material: "m"), "ball2": (mesh: Sphere(radius: 0.3), material: "m", translate: (0.6, 0, 0)) },
                lights: [],
            ),
            nodes: { "gbuf": Raster },
            outputs: { "depth": "gbuf.depth", "uv": "gbuf.uv", "tangent": "gbuf.tangent" })"#,
    )
    .unwrap();
    for backend in ["cpu", "gpu"] {
        let out = dir.path().join(backend);
        let o = mirage(&["run", graph.to_str().unwrap(), "--backend", backend, "--out", out.to_str().unwrap()]);
        assert!(o.status.success(), "{}", text(&o));
        let registry = mirage::Registry::with_builtins();
        let loaded = mirage::load_graph(&graph, &registry, &[], &Default::default()).unwrap();
        let b = if backend == "cpu" { mirage::Backend::cpu(&registry, None) } else { mirage::Backend::gpu(&registry) }.unwrap();
        let images = b.prepare(loaded.plan.clone()).and_then(|mut e| e.run(&Default::default(), |_, _| {})).unwrap();
        for (name, memory) in images {
            // load_image reads EXR channels as they are stored.
            let file = mirage_core::io::load_image(&out.join(format!("{name}.exr"))).unwrap();
            assert_eq!(file.size(), memory.size());
            let differ = file.pixels().iter().zip(memory.pixels()).position(|(f, m)| f.map(f32::to_bits) != m.map(f32::to_bits));
            assert!(differ.is_none(), "`{name}` differs from memory at pixel {differ:?}");
            // The cases the bug hit: uncovered depth (coverage 0), uv beside an object index > 1.
            if name == "depth" {
                assert!(memory.pixels()[0][0] != 0.0 && file.pixels()[0][0] == memory.pixels()[0][0]);
            }
        }
    }
}

/// Issue 10, finding 8: outputs are a set. A target that cannot be replaced fails the run before
/// any output is renamed, and a killed run's temporary files are cleaned up by the next run.
#[test]
fn outputs_are_written_as_a_set_and_stale_temporaries_are_removed() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path();
    std::fs::write(out.join("beauty.png"), b"old").unwrap();
    std::fs::create_dir(out.join("linear.exr")).unwrap();
    let stale = out.join(".mirage-4294967295-x1y2z3.tmp");
    let live = out.join(format!(".mirage-{}-a1b2c3.tmp", std::process::id()));
    std::fs::write(&stale, b"left by a killed run").unwrap();
    std::fs::write(&live, b"another run's").unwrap();
    let o = mirage(&["run", "graphs/checker_over_gradient.ron", "--backend", "cpu", "--out", out.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
    assert!(text(&o).contains("linear.exr") && text(&o).contains("not a regular file"), "{}", text(&o));
    assert_eq!(std::fs::read(out.join("beauty.png")).unwrap(), b"old", "beauty.png was not replaced");
    assert!(!stale.exists(), "the dead process's temporary file was removed");
    assert!(live.exists(), "a live process's temporary file was left alone");
    let names: Vec<String> = std::fs::read_dir(out).unwrap().map(|e| e.unwrap().file_name().to_string_lossy().into_owned()).collect();
    assert_eq!(names.len(), 3, "no temporary file of this run is left: {names:?}");
}

/// Issue 10, finding 9: each error is printed once with one `error:`, a flood of errors is cut
/// short, and a command-line mistake is the user's (exit 1).
#[test]
fn errors_are_printed_once_and_floods_are_cut_short() {
    let dir = tempfile::tempdir().unwrap();
    let graph = dir.path().join("g.ron");
    std::fs::write(&graph, "Graph(size: (4, 4), nodes: { \"a\": Tonemapp }, outputs: { \"o\": \"a\" })").unwrap();
    let o = mirage(&["check", graph.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(1), "{}", text(&o));
    assert_eq!(text(&o).matches("unknown node kind `Tonemapp`").count(), 1, "printed once: {}", text(&o));
    assert!(!text(&o).contains("error: error"), "{}", text(&o));
    let ids: String = (0..500).map(|_| "\"a\": Pattern, ").collect();
    std::fs::write(&graph, format!("Graph(size: (4, 4), nodes: {{ {ids} }}, outputs: {{ \"o\": \"a\" }})")).unwrap();
    let o = mirage(&["check", graph.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(1));
    assert_eq!(text(&o).matches("duplicate node id").count(), mirage::graph::Diagnostics::SHOWN, "{}", &text(&o)[..2000]);
    assert!(text(&o).contains(&format!("error: {} more errors not shown", 499 - mirage::graph::Diagnostics::SHOWN)));
    let o = mirage(&["run", "--no-such-flag"]);
    assert_eq!(o.status.code(), Some(1), "{}", text(&o));
    let o = mirage(&["--help"]);
    assert_eq!(o.status.code(), Some(0));
}

/// A PNG of `w`×`h` 1-bit grey pixels whose data is one empty IDAT: the header is all a size
/// check may read.
fn png_header_claiming(w: u32, h: u32) -> Vec<u8> {
    fn crc32(bytes: &[u8]) -> u32 {
        let mut crc = !0u32;
        for &b in bytes {
            crc ^= b as u32;
            for _ in 0..8 {
                crc = if crc & 1 != 0 { (crc >> 1) ^ 0xEDB8_8320 } else { crc >> 1 };
            }
        }
        !crc
    }
    let chunk = |kind: &[u8], data: &[u8]| {
        let mut c = (data.len() as u32).to_be_bytes().to_vec();
        let body = [kind, data].concat();
        c.extend(&body);
        c.extend(crc32(&body).to_be_bytes());
        c
    };
    let ihdr = [&w.to_be_bytes()[..], &h.to_be_bytes()[..], &[1, 0, 0, 0, 0]].concat();
    [&b"\x89PNG\r\n\x1a\n"[..], &chunk(b"IHDR", &ihdr), &chunk(b"IDAT", &[]), &chunk(b"IEND", &[])].concat()
}

/// A real 4×4 EXR whose header is patched to claim `w`×`h` (data and display windows).
fn exr_header_claiming(dir: &Path, w: i32, h: i32) -> Vec<u8> {
    let small = dir.join("small.exr");
    let image = mirage_core::RgbaImage::filled(4, 4, [0.5, 0.5, 0.5, 1.0]);
    mirage_core::io::write_image(&small, &image, mirage_core::io::FileFormat::EXR, mirage_core::color::Transfer::Linear, mirage_core::color::Alpha::Premultiplied).unwrap();
    let mut bytes = std::fs::read(&small).unwrap();
    for name in [&b"dataWindow\0box2i\0"[..], &b"displayWindow\0box2i\0"[..]] {
        let at = bytes.windows(name.len()).position(|x| x == name).expect("attribute") + name.len() + 4;
        bytes[at + 8..at + 12].copy_from_slice(&(w - 1).to_le_bytes());
        bytes[at + 12..at + 16].copy_from_slice(&(h - 1).to_le_bytes());
    }
    bytes
}

/// Issue 10, finding 3: image files that claim a huge size are refused from their header, before
/// anything is decoded (they aborted the process), in `run`, `compare` and `check`; only regular
/// files are read.
#[test]
fn image_bombs_are_refused_before_decoding() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    std::fs::write(d.join("bomb.exr"), exr_header_claiming(d, 100_000, 100_000)).unwrap();
    std::fs::write(d.join("bomb.png"), png_header_claiming(20_000, 20_000)).unwrap();
    std::fs::create_dir(d.join("folder.png")).unwrap();
    let limit = format!("more than the limit of {} pixels (raise it with `--limit image-pixels=N`)", mirage_core::inputs::DEFAULT_INPUTS.image_pixels);
    for (file, says) in [("bomb.exr", "100000×100000"), ("bomb.png", "20000×20000"), ("folder.png", "is a directory, not a file")] {
        let graph = d.join("g.ron");
        std::fs::write(&graph, format!("Graph(size: (8, 8), nodes: {{ \"p\": ImageFile(path: \"{file}\") }}, outputs: {{ \"o\": \"p\" }})")).unwrap();
        let o = mirage(&["run", graph.to_str().unwrap(), "--backend", "cpu", "--out", d.join("out").to_str().unwrap()]);
        assert_eq!(o.status.code(), Some(1), "{file}: {}", text(&o));
        assert!(text(&o).contains(says), "{file}: {}", text(&o));
        let path = d.join(file);
        let o = mirage(&["compare", path.to_str().unwrap(), path.to_str().unwrap()]);
        assert_eq!(o.status.code(), Some(1), "{file}: {}", text(&o));
        assert!(text(&o).contains(says) && (file.starts_with("folder") || text(&o).contains(&limit)), "{file}: {}", text(&o));
    }
    let scene = d.join("s.ron");
    std::fs::write(&scene, "Scene(materials: { \"m\": (texture: \"bomb.exr\") }, objects: { \"b\": (mesh: Cube(), material: \"m\") })").unwrap();
    let graph = d.join("g.ron");
    std::fs::write(&graph, "Graph(size: (8, 8), scene: \"s.ron\", nodes: { \"r\": Raster }, outputs: { \"o\": \"r.albedo\" })").unwrap();
    let o = mirage(&["check", graph.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(1), "{}", text(&o));
    assert!(text(&o).contains("s.ron:1:") && text(&o).contains(&limit), "{}", text(&o));
}

/// Issue 10, finding 4: the memory check counts what a run really holds: a 16384² f32 Pattern is
/// 4 GiB of slots, but with its output copy and the buffer it is written from, 12 GiB (it passed
/// the 8 GiB check and needed 8.2 GB). 8192² (1 + 2 GiB) still fits.
#[test]
fn the_memory_limit_counts_output_copies() {
    let dir = tempfile::tempdir().unwrap();
    let graph = dir.path().join("g.ron");
    std::fs::write(&graph, "Graph(size: (16384, 16384), nodes: { \"p\": Pattern }, outputs: { \"o\": \"p\" })").unwrap();
    let o = mirage(&["check", graph.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(1), "{}", text(&o));
    assert!(text(&o).contains("g.ron:1:7: image size 16384×16384 needs 12.0 GiB (4.0 GiB of images, 0 bytes of them the nodes' own, 8.0 GiB of output copies), more than the limit of 8.0 GiB"), "{}", text(&o));
    std::fs::write(&graph, "Graph(size: (8192, 8192), nodes: { \"p\": Pattern }, outputs: { \"o\": \"p\" })").unwrap();
    let o = mirage(&["check", graph.to_str().unwrap()]);
    assert!(o.status.success(), "{}", text(&o));
}

/// Issue 10, finding 9: `.tiff` and extension-less image paths passed `check` and failed in
/// `run`; `check` now reads what the file is, and says so where the graph names it.
#[test]
fn check_reads_image_files_it_cannot_load() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::copy(root().join("graphs/assets/plate.png"), dir.path().join("photo.tiff")).unwrap();
    std::fs::copy(root().join("graphs/assets/plate.png"), dir.path().join("noext")).unwrap();
    std::fs::write(dir.path().join("bomb.png"), png_header_claiming(20_000, 20_000)).unwrap();
    for (file, says) in [("photo.tiff", "unsupported extension `.tiff`"), ("noext", "unsupported extension `.`"), ("bomb.png", "20000×20000")] {
        let graph = dir.path().join("g.ron");
        std::fs::write(&graph, format!("Graph(size: (8, 8), nodes: {{ \"p\": ImageFile(path: \"{file}\") }}, outputs: {{ \"o\": \"p\" }})")).unwrap();
        let o = mirage(&["check", graph.to_str().unwrap()]);
        assert_eq!(o.status.code(), Some(1), "{file}: {}", text(&o));
        assert!(text(&o).contains("g.ron:1:") && text(&o).contains(says), "{file}: {}", text(&o));
    }
}

/// Issue 10, finding 9: `mirage test` on a machine with no GPU adapter fails with exit 2 (the
/// environment), not 1 (the graphs). No Vulkan driver is found when the loader is pointed at none.
#[test]
fn test_without_an_adapter_exits_2() {
    let o = Command::new(env!("CARGO_BIN_EXE_mirage"))
        .args(["test", "tests/graphs/checker_over_gradient.ron"])
        .current_dir(root())
        .env("VK_ICD_FILENAMES", "/nonexistent/icd.json")
        .env("VK_DRIVER_FILES", "/nonexistent/icd.json")
        .output()
        .expect("the binary runs");
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
    assert!(text(&o).contains("the GPU backend could not be opened"), "{}", text(&o));
}

/// Issue 10: with `--sandbox` a graph reads only under its own directory and those
/// `--allow-read` names: not through `..`, an absolute path, a scene file's texture or a link.
#[test]
fn a_sandboxed_graph_reads_only_where_it_is_allowed() {
    let root_dir = tempfile::tempdir().unwrap();
    let (farm, shared) = (root_dir.path().join("job"), root_dir.path().join("shared"));
    std::fs::create_dir_all(&farm).unwrap();
    std::fs::create_dir_all(&shared).unwrap();
    let plate = root().join("graphs/assets/plate.png");
    std::fs::copy(&plate, farm.join("own.png")).unwrap();
    std::fs::copy(&plate, shared.join("secret.png")).unwrap();
    let secret = shared.join("secret.png");
    let image_graph = |path: &str| format!("Graph(size: (8, 8), nodes: {{ \"p\": ImageFile(path: \"{path}\") }}, outputs: {{ \"o\": \"p\" }})");
    let scene_graph = "Graph(size: (8, 8), scene: \"scene.ron\", nodes: { \"g\": Raster }, outputs: { \"o\": \"g.albedo\" })";
    std::fs::write(
        farm.join("scene.ron"),
        "Scene(cameras: { \"main\": (position: (0, 0, 2), look_at: (0, 0, 0)) },\n materials: { \"m\": (texture: \"../shared/secret.png\") },\n objects: { \"o\": (mesh: Plane(size: (1, 1)), material: \"m\") })",
    )
    .unwrap();
    #[cfg(unix)]
    std::os::unix::fs::symlink(&secret, farm.join("link.png")).unwrap();
    let check = |graph: &str, extra: &[&str]| {
        let path = farm.join("g.ron");
        std::fs::write(&path, graph).unwrap();
        let mut args = vec!["check", path.to_str().unwrap()];
        args.extend_from_slice(extra);
        mirage(&args)
    };
    let refused = |o: Output, at: &str| {
        assert_eq!(o.status.code(), Some(1), "{}", text(&o));
        assert!(text(&o).contains("outside the directories this sandboxed run may read") && text(&o).contains(at), "{at}: {}", text(&o));
    };
    // Its own directory is readable; every way out is refused, each located.
    assert!(check(&image_graph("own.png"), &["--sandbox"]).status.success());
    refused(check(&image_graph("../shared/secret.png"), &["--sandbox"]), "g.ron:1:");
    refused(check(&image_graph(secret.to_str().unwrap()), &["--sandbox"]), "g.ron:1:");
    refused(check(scene_graph, &["--sandbox"]), "scene.ron:2:");
    #[cfg(unix)]
    refused(check(&image_graph("link.png"), &["--sandbox"]), "g.ron:1:");
    // Without the sandbox, or with the directory allowed, the same graphs load.
    let shared_dir = shared.to_str().unwrap();
    assert!(check(&image_graph("../shared/secret.png"), &[]).status.success());
    for graph in [image_graph("../shared/secret.png"), image_graph(secret.to_str().unwrap()), scene_graph.to_string()] {
        let o = check(&graph, &["--sandbox", "--allow-read", shared_dir]);
        assert!(o.status.success(), "{graph}: {}", text(&o));
    }
    // A run is refused before it renders, and writes nothing.
    let out = root_dir.path().join("out");
    std::fs::write(farm.join("g.ron"), image_graph("../shared/secret.png")).unwrap();
    let o = mirage(&["run", farm.join("g.ron").to_str().unwrap(), "--backend", "cpu", "--sandbox", "--out", out.to_str().unwrap()]);
    refused(o, "g.ron:1:");
    assert!(!out.exists());
    // `--allow-read` needs `--sandbox`, and a directory that exists.
    assert_eq!(check(&image_graph("own.png"), &["--allow-read", shared_dir]).status.code(), Some(1));
    let o = check(&image_graph("own.png"), &["--sandbox", "--allow-read", root_dir.path().join("missing").to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(1), "{}", text(&o));
    assert!(text(&o).contains("missing"), "{}", text(&o));
}

/// Issue 10: one budget, each limit named in the error with how to raise it, and `--limit`
/// raising or lowering it: image pixels (from the header), a scene's triangles, plan memory.
#[test]
fn limit_sets_each_budget_and_errors_name_it() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    std::fs::copy(root().join("graphs/assets/plate.png"), d.join("plate.png")).unwrap();
    let check = |graph: &str, limits: &[&str]| {
        let path = d.join("g.ron");
        std::fs::write(&path, graph).unwrap();
        let mut args = vec!["check", path.to_str().unwrap()];
        for l in limits {
            args.extend(["--limit", l]);
        }
        mirage(&args)
    };
    let refused = |o: Output, says: &str| {
        assert_eq!(o.status.code(), Some(1), "{}", text(&o));
        assert!(text(&o).contains(says), "{says}: {}", text(&o));
    };
    // The 128×96 plate: over a limit of 100 pixels (located where the graph names it), within 12Ki.
    let image = r#"Graph(size: (8, 8), nodes: { "p": ImageFile(path: "plate.png") }, outputs: { "o": "p" })"#;
    refused(check(image, &["image-pixels=100"]), "g.ron:1:52: node `p`: cannot read image");
    refused(check(image, &["image-pixels=100"]), "128×96, more than the limit of 100 pixels (raise it with `--limit image-pixels=N`)");
    assert!(check(image, &["image-pixels=12Ki"]).status.success());
    // A 16 × 8 sphere has 256 triangles.
    let sphere = r#"Graph(size: (8, 8), scene: Scene(cameras: { "main": (position: (0, 0, 3), look_at: (0, 0, 0)) }, materials: { "m": () }, objects: { "s": (mesh: Sphere(segments: 16, rings: 8), material: "m") }), nodes: { "r": Raster }, outputs: { "o": "r.albedo" })"#;
    refused(check(sphere, &["triangles=100"]), "would have 256 triangles, more than the limit of 100 (raise it with `--limit triangles=N`)");
    assert!(check(sphere, &["triangles=256"]).status.success());
    // 16384² passes with the memory limit raised (check only: nothing is allocated).
    let big = r#"Graph(size: (16384, 16384), nodes: { "p": Pattern }, outputs: { "o": "p" })"#;
    refused(check(big, &[]), "raise the limit with `--limit memory=BYTES`");
    assert!(check(big, &["memory=16Gi"]).status.success());
    refused(check(r#"Graph(size: (64, 64), nodes: { "p": Pattern }, outputs: { "o": "p" })"#, &["memory=1Ki"]), "more than the limit of 1.0 KiB");
    // A million subframes at 1080p is 2.2e12 pixel evaluations a frame: refused before it runs.
    let long = r#"Graph(size: (1920, 1080), nodes: { "p": Pattern, "aa": Accumulate(input: "p", subframes: 1048576) }, outputs: { "o": "aa" })"#;
    refused(check(long, &[]), "g.ron:1:7: 2 steps at 1920×1080 are 2.174e12 pixel evaluations a frame, more than the limit of 1.374e11 (most in `aa`: 1048576 runs of 2.074e6)");
    refused(check(long, &[]), "raise the limit with `--limit work=N`");
    assert!(check(long, &["work=4Ti"]).status.success());
    // Unknown limits and values that are not numbers are usage errors (exit 1).
    refused(check(image, &["pixels=3"]), "no limit `pixels`: expected memory, work, image-pixels or triangles");
    refused(check(image, &["memory=12x"]), "`12x` is not a whole number");
    refused(check(image, &["memory=99999999999Gi"]), "fits 64 bits");
}

/// Issue 10, finding 9: a graph or scene file that is not UTF-8 is located at its first bad byte
/// (1,517 invalid-UTF-8 mutants got no position); a graph "file" that is a device, FIFO or
/// directory is refused, not read (`/dev/zero` would never end).
#[test]
fn graph_files_are_utf8_regular_files_and_errors_say_where() {
    let dir = tempfile::tempdir().unwrap();
    let graph = dir.path().join("g.ron");
    std::fs::write(&graph, b"Graph(size: (8, 8),\n nodes: { \"p\": Pattern(pattern: Constant(color: (1, \xff 1, 1))) }, outputs: { \"o\": \"p\" })").unwrap();
    let o = mirage(&["check", graph.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(1), "{}", text(&o));
    assert!(text(&o).contains("g.ron:2:53: not valid UTF-8 (byte 0xff)"), "{}", text(&o));
    // In a scene file, located there, and where the graph names it.
    std::fs::write(dir.path().join("s.ron"), b"Scene(\n  cam\xffras: {})").unwrap();
    std::fs::write(&graph, "Graph(size: (8, 8), scene: \"s.ron\", nodes: { \"g\": Raster }, outputs: { \"o\": \"g.albedo\" })").unwrap();
    let o = mirage(&["check", graph.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(1), "{}", text(&o));
    assert!(text(&o).contains("g.ron:1:29: scene file:") && text(&o).contains("s.ron:2:6: not valid UTF-8"), "{}", text(&o));
    for (path, says) in [("/dev/zero", "is not a regular file"), (dir.path().to_str().unwrap(), "is a directory, not a file")] {
        let o = mirage(&["check", path]);
        assert_eq!(o.status.code(), Some(1), "{path}: {}", text(&o));
        assert!(text(&o).contains(says), "{path}: {}", text(&o));
    }
}

/// WGSL-only nodes with the stock binary: a graph that names its manifests runs; without them
/// the kinds are unknown, `--plugins` brings them, and `mirage nodes --plugins` documents them.
#[test]
fn the_stock_binary_runs_wgsl_nodes_a_graph_or_the_command_line_names() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().to_str().unwrap();
    for backend in ["cpu", "gpu"] {
        let o = mirage(&["run", "crates/mirage-plugin-example/graphs/zoom_blur.ron", "--backend", backend, "--out", out]);
        assert!(o.status.success(), "{}", text(&o));
        assert_eq!(mirage_core::io::load_image(&dir.path().join("beauty.png")).unwrap().size(), (256, 160));
    }
    // The same graph without its `plugins` line.
    let graph = std::fs::read_to_string(root().join("crates/mirage-plugin-example/graphs/zoom_blur.ron")).unwrap().replace("plugins: [\"../wgsl/\"],", "");
    let plain = dir.path().join("plain.ron");
    std::fs::write(&plain, graph).unwrap();
    let o = mirage(&["check", plain.to_str().unwrap()]);
    assert!(!o.status.success() && text(&o).contains("unknown node kind `ZoomBlur`"), "{}", text(&o));
    let o = mirage(&["check", plain.to_str().unwrap(), "--plugins", "crates/mirage-plugin-example/wgsl"]);
    assert!(o.status.success(), "{}", text(&o));
    let o = mirage(&["nodes", "--plugins", "crates/mirage-plugin-example/wgsl/sepia.ron"]);
    assert!(o.status.success() && text(&o).contains("Sepia") && text(&o).contains("param  amount"), "{}", text(&o));
}

/// A graph's plugins are files it reads: `--sandbox` keeps them inside its directory.
#[test]
fn a_sandboxed_graph_reads_no_plugin_outside_its_directory() {
    let o = mirage(&["check", "--sandbox", "crates/mirage-plugin-example/graphs/zoom_blur.ron"]);
    assert!(!o.status.success(), "{}", text(&o));
    assert!(text(&o).contains("outside the directories"), "{}", text(&o));
    assert!(text(&o).contains("zoom_blur.ron:6:"), "the error points at the graph's `plugins`: {}", text(&o));
}

#[test]
fn an_outputs_format_follows_its_file_name_and_a_contradiction_is_located_at_check() {
    let dir = tempfile::tempdir().unwrap();
    let graph = |name: &str, outputs: &str| {
        let path = dir.path().join(name);
        std::fs::write(&path, format!("Graph(size: (8, 8), nodes: {{ \"a\": Pattern(pattern: Checker(cell: 2)) }},\n  outputs: {{ {outputs} }})")).unwrap();
        path
    };
    let bad = graph("bad.ron", r#""o": (from: "a", format: Png8, file: "o.exr")"#);
    let o = mirage(&["check", bad.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(1));
    assert!(text(&o).contains("bad.ron:2:52: output file `o.exr` is named as Exr but its format is Png8"), "{}", text(&o));
    let unknown = graph("unknown.ron", r#""o": (from: "a", file: "o.tiff")"#);
    let o = mirage(&["check", unknown.to_str().unwrap()]);
    assert!(o.status.code() == Some(1) && text(&o).contains("`.exr` or `.png`"), "{}", text(&o));
    // No format: the name says it.
    let good = graph("good.ron", r#""p": (from: "a", file: "p.png"), "e": (from: "a", file: "E.EXR")"#);
    let out = dir.path().join("out");
    let o = mirage(&["run", good.to_str().unwrap(), "--backend", "cpu", "--out", out.to_str().unwrap()]);
    assert!(o.status.success(), "{}", text(&o));
    assert!(std::fs::read(out.join("p.png")).unwrap().starts_with(b"\x89PNG"), "PNG bytes under the .png name");
    assert!(std::fs::read(out.join("E.EXR")).unwrap().starts_with(&[0x76, 0x2f, 0x31, 0x01]), "EXR bytes under the .EXR name");
}

#[test]
fn a_bad_output_directory_fails_before_anything_renders() {
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("a-file");
    std::fs::write(&file, b"not a folder").unwrap();
    let out = file.join("out");
    let o = mirage(&["run", "graphs/checker_over_gradient.ron", "--backend", "cpu", "--out", out.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
    assert!(text(&o).contains("cannot create output directory") && !text(&o).contains("steps ("), "refused before the run: {}", text(&o));
}

#[test]
fn bench_refuses_zero_runs_and_gpu_probes_print_no_display_noise() {
    let o = mirage(&["bench", "graphs/checker_over_gradient.ron", "--runs", "0"]);
    assert_eq!(o.status.code(), Some(1), "{}", text(&o));
    let dir = tempfile::tempdir().unwrap();
    let o = Command::new(env!("CARGO_BIN_EXE_mirage"))
        .args(["run", "graphs/checker_over_gradient.ron", "--backend", "gpu", "--out", dir.path().to_str().unwrap()])
        .env_remove("XDG_RUNTIME_DIR")
        .current_dir(root())
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", text(&o));
    assert!(!text(&o).contains("XDG_RUNTIME_DIR"), "libwayland's probe message: {}", text(&o));
}
