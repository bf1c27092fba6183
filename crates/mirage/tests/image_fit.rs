//! An image file of another size than the graph's: fitted as `fit` says with a filter that
//! does not alias, a warning where nothing says how, and a graph that takes its size from it.

use mirage::core::color::{Alpha, Transfer};
use mirage::core::io::{FileFormat, write_image};
use mirage::core::RgbaImage;
use mirage::{Backend, Registry, SubframeContext};
use std::path::Path;

fn graph(size: &str, image: &Path, fit: &str) -> String {
    format!("Graph(size: {size},\n    nodes: {{ \"plate\": ImageFile(path: \"{}\"{fit}) }},\n    outputs: {{ \"o\": \"plate\" }})", image.display())
}

/// 3-pixel black and white stripes (the issue's example), opaque.
fn stripes(dir: &Path) -> std::path::PathBuf {
    let pixels = (0..512 * 4).map(|i| if (i % 512) / 3 % 2 == 0 { [1.0; 4] } else { [0.0, 0.0, 0.0, 1.0] }).collect();
    let path = dir.join("stripes.png");
    write_image(&path, &RgbaImage::from_pixels(512, 4, pixels).unwrap(), FileFormat::Png8, Transfer::Linear, Alpha::Premultiplied).unwrap();
    path
}

#[test]
fn a_downsample_is_filtered_on_both_backends() {
    let dir = tempfile::tempdir().unwrap();
    let text = graph("(100, 4)", &stripes(dir.path()), ", fit: Distort");
    let registry = Registry::with_builtins();
    let loaded = mirage::load_text("fit.ron", text, &registry).unwrap_or_else(|e| panic!("{e}"));
    assert!(loaded.warnings().is_none(), "a fit is stated");
    for backend in [Backend::cpu(&registry, None).unwrap(), Backend::gpu(&registry).expect("a GPU adapter (lavapipe in CI)")] {
        let out = backend.prepare(loaded.plan.clone()).unwrap().render(&SubframeContext::default()).unwrap();
        let row = out[0].image.pixels().row(2).to_vec();
        let (lo, hi) = row.iter().fold((f32::MAX, f32::MIN), |(lo, hi), p| (lo.min(p[0]), hi.max(p[0])));
        // Stripes of 0.59 output pixels cannot be shown: filtered, they are near their mean
        // (0.5, linear); point-sampled (bilinear lookups at output centres) they kept their
        // full contrast of 1.
        assert!(hi - lo < 0.35, "{}: contrast {} after a 512 → 100 downsample", backend.name(), hi - lo);
        let mean = row.iter().map(|p| p[0]).sum::<f32>() / row.len() as f32;
        assert!((mean - 0.5).abs() < 0.03, "{}: mean {mean}", backend.name());
    }
}

#[test]
fn a_real_hdr_probe_keeps_its_light_when_shrunk() {
    let probe = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../graphs/assets/venice_sunset_1k.hdr");
    let registry = Registry::with_builtins();
    let cpu = Backend::cpu(&registry, None).unwrap();
    let render = |size: &str, fit: &str| {
        let loaded = mirage::load_text("probe.ron", graph(size, &probe, fit), &registry).unwrap_or_else(|e| panic!("{e}"));
        cpu.prepare(loaded.plan.clone()).unwrap().render(&SubframeContext::default()).unwrap().remove(0).image.pixels().clone()
    };
    let full = render("\"plate\"", "");
    assert_eq!(full.size(), (1024, 512), "the graph's size is the file's");
    let small = render("(128, 64)", ", fit: Distort, filter: Box");
    let mean = |i: &RgbaImage| i.pixels().iter().map(|p| f64::from(p[0] + p[1] + p[2])).sum::<f64>() / i.pixels().len() as f64;
    // A box filter keeps the mean light (to f32 sums); HDR values above 1 survive (the sun).
    assert!((mean(&small) / mean(&full) - 1.0).abs() < 1e-3, "{} against {}", mean(&small), mean(&full));
    assert!(small.pixels().iter().any(|p| p[0] > 1.0), "HDR values are not clamped");
}

#[test]
fn a_size_that_differs_without_a_fit_is_a_located_warning() {
    let dir = tempfile::tempdir().unwrap();
    let image = stripes(dir.path());
    let registry = Registry::with_builtins();
    let loaded = mirage::load_text("warn.ron", graph("(100, 4)", &image, ""), &registry).unwrap_or_else(|e| panic!("{e}"));
    let warnings = loaded.warnings().expect("a warning");
    let w = &warnings.problems[0];
    assert_eq!((w.line, w.node.as_deref()), (Some(2), Some("plate")));
    assert!(w.message.contains("is 512×4, the graph 100×4: it is scaled to the graph's size, its aspect ratio distorted"), "{}", w.message);
    assert!(warnings.plain().starts_with("warning: warn.ron:2:"), "{}", warnings.plain());
    // The same size, a stated fit, or the size taken from the file: no warning.
    for (size, fit) in [("(512, 4)", ""), ("(100, 4)", ", fit: Fit"), ("\"plate\"", "")] {
        let loaded = mirage::load_text("ok.ron", graph(size, &image, fit), &registry).unwrap_or_else(|e| panic!("{e}"));
        assert!(loaded.warnings().is_none(), "{size} {fit}");
    }
}

#[test]
fn a_size_from_a_node_names_one_that_has_a_size() {
    let registry = Registry::with_builtins();
    let message = |text: &str| mirage::load_text("size.ron", text, &registry).err().map(|e| e.problems()[0].message.clone()).unwrap_or_default();
    assert!(message(r#"Graph(size: "plat", nodes: { "plate": Pattern }, outputs: { "o": "plate" })"#).contains("`size: \"plat\"` names no node"));
    assert!(message(r#"Graph(size: "plate", nodes: { "plate": Pattern }, outputs: { "o": "plate" })"#).contains("a `Pattern` has no size of its own"));
}

#[test]
fn check_and_run_print_the_warning_and_succeed() {
    let dir = tempfile::tempdir().unwrap();
    let image = stripes(dir.path());
    std::fs::write(dir.path().join("g.ron"), graph("(100, 4)", &image, "")).unwrap();
    for args in [&["check", "g.ron"][..], &["run", "g.ron", "--backend", "cpu", "--out", "out"]] {
        let o = std::process::Command::new(env!("CARGO_BIN_EXE_mirage")).args(args).current_dir(dir.path()).env("NO_COLOR", "1").output().unwrap();
        let stderr = String::from_utf8_lossy(&o.stderr);
        assert!(o.status.success(), "{args:?}: {stderr}");
        assert!(stderr.contains("warning: g.ron:2:") && stderr.contains("it is scaled to the graph's size"), "{args:?}: {stderr}");
    }
}
