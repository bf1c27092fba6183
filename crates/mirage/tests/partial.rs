//! Split accumulations: the partial sums of any split of a 64-subframe accumulation, merged,
//! equal the single run to 1 ulp of f32 (Float64 and Kahan buffers, both backends), and the
//! merge refuses what does not add up to one run.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..").canonicalize().unwrap()
}

fn text(o: &Output) -> String {
    format!("{}{}", String::from_utf8_lossy(&o.stdout), String::from_utf8_lossy(&o.stderr))
}

/// The gallery scene's torus and box in motion, 64 shutter samples with jitter, and a tone map
/// after the accumulation: the merge must finish the graph past the accumulation.
fn graph(dir: &Path, buffer: &str) -> PathBuf {
    let path = dir.join(format!("blur-{buffer}.ron"));
    let scene = root().join("graphs/scenes/gallery.ron");
    std::fs::write(
        &path,
        format!(
            r#"Graph(
    size: (64, 40),
    scene: {scene:?},
    nodes: {{
        "gbuf":    Raster,
        "lit":     Shade(gbuffer: "gbuf", background: (0.55, 0.65, 0.8, 1)),
        "blur":    Accumulate(input: "lit", subframes: 64, pattern: R2, time: true, shutter: (0, 1), buffer: {buffer}),
        "display": Tonemap(input: "blur", curve: Aces),
    }},
    outputs: {{ "beauty": (from: "display", format: Png8), "linear": "blur" }},
)"#
        ),
    )
    .unwrap();
    path
}

fn mirage(args: &[&str], extra: &[&Path]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_mirage")).args(args).args(extra).output().unwrap()
}

fn ok(o: Output) -> Output {
    assert!(o.status.success(), "{}", text(&o));
    o
}

/// f32 bits in an order where neighbours differ by 1.
fn ordered(x: f32) -> i64 {
    let b = i64::from(x.to_bits() as i32);
    if b < 0 { i64::from(i32::MIN) - b } else { b }
}

/// The largest distance in ulps between two EXR images.
fn ulps(a: &Path, b: &Path) -> i64 {
    let (a, b) = (mirage_core::io::load_data_within(a, 1 << 24).unwrap(), mirage_core::io::load_data_within(b, 1 << 24).unwrap());
    assert_eq!(a.size(), b.size());
    a.pixels().iter().zip(b.pixels()).flat_map(|(p, q)| p.iter().zip(q).map(|(x, y)| (ordered(*x) - ordered(*y)).abs())).max().unwrap()
}

const SPLITS: [&[(u32, u32)]; 4] = [
    &[(0, 63)],
    &[(0, 20), (21, 63)],
    &[(0, 4), (5, 40), (41, 63)],
    &[(0, 0), (1, 9), (10, 12), (13, 30), (31, 31), (32, 50), (51, 63)],
];

fn split_and_merge(backend: &str, buffer: &str, splits: &[&[(u32, u32)]]) {
    let dir = tempfile::tempdir().unwrap();
    let graph = graph(dir.path(), buffer);
    let whole = dir.path().join("whole");
    ok(mirage(&["run", "--backend", backend, "--out"], &[&whole, &graph]));
    for (k, split) in splits.iter().enumerate() {
        let parts: Vec<PathBuf> = split
            .iter()
            .map(|&(a, b)| {
                let part = dir.path().join(format!("split{k}-{a}-{b}"));
                ok(mirage(&["run", "--backend", backend, "--subframes", &format!("{a}..{b}"), "--partial"], &[&part, &graph]));
                part
            })
            .collect();
        // Each manifest states its share of the weights: n/64 of equal weights, together 1.
        let shares: Vec<f64> = parts
            .iter()
            .zip(split.iter())
            .map(|(p, &(a, b))| {
                let m: mirage::partial::Manifest = ron::from_str(&std::fs::read_to_string(p.join("partial.ron")).unwrap()).unwrap();
                assert_eq!((m.first, m.last, m.accumulations.clone()), (a as usize, b as usize, vec![("blur".to_string(), 64)]));
                assert!((m.weights[0] - f64::from(b - a + 1) / 64.0).abs() < 1e-6, "{:?}", m.weights);
                m.weights[0]
            })
            .collect();
        assert!((shares.iter().sum::<f64>() - 1.0).abs() < 1e-6, "{shares:?}");
        let merged = dir.path().join(format!("merged{k}"));
        // The partials in any order.
        let mut order: Vec<&Path> = parts.iter().map(PathBuf::as_path).collect();
        order.reverse();
        let mut args = vec!["merge", "--backend", backend, "--out", merged.to_str().unwrap()];
        args.extend(order.iter().map(|p| p.to_str().unwrap()));
        ok(mirage(&args, &[]));
        let d = ulps(&whole.join("linear.exr"), &merged.join("linear.exr"));
        assert!(d <= 1, "{backend}, {buffer}, {} parts: the merged accumulation is {d} ulps from the single run", split.len());
        let (a, b) = (std::fs::read(whole.join("beauty.png")).unwrap(), std::fs::read(merged.join("beauty.png")).unwrap());
        assert_eq!(a, b, "{backend}, {buffer}, {} parts: the tone-mapped PNG past the accumulation", split.len());
    }
}

