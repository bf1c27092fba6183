//! Every WGSL file in the top-level `shaders/` parses and validates with naga, composed with
//! common.wgsl exactly as the nodes compose it (and after the techniques its first line names
//! with "compiled after X.wgsl" or "compiled after X.wgsl and Y.wgsl", for one that builds on
//! others; "Y.wgsl's pixel library" takes only the pixel-library section named Y).

use std::path::Path;

fn validate(name: &str, source: &str) -> Result<(), String> {
    let module = naga::front::wgsl::parse_str(source).map_err(|e| format!("{name}: {}", e.emit_to_string(source)))?;
    naga::valid::Validator::new(naga::valid::ValidationFlags::all(), naga::valid::Capabilities::default())
        .validate(&module)
        .map_err(|e| format!("{name}: {}", e.emit_to_string(source)))?;
    Ok(())
}

#[test]
fn every_shader_validates_with_naga() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../shaders");
    let mut names: Vec<String> = std::fs::read_dir(&dir)
        .unwrap_or_else(|e| panic!("cannot list {}: {e}", dir.display()))
        .map(|entry| entry.expect("readable directory entry").file_name().to_string_lossy().into_owned())
        .filter(|n| n.ends_with(".wgsl"))
        .collect();
    names.sort();
    for expected in ["common.wgsl", "composite.wgsl", "image_file.wgsl", "pattern.wgsl", "tonemap.wgsl"] {
        assert!(names.iter().any(|n| n == expected), "shaders/{expected} is missing (found {names:?})");
    }
    let failures: Vec<String> = names
        .iter()
        .filter_map(|name| {
            let text = std::fs::read_to_string(dir.join(name)).expect("readable shader");
            // The pixel functions of pixel nodes (mirage_nodes::pixel_node) read a `params` that
            // only the node's parameter struct declares: their nodes' tests build the modules.
            if text.lines().take(3).any(|l| l.contains("pixel nodes")) {
                return None;
            }
            // A technique compiled after others says so on its first line ("compiled after X.wgsl"
            // or "compiled after X.wgsl and Y.wgsl", in order).
            let after = text.lines().next().and_then(|l| l.split("compiled after ").nth(1)).and_then(|r| r.split(',').next());
            let base = |b: &str| match b.trim().strip_suffix("'s pixel library") {
                // pixel_library reads the nodes' `include_str!` shaders, which are 'static.
                Some(file) => mirage_gpu::pixel_library(String::leak(std::fs::read_to_string(dir.join(file)).expect("readable base shader")), file.trim_end_matches(".wgsl")).to_owned(),
                None => std::fs::read_to_string(dir.join(b.trim())).expect("readable base shader"),
            };
            let bases: Vec<String> = after.map_or(Vec::new(), |a| a.split(" and ").map(base).collect());
            let text = bases.iter().map(|b| format!("{b}\n")).collect::<String>() + &text;
            let source = if name == "common.wgsl" { text } else { mirage_gpu::shader_source(&text) };
            validate(name, &source).err()
        })
        .collect();
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

#[test]
fn a_broken_shader_fails_validation() {
    assert!(validate("broken", &mirage_gpu::shader_source("fn f() -> f32 { return undefined_name; }")).is_err());
}
