//! A plan as a picture (SVG): the Graphviz export of [`mirage_graph::dot`] laid out by
//! layout-rs, so that no Graphviz install is needed. The DOT text stays the one description of
//! what the picture shows: culled nodes dashed, varying nodes shaded, fused steps outlined in
//! blue and named by their pass.

use crate::MirageError;
use layout::backends::svg::SVGWriter;
use layout::gv::{DotParser, GraphBuilder};
use mirage_graph::{Graph, Plan};

/// The SVG picture of `plan` (compiled from `graph`).
pub fn plan_svg(graph: &Graph, plan: &Plan) -> Result<String, MirageError> {
    let dot = mirage_graph::dot::to_dot(graph, plan);
    let ast = DotParser::new(&dot).process().map_err(|e| MirageError::Internal(format!("plan picture: the DOT export does not parse: {e}")))?;
    // layout-rs asserts on shapes it cannot place; a plan it cannot draw is reported, not a crash.
    let drawn = std::panic::catch_unwind(move || {
        let mut builder = GraphBuilder::new();
        builder.visit_graph(&ast);
        let mut picture = builder.get();
        let mut svg = SVGWriter::new();
        picture.do_it(false, false, false, &mut svg);
        svg.finalize()
    });
    drawn.map_err(|_| MirageError::Internal("plan picture: the layout failed".into()))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_node_and_output_of_a_plan_is_drawn_and_fused_steps_are_named() {
        let registry = crate::Registry::with_builtins();
        let text = r#"Graph(size: (16, 16), nodes: {
            "a": Pattern(pattern: Checker(cell: 4)),
            "b": Mix(a: "a", b: "a", t: 0.5),
            "c": Tonemap(input: "b"),
            "unused": Tonemap(input: "a"),
        }, outputs: { "final": (from: "c") })"#;
        let loaded = crate::load_text("t.ron", text.to_string(), &registry).expect("loads");
        let svg = plan_svg(&loaded.graph, &loaded.plan).expect("drawn");
        assert!(svg.starts_with("<svg") || svg.contains("<svg"), "an SVG document");
        for label in ["Pattern", "Mix", "Tonemap", "unused", "final"] {
            assert!(svg.contains(label), "{label} is drawn");
        }
        assert_eq!(loaded.plan.fused.len(), 1, "b and c fuse");
        assert!(svg.contains("fused pass 0"), "the fused steps are named");
    }
}