#[test]
fn merged_partials_of_any_split_equal_the_single_run_on_the_cpu() {
    split_and_merge("cpu", "Float64", &SPLITS);
    split_and_merge("cpu", "Kahan", &SPLITS[3..]);
}

#[test]
fn merged_partials_of_any_split_equal_the_single_run_on_the_gpu() {
    split_and_merge("gpu", "Kahan", &SPLITS);
}

#[test]
fn an_accumulation_declared_in_half_floats_is_summed_in_f32_and_rounded_once() {
    let dir = tempfile::tempdir().unwrap();
    let graph = graph(dir.path(), "Float64");
    let text = std::fs::read_to_string(&graph).unwrap().replace("buffer: Float64)", "buffer: Float64, format: Rgba16Float)");
    std::fs::write(&graph, text).unwrap();
    let whole = dir.path().join("whole");
    ok(mirage(&["run", "--backend", "cpu", "--out"], &[&whole, &graph]));
    let mut args = vec!["merge".to_string(), "--backend".into(), "cpu".into(), "--out".into(), dir.path().join("merged").display().to_string()];
    for (a, b) in [(0, 4), (5, 40), (41, 63)] {
        let part = dir.path().join(format!("p{a}"));
        ok(mirage(&["run", "--backend", "cpu", "--subframes", &format!("{a}..{b}"), "--partial"], &[&part, &graph]));
        args.push(part.display().to_string());
    }
    ok(mirage(&args.iter().map(String::as_str).collect::<Vec<_>>(), &[]));
    let (a, b) = (mirage_core::io::load_data_within(&whole.join("linear.exr"), 1 << 24).unwrap(), mirage_core::io::load_data_within(&dir.path().join("merged/linear.exr"), 1 << 24).unwrap());
    // One rounding of the merged f32 sum gives the single run's f16 values (every one here; only
    // a sum within an f32 ulp of an f16 tie could round the other way). Partial sums stored in
    // f16, as the accumulation declares its output, put 1,850 of these channels a step off.
    let differ = a.pixels().iter().zip(b.pixels()).flat_map(|(p, q)| p.iter().zip(q)).filter(|(x, y)| x != y).count();
    println!("{differ} of {} channels differ", a.pixels().len() * 4);
    assert_eq!(differ, 0, "the merged f16 image is the single run's");
}

#[test]
fn partials_and_merges_that_do_not_make_one_run_are_refused() {
    let dir = tempfile::tempdir().unwrap();
    let graph = graph(dir.path(), "Float64");
    let part = |name: &str, range: &str, extra: &[&str]| -> (PathBuf, Output) {
        let p = dir.path().join(name);
        let mut args = vec!["run", "--backend", "cpu", "--subframes", range, "--partial"];
        args.push(p.to_str().unwrap());
        args.extend_from_slice(extra);
        args.push(graph.to_str().unwrap());
        let o = mirage(&args, &[]);
        (p, o)
    };
    let (a, o) = part("a", "0..31", &[]);
    ok(o);
    let (b, o) = part("b", "32..63", &[]);
    ok(o);
    let (c, o) = part("c", "30..40", &[]);
    ok(o);
    let (d, o) = part("d", "32..63", &["--set", "display.curve=Reinhard"]);
    ok(o);
    let merge = |parts: &[&Path]| {
        let out = dir.path().join("out");
        let mut args = vec!["merge", "--backend", "cpu", "--out", out.to_str().unwrap()];
        args.extend(parts.iter().map(|p| p.to_str().unwrap()));
        mirage(&args, &[])
    };
    for (parts, says) in [
        (vec![a.as_path()], "subframes 32..63 are in no partial"),
        (vec![b.as_path()], "subframes 0..31 are in no partial"),
        (vec![a.as_path(), b.as_path(), c.as_path()], "overlap"),
        (vec![a.as_path(), d.as_path()], "partials of different runs"),
        (vec![a.as_path(), dir.path()], "is not a complete partial"),
    ] {
        let o = merge(&parts);
        assert_eq!(o.status.code(), Some(1), "{parts:?}: {}", text(&o));
        assert!(text(&o).contains(says), "{parts:?}: {}", text(&o));
    }
    assert!(!dir.path().join("out").join("beauty.png").exists(), "a refused merge writes nothing");
    // A graph changed since its partials were rendered.
    let changed = std::fs::read_to_string(&graph).unwrap().replace("curve: Aces", "curve: Linear");
    std::fs::write(&graph, changed).unwrap();
    let o = merge(&[a.as_path(), b.as_path()]);
    assert!(o.status.code() == Some(1) && text(&o).contains("changed since the partials were rendered"), "{}", text(&o));
    // Ranges past the subframes, and buffers whose sums cannot be split.
    let (_, o) = part("e", "60..64", &[]);
    assert!(o.status.code() == Some(1) && text(&o).contains("has 64 subframes"), "{}", text(&o));
    let (_, o) = part("f", "0..3", &["--set", "blur.buffer=Rgba8Unorm"]);
    assert!(o.status.code() == Some(1) && text(&o).contains("cannot be split"), "{}", text(&o));
    let o = mirage(&["run", "--backend", "cpu", "--partial", "x"], &[&graph]);
    assert_eq!(o.status.code(), Some(1), "--partial needs --subframes: {}", text(&o));
}
