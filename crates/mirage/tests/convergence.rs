//! The convergence rates the README states, asserted: errors measured at several mesh
//! resolutions or subframe counts on the CPU backend, and the log-log slope fitted by least
//! squares. The scenes are `mirage chart vertex-fog` and `mirage chart accum-patterns`'s, at
//! smaller sizes so the tests stay fast. The measured errors and slopes are printed with
//! `--nocapture`.

use mirage::backend::Backend;
use mirage::chart::{aa_graph, vertex_fog_graph};
use mirage::core::RgbaImage;
use mirage::core::metrics::compare;
use mirage::{Registry, load_text};

/// Runs a graph on the CPU backend and returns its outputs.
fn run(backend: &Backend, registry: &Registry, text: String) -> Vec<(String, RgbaImage)> {
    let loaded = load_text("convergence.ron", text, &registry).unwrap_or_else(|e| panic!("{e}"));
    backend.prepare(loaded.plan).and_then(|mut e| e.run(&Default::default(), |_, _| {})).unwrap_or_else(|e| panic!("{e}"))
}

fn output<'a>(images: &'a [(String, RgbaImage)], name: &str) -> &'a RgbaImage {
    &images.iter().find(|(n, _)| n == name).unwrap_or_else(|| panic!("no output {name}")).1
}

fn rmse(a: &RgbaImage, b: &RgbaImage) -> f64 {
    compare(a, b).expect("same size").rmse
}

fn show(points: &[(f64, f64)]) -> String {
    points.iter().map(|(x, y)| format!("{x}: {y:.2e}")).collect::<Vec<_>>().join(", ")
}

/// Least-squares slope of log y against log x.
fn slope(points: &[(f64, f64)]) -> f64 {
    let n = points.len() as f64;
    let (lx, ly): (Vec<f64>, Vec<f64>) = points.iter().map(|&(x, y)| (x.ln(), y.ln())).unzip();
    let (mx, my) = (lx.iter().sum::<f64>() / n, ly.iter().sum::<f64>() / n);
    let sxy: f64 = lx.iter().zip(&ly).map(|(x, y)| (x - mx) * (y - my)).sum();
    let sxx: f64 = lx.iter().map(|x| (x - mx) * (x - mx)).sum();
    sxy / sxx
}


/// RMSE of per-vertex against per-pixel fog for each subdivision n (cell size h = 16/n).
fn vertex_fog_errors(mode: &str, ns: &[u32]) -> Vec<(f64, f64)> {
    let registry = Registry::with_builtins();
    let backend = Backend::cpu(&registry, None).expect("CPU backend");
    ns.iter()
        .map(|&n| {
            let images = run(&backend, &registry, vertex_fog_graph(n, mode, (128, 80)));
            (n as f64, rmse(output(&images, "per_vertex"), output(&images, "per_pixel")))
        })
        .collect()
}

#[test]
fn per_vertex_exp_and_exp2_fog_converge_as_h_squared() {
    // Interpolating a smooth f linearly across a triangle errs by O(h²) (the second derivative
    // times h²/8): the error falls as n⁻², n the subdivisions. Band ±0.3 around −2.
    for (name, mode) in [("Exp", "Exp(density: 0.05)"), ("Exp2", "Exp2(density: 0.045)")] {
        let points = vertex_fog_errors(mode, &[4, 8, 16, 32, 64]);
        let s = slope(&points);
        println!("per-vertex {name} fog: {}: slope {s:.3}", show(&points));
        assert!((s + 2.0).abs() <= 0.3, "{name}: per-vertex fog error falls as n^{s:.2}, not n^-2");
    }
}

#[test]
fn per_vertex_linear_fog_converges_as_stated_in_the_readme() {
    // f is linear in eye z, which perspective-correct interpolation reproduces exactly: the
    // error is all in the rows of triangles where f has a kink (d = start, d = end). Here the
    // kinks lie 0.065 (start) and 0.027 (end, n ≥ 16) world units from a row of vertices at
    // every subdivision, so in those rows the error stays ~δ/(end − start) while the rows
    // narrow as h: RMSE ∝ √h, slope −½. Band ±0.15.
    let points = vertex_fog_errors("Linear(start: 4, end: 45)", &[4, 8, 16, 32, 64]);
    let s = slope(&points);
    println!("per-vertex Linear fog: {}: slope {s:.3}", show(&points));
    assert!((s + 0.5).abs() <= 0.15, "Linear: per-vertex fog error falls as n^{s:.2}, not n^-0.5");
}

#[test]
fn per_vertex_linear_fog_with_kinks_anywhere_converges_as_h_to_the_1_5() {
    // With the kinks at no particular place relative to the mesh, the error in a straddling
    // row is O(h) over O(h) of the image: mean RMSE² ∝ h³, RMSE ∝ h^1.5. One placement's error
    // depends on where its kinks fall within their rows, so the mean square is over placements
    // spread by the R2 sequence (start in [4, 6), end in [30, 44)). Band ±0.3 around −1.5.
    let ns = [4, 8, 16, 32, 64];
    let mut mean_square = vec![0.0f64; ns.len()];
    let placements = 8;
    for k in 1..=placements {
        let u = |a: f64| (k as f64 * a).fract();
        let (start, end) = (4.0 + 2.0 * u(0.618_033_988_749_895), 30.0 + 14.0 * u(0.754_877_666_246_693));
        let points = vertex_fog_errors(&format!("Linear(start: {start:.4}, end: {end:.4})"), &ns);
        println!("per-vertex Linear(start: {start:.2}, end: {end:.2}): {}: slope {:.3}", show(&points), slope(&points));
        for (m, (_, e)) in mean_square.iter_mut().zip(&points) {
            *m += e * e / placements as f64;
        }
    }
    let points: Vec<(f64, f64)> = ns.iter().zip(&mean_square).map(|(&n, m)| (n as f64, m.sqrt())).collect();
    let s = slope(&points);
    println!("per-vertex Linear fog, RMS over placements: {}: slope {s:.3}", show(&points));
    assert!((s + 1.5).abs() <= 0.3, "Linear with kinks anywhere: per-vertex fog error falls as n^{s:.2}, not n^-1.5");
}


#[test]
fn antialiasing_error_falls_with_the_subframes_as_stated_in_the_readme() {
    let registry = Registry::with_builtins();
    let backend = Backend::cpu(&registry, None).expect("CPU backend");
    let render = |acc: &str| run(&backend, &registry, aa_graph(acc)).remove(0).1;
    let truth = render("subframes: 1024, pattern: Stratified(seed: 99), buffer: Float64");
    let ns = [4usize, 16, 64, 256];
    let mut slopes = Vec::new();
    for (name, pattern) in [("Grid", "Grid"), ("Halton", "Halton"), ("R2", "R2"), ("Stratified", "Stratified(seed: 1)"), ("Random", "Random(seed: 1)")] {
        let points: Vec<(f64, f64)> = ns.iter().map(|&n| (n as f64, rmse(&render(&format!("subframes: {n}, pattern: {pattern}")), &truth))).collect();
        let s = slope(&points);
        println!("anti-aliasing {name:<10}: {}: slope {s:.3}", show(&points));
        slopes.push((name, s));
    }
    for (name, s) in slopes {
        if name == "Random" {
            assert!((s + 0.5).abs() <= 0.15, "Random: error falls as N^{s:.2}");
        } else {
            assert!((s + 0.75).abs() <= 0.15, "{name}: error falls as N^{s:.2}");
        }
    }
}
