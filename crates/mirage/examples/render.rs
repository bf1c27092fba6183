//! Loads a graph, renders it on the CPU backend and looks at its outputs; writes them into the
//! directory given as the first argument, if any: `cargo run -p mirage --example render -- out`.

use mirage::core::color::Transfer;
use mirage::{Backend, MirageError, OutputImage, Registry, SubframeContext};

const GRAPH: &str = r#"Graph(
    size: (64, 32),
    nodes: {
        "sky":     Pattern(pattern: Gradient(from: (0.05, 0.1, 0.3), to: (0.9, 0.6, 0.3))),
        "display": Tonemap(input: "sky", curve: PbrNeutral),
    },
    outputs: { "beauty": (from: "display", file: "beauty.png"), "linear": "sky" },
)"#;

fn main() -> Result<(), MirageError> {
    // The built-in node kinds; a plugin adds its own with `registry.register(kind)`.
    let registry = Registry::with_builtins();
    // Parse, validate and compile (`mirage::load_graph(path, …)` for a file).
    let loaded = mirage::load_text("example.ron", GRAPH, &registry)?;

    // Prepare once, render as often as needed (a repeated render reuses every resource).
    let backend = Backend::cpu(&registry, None)?;
    let mut execution = backend.prepare(loaded.plan.clone())?;
    let outputs = execution.render(&SubframeContext::default())?;

    for output in &outputs {
        let (width, height) = output.image.size();
        let linear = output.image.linear_premultiplied().expect("both outputs are colour");
        let mean_red = linear.pixels().iter().map(|p| p[0]).sum::<f32>() / (width * height) as f32;
        println!("{}: {width}×{height}, mean linear red {mean_red:.3}", output.name);
    }
    // Each image says what its values are: the tone-mapped output is sRGB-encoded for display.
    let beauty = outputs.iter().find(|o| o.name == "beauty").expect("an output of the graph");
    assert!(matches!(beauty.image, OutputImage::Color { transfer: Transfer::Srgb, .. }));

    // A mistake in a graph is an error with its place in the text.
    let error = mirage::load_text("typo.ron", GRAPH.replace("Tonemap(", "Tonemapp("), &registry).err().expect("an unknown kind");
    let problem = &error.problems()[0];
    assert_eq!((problem.line, problem.column), (Some(5), Some(20)));
    println!("typo.ron:{}:{}: {}", problem.line.unwrap_or(0), problem.column.unwrap_or(0), problem.message);

    if let Some(dir) = std::env::args_os().nth(1) {
        for path in mirage::write_outputs(&loaded.plan, &outputs, dir.as_ref())? {
            println!("wrote {}", path.display());
        }
    }
    Ok(())
}
