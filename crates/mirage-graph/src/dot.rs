//! Graphviz export of a graph with its plan: culled nodes dashed, varying nodes shaded, each
//! fused pass a box around its steps.

use crate::graph::Graph;
use crate::plan::Plan;
use std::fmt::Write;

pub fn to_dot(graph: &Graph, plan: &Plan) -> String {
    let mut out = String::from("digraph mirage {\n  rankdir=LR;\n  node [shape=box, fontname=\"monospace\"];\n");
    let quote = |s: &str| s.replace('\\', "\\\\").replace('"', "\\\"");
    for n in graph.dag.node_indices() {
        let node = &graph.dag[n];
        let step = plan.steps.iter().position(|s| s.node == node.id);
        let mut style = match step.map(|s| &plan.steps[s]) {
            None => ", style=dashed, color=gray".to_string(),
            Some(s) if !s.varying.is_empty() => format!(", style=filled, fillcolor=lightyellow, tooltip=\"varies with {}\"", s.varying.names().join("+")),
            Some(_) => String::new(),
        };
        // Fused steps are also marked on the node itself, for renderers without clusters.
        let fused = step.and_then(|s| plan.fused.iter().position(|p| p.steps.contains(&s)));
        let mut label = format!("{}\\n{}", quote(&node.id), node.spec.kind);
        if let Some(pass) = fused {
            style.push_str(", color=steelblue");
            let _ = write!(label, "\\nfused pass {pass}");
        }
        let _ = writeln!(out, "  \"{}\" [label=\"{label}\"{style}];", quote(&node.id));
    }
    for e in graph.dag.edge_indices() {
        let (a, b) = graph.dag.edge_endpoints(e).expect("edge exists");
        let w = graph.dag[e];
        let label = format!("{} → {}", graph.dag[a].spec.outputs[w.from_port].name, graph.dag[b].spec.inputs[w.to_input].name);
        let _ = writeln!(out, "  \"{}\" -> \"{}\" [label=\"{}\"];", quote(&graph.dag[a].id), quote(&graph.dag[b].id), quote(&label));
    }
    for (i, pass) in plan.fused.iter().enumerate() {
        let _ = writeln!(out, "  subgraph cluster_fused_{i} {{\n    label=\"fused pass\"; style=rounded; color=steelblue;");
        for &s in &pass.steps {
            let _ = writeln!(out, "    \"{}\";", quote(&plan.steps[s].node));
        }
        out.push_str("  }\n");
    }
    for o in &graph.outputs {
        let _ = writeln!(out, "  \"out:{0}\" [label=\"{0}\", shape=oval];", quote(&o.name));
        let _ = writeln!(out, "  \"{}\" -> \"out:{}\";", quote(&graph.dag[o.from.node].id), quote(&o.name));
    }
    out.push_str("}\n");
    out
}
