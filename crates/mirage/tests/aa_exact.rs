//! Edge anti-aliasing against the exact covered area of each pixel (`mirage::aa_truth`, clipped
//! in f64, independent of the rasteriser): no pattern beats the floor N equal-weight subframes
//! impose, the stratified patterns approach it, independent samples fall as 1/√N, many
//! subframes converge on the truth, and both backends measure the same.

use mirage::Registry;
use mirage::aa_truth::{COUNTS, edge_error, floor, graph, msaa_error, pattern_errors, truth, uniform_floor};
use mirage::backend::Backend;
use mirage::bump_truth::fitted_rate;
use std::path::Path;

fn render(registry: &Registry, backend: &Backend, accumulate: &str) -> mirage::core::RgbaImage {
    let plan = mirage::graph::compile_text("aa.ron", &graph(accumulate), Path::new("."), &registry.specs, &Default::default()).unwrap_or_else(|e| panic!("{e}"));
    let mut images = backend.prepare(std::sync::Arc::new(plan)).unwrap().run(&Default::default(), |_, _| {}).unwrap();
    images.pop().unwrap().1
}

#[test]
fn no_pattern_beats_the_floor_and_the_stratified_ones_fall_faster_than_random() {
    let registry = Registry::with_builtins();
    let exact = truth().unwrap();
    assert!(exact.iter().filter(|&&c| c > 0.0 && c < 1.0).count() > 300, "the scene has edges");
    let cpu = Backend::cpu(&registry, None).unwrap();
    let errors = pattern_errors(&registry, &cpu, &exact).unwrap();
    for (name, points) in &errors {
        for &(n, e) in points {
            // A pixel of N equal-weight subframes holds k/N: nothing can come closer (f32 sums
            // of 1/N may, by 1e-6 levels).
            assert!(e >= floor(&exact, n) - 1e-6, "{name} at N = {n}: {e} levels, below the floor {}", floor(&exact, n));
        }
    }
    let rate = |name: &str| {
        let points: Vec<(f64, f64)> = errors.iter().find(|(n, _)| *n == name).unwrap().1.iter().filter(|p| p.0 >= 4).map(|&(n, e)| (n as f64, e)).collect();
        -fitted_rate(&points)
    };
    // Independent samples: the error of a mean, 1/√N (measured 0.52).
    assert!((0.4..0.65).contains(&rate("Random")), "Random falls at rate {}", rate("Random"));
    // Randomised stratification on an edge: the variance of a jittered or scrambled (0, 2)
    // estimate falls as N^(−3/2), its RMS as N^(−3/4) (measured: Stratified 0.79, Sobol 0.74).
    for name in ["Stratified", "Sobol"] {
        assert!((0.65..0.9).contains(&rate(name)), "{name} falls at rate {}", rate(name));
    }
    // The deterministic sets have no such law, but every one beats independent samples
    // (measured: Grid 0.75, RotatedGrid 0.67, Halton 0.77, R2 0.76).
    for name in ["Grid", "RotatedGrid", "Halton", "R2"] {
        assert!(rate(name) > 0.6, "{name} falls at rate {}", rate(name));
    }
    let at = |name: &str, n: usize| errors.iter().find(|(p, _)| *p == name).unwrap().1.iter().find(|p| p.0 == n).unwrap().1;
    assert!(at("Sobol", 256) < 0.3 * at("Random", 256));
    // The floor falls as 1/N and is near 255/(N·√12) for edges spread over every level.
    for n in [16, 64, 256] {
        assert!((floor(&exact, n) / uniform_floor(n) - 1.0).abs() < 0.15, "floor at {n}: {} against {}", floor(&exact, n), uniform_floor(n));
    }
}

/// Many subframes converge on the exact coverage (a truth off by a fraction of a pixel, or
/// mirrored, would leave an error that does not fall), on both backends alike.
#[test]
fn many_subframes_converge_on_the_exact_coverage_on_both_backends() {
    let registry = Registry::with_builtins();
    let exact = truth().unwrap();
    let cpu = Backend::cpu(&registry, None).unwrap();
    let gpu = Backend::gpu(&registry).expect("a GPU adapter (lavapipe where there is no GPU)");
    let dense = render(&registry, &cpu, "subframes: 1024, pattern: Sobol(seed: 3), buffer: Rgba32Float");
    let e = edge_error(&dense, &exact);
    assert!(e < 0.6, "1024 Sobol subframes are {e} levels from the exact coverage");
    // Away from the edges the image is exactly covered or empty.
    let inner = exact.iter().zip(dense.pixels()).filter(|(c, _)| **c == 0.0 || **c >= 1.0 - 1e-9).map(|(c, p)| (f64::from(p[0]) - c.min(1.0)).abs()).fold(0.0, f64::max);
    assert!(inner < 1e-6, "a pixel off the edges differs by {inner}");
    for pattern in ["Grid", "Sobol(seed: 1)"] {
        let accumulate = format!("subframes: 16, pattern: {pattern}, buffer: Rgba32Float");
        let (a, b) = (edge_error(&render(&registry, &cpu, &accumulate), &exact), edge_error(&render(&registry, &gpu, &accumulate), &exact));
        assert!((a - b).abs() < 0.05 * a, "{pattern}: CPU {a} and GPU {b} levels");
    }
    assert!(COUNTS.contains(&256));
    // 4× MSAA's four samples: above the floor of 4, alike on both backends (measured 21.9
    // levels, RotatedGrid's 4 subframes 23.5: the standard positions are a rotated grid too).
    let (a, b) = (msaa_error(&registry, &cpu, &exact).unwrap(), msaa_error(&registry, &gpu, &exact).unwrap());
    assert!(a >= floor(&exact, 4) && (a - b).abs() < 0.05 * a, "MSAA: CPU {a}, GPU {b} levels");
}
