//! An example plugin crate: adds the `Invert` node kind to mirage without touching mirage's
//! own crates. A program that wants it registers it next to the built-ins:
//!
//! ```
//! let mut registry = mirage::Registry::with_builtins();
//! registry.register(mirage_plugin_example::invert()).unwrap();
//! assert!(registry.specs.get("Invert").is_some());
//! ```
//!
//! `wgsl/` beside this crate holds WGSL-only nodes (a manifest and a WGSL file each, no Rust).

use mirage::core::PixelFormat;
use mirage::core::composite::mix;
use mirage::{NodeKind, NodeSpec, OutputFormat, PixelWgsl, PortPattern, PortType, pixel_node};

mirage::node_params! {
    /// `Invert`'s parameters.
    pub struct InvertParams {
        /// 0 keeps the input, 1 inverts fully
        #[range(0.0, 1.0)]
        amount: f32 = 1.0,
    }
}

/// `Invert(input, amount)`: blends premultiplied colour towards its inverse under the same
/// alpha, `(a − r, a − g, a − b, a)`. Per-pixel: it fuses with its neighbours on both backends.
pub fn invert() -> NodeKind {
    let spec = NodeSpec::new("Invert", "Inverts colour under its alpha, blended by `amount` (an example plugin node).")
        .input("input", PortPattern::COLOR, "linear premultiplied colour")
        .output("out", PortType::COLOR, OutputFormat::Fixed(PixelFormat::Rgba32Float), "the inverted colour");
    let wgsl = PixelWgsl { library: include_str!("invert.wgsl"), function: "invert_pixel" };
    pixel_node(spec, wgsl, |p: &InvertParams, [c]| inverted(c, p.amount))
}

/// The formula, once: the CPU calls it, `invert.wgsl` mirrors it.
pub fn inverted(c: [f32; 4], amount: f32) -> [f32; 4] {
    mix(c, [c[3] - c[0], c[3] - c[1], c[3] - c[2], c[3]], amount)
}
