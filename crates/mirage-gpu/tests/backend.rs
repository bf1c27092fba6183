//! The backend on its own, with node kinds defined here the way a plugin crate would: errors
//! come back as `NodeError`s (never panics), pipelines are cached, every format reads back.
//! A missing adapter fails these tests; it never skips them.

use mirage_core::PixelFormat;
use mirage_gpu::{FullscreenPass, GpuBackend, GpuContext, GpuNode, GpuNodes, GpuPass, shader_source, wgpu};
use mirage_graph::{
    Limits, NodeError, NodeErrorKind, NodeSpec, OutputFormat, ParamSpec, Plan, PortPattern, PortType, Registry, Step,
    compile_text,
};
use std::path::Path;
use std::sync::{Arc, Mutex, MutexGuard, OnceLock};

/// `Fill`: a uniform colour. `Coords`: (x, y) of the pixel into R32Float (red) or colour.
const TEST_WGSL: &str = r#"
struct Fill { color: vec4<f32> }
@group(0) @binding(0) var<uniform> fill: Fill;
@group(0) @binding(1) var input0: texture_2d<f32>;

@fragment fn fs_fill() -> @location(0) vec4<f32> { return fill.color; }
@fragment fn fs_coords(@builtin(position) position: vec4<f32>) -> @location(0) vec4<f32> {
    let p = vec2<f32>(pixel_of(position));
    return vec4<f32>(p.x, p.y, 0.0, 1.0);
}
@fragment fn fs_copy(@builtin(position) position: vec4<f32>) -> @location(0) vec4<f32> {
    return textureLoad(input0, pixel_of(position), 0);
}
"#;

fn specs() -> Registry {
    let fmt = || ParamSpec::pixel_format(PixelFormat::Rgba32Float, &PixelFormat::ALL[..3]);
    let color_out = || OutputFormat::FromParam;
    let mut r = Registry::default();
    let kinds = [
        NodeSpec::new("Fill", "").output("out", PortType::COLOR, color_out(), "").param(ParamSpec::color("color", [0.0; 4], "")).param(fmt()),
        NodeSpec::new("Coords", "").output("out", PortType::COLOR, color_out(), "").param(fmt()),
        NodeSpec::new("ScalarCoords", "").output("out", PortType::Scalar, OutputFormat::Fixed(PixelFormat::R32Float), ""),
        // Draws its input into its own output: the input is a copy of a pool slot.
        NodeSpec::new("Copy", "").input("input", PortPattern::COLOR, "").output("out", PortType::COLOR, color_out(), "").param(fmt()),
        NodeSpec::new("Broken", "a shader that does not compile").output("out", PortType::COLOR, color_out(), "").param(fmt()),
        NodeSpec::new("Misbehaving", "samples its own render target").output("out", PortType::COLOR, color_out(), "").param(fmt()),
        NodeSpec::new("CpuOnly", "no GPU implementation").output("out", PortType::COLOR, color_out(), "").param(fmt()),
    ];
    for k in kinds {
        r.register(k).expect("distinct kinds");
    }
    r
}

struct Pass {
    pass: FullscreenPass,
    uniforms: Vec<u8>,
    /// Misbehaving: bind the output as its own input.
    self_input: bool,
}

impl GpuNode for Pass {
    fn encode(&mut self, pass: &mut GpuPass<'_>) -> Result<(), NodeError> {
        let target = pass.output(0)?;
        let inputs: Vec<&wgpu::TextureView> = if self.self_input {
            vec![target]
        } else {
            pass.inputs.iter().map(|i| i.ok_or_else(|| NodeError::internal(&pass.step.node, "unconnected"))).collect::<Result<_, _>>()?
        };
        self.pass.draw(pass, &self.uniforms, &inputs, target)
    }
}

fn factory(entry: &'static str, inputs: usize, broken: bool, self_input: bool) -> mirage_gpu::GpuFactory {
    Arc::new(move |step: &Step, plan: &Plan, gpu: &GpuContext| -> Result<Box<dyn GpuNode>, NodeError> {
        let uniforms: Vec<u8> = if entry == "fs_fill" && !broken {
            let c = step.params.color("color").map_err(|e| NodeError::param(&step.node, e))?;
            bytemuck::cast_slice(&c).to_vec()
        } else {
            Vec::new()
        };
        let source = if broken { shader_source("@fragment fn fs_broken() -> @location(0) vec4<f32> { return nope; }") } else { shader_source(TEST_WGSL) };
        let pass = FullscreenPass::new(gpu, &step.node, &source, entry, inputs, uniforms.len() as u64, plan.output_format(step, 0))?;
        Ok(Box::new(Pass { pass, uniforms, self_input }))
    })
}

fn gpu() -> MutexGuard<'static, GpuBackend> {
    static GPU: OnceLock<Result<Mutex<GpuBackend>, String>> = OnceLock::new();
    let init = || {
        let mut nodes = GpuNodes::default();
        nodes.insert("Fill", factory("fs_fill", 0, false, false));
        nodes.insert("Coords", factory("fs_coords", 0, false, false));
        nodes.insert("ScalarCoords", factory("fs_coords", 0, false, false));
        nodes.insert("Copy", factory("fs_copy", 1, false, false));
        nodes.insert("Broken", factory("fs_broken", 0, true, false));
        nodes.insert("Misbehaving", factory("fs_copy", 1, false, true));
        GpuBackend::new(nodes).map(Mutex::new).map_err(|e| e.to_string())
    };
    match GPU.get_or_init(init) {
        Ok(m) => m.lock().unwrap_or_else(|p| p.into_inner()),
        Err(e) => panic!("the GPU backend is required for these tests: {e}"),
    }
}

fn plan(size: (u32, u32), nodes: &str, outputs: &str) -> Arc<Plan> {
    let reg = specs();
    let text = format!("Graph(size: ({}, {}), nodes: {{ {nodes} }}, outputs: {{ {outputs} }})", size.0, size.1);
    Arc::new(compile_text("t.ron", &text, Path::new("."), &reg, &Limits::default()).unwrap_or_else(|e| panic!("{e}")))
}

fn run(plan: Arc<Plan>) -> Result<Vec<(String, mirage_core::RgbaImage)>, NodeError> {
    gpu().prepare(plan)?.run(&Default::default(), |_, _| {})
}

#[test]
fn the_device_is_headless_and_reports_itself() {
    let gpu = gpu();
    let name = gpu.adapter_name();
    println!("adapter: {name}, max dimension {}", gpu.max_dimension());
    assert!(name.contains(" via "), "{name}");
    assert!(gpu.max_dimension() >= 8192);
}

#[test]
fn every_format_reads_back_at_odd_widths() {
    let color = (0.25, 0.5, 0.75, 1.0);
    for (w, h) in [(1, 1), (63, 2), (65, 3), (257, 5)] {
        for format in ["Rgba32Float", "Rgba16Float", "Rgba8Unorm"] {
            let p = plan((w, h), &format!(r#""f": Fill(color: {color:?}, format: {format}), "c": Coords(format: {format})"#), r#""fill": "f", "coords": "c""#);
            let out = run(p).unwrap_or_else(|e| panic!("{w}×{h} {format}: {e}"));
            let expected = PixelFormat::from_name(format).expect("format").quantize_pixel([0.25, 0.5, 0.75, 1.0]);
            assert!(out[0].1.pixels().iter().all(|&p| p == expected), "{w}×{h} {format}: {:?}", out[0].1.get(0, 0));
            if format != "Rgba8Unorm" {
                // Pixel coordinates are exact in f16 up to 2048: a row-stride error would show.
                for (x, y) in [(0, 0), (w - 1, 0), (0, h - 1), (w - 1, h - 1), (w / 2, h / 2)] {
                    assert_eq!(out[1].1.get(x, y), Some([x as f32, y as f32, 0.0, 1.0]), "{w}×{h} {format} at ({x}, {y})");
                }
            }
        }
    }
}

#[test]
fn r32float_reads_back_as_red() {
    let out = run(plan((257, 4), r#""s": ScalarCoords()"#, r#""s": "s""#)).expect("run");
    assert_eq!(out[0].1.get(200, 3), Some([200.0, 0.0, 0.0, 1.0]));
}

#[test]
fn pipelines_are_cached_per_entry_and_format() {
    let gpu = gpu();
    let before = gpu.context().pipelines().stats();
    // Two Fill nodes with one format share one pipeline; a new format adds one more.
    let p = plan((8, 8), r#""a": Fill(color: (1, 0, 0, 1), format: Rgba8Unorm), "b": Fill(color: (0, 1, 0, 1), format: Rgba8Unorm), "c": Fill(format: Rgba16Float)"#, r#""a": "a", "b": "b", "c": "c""#);
    let mut exec = gpu.prepare(p.clone()).expect("prepare");
    let after = gpu.context().pipelines().stats();
    assert!(after.pipelines <= before.pipelines + 2, "{before:?} → {after:?}");
    let out = exec.run(&Default::default(), |_, _| {}).expect("run");
    assert_eq!(out[0].1.get(3, 3), Some([1.0, 0.0, 0.0, 1.0]));
    assert_eq!(out[1].1.get(3, 3), Some([0.0, 1.0, 0.0, 1.0]), "each node has its own uniform buffer");
    drop(gpu.prepare(p).expect("prepare again"));
    exec.run(&Default::default(), |_, _| {}).expect("run again");
    assert_eq!(gpu.context().pipelines().stats(), after, "nothing is built per run or per execution");
}

#[test]
fn a_kind_without_a_gpu_implementation_is_a_user_error() {
    let Err(e) = run(plan((8, 8), r#""x": CpuOnly()"#, r#""x": "x""#)) else { panic!("CpuOnly ran on the GPU") };
    assert_eq!(e.kind, NodeErrorKind::User);
    assert!(e.message.contains("CpuOnly") && e.node == "x", "{e}");
}

#[test]
fn a_shader_that_fails_to_compile_is_an_error_and_is_not_cached() {
    let gpu = gpu();
    let modules = gpu.context().pipelines().stats().modules;
    for _ in 0..2 {
        let Err(e) = gpu.prepare(plan((8, 8), r#""x": Broken()"#, r#""x": "x""#)) else { panic!("a broken shader was accepted") };
        println!("{e}");
        assert_eq!(e.kind, NodeErrorKind::Internal);
        assert_eq!(e.node, "x");
        assert_eq!(gpu.context().pipelines().stats().modules, modules);
    }
}

#[test]
fn a_validation_error_while_encoding_is_an_error_and_the_device_survives() {
    let Err(e) = run(plan((8, 8), r#""x": Misbehaving()"#, r#""x": "x""#)) else { panic!("sampling the render target passed validation") };
    println!("{e}");
    assert_eq!(e.kind, NodeErrorKind::Internal);
    assert_eq!(e.node, "x", "the failing step is named");
    let out = run(plan((8, 8), r#""f": Fill(color: (0, 0, 1, 1)), "c": Copy(input: "f")"#, r#""c": "c""#)).expect("the device still works");
    assert_eq!(out[0].1.get(7, 7), Some([0.0, 0.0, 1.0, 1.0]));
}

#[test]
fn images_larger_than_the_device_allows_are_a_user_error() {
    // The graph layer refuses sizes beyond its own limit; build the plan by hand.
    let mut p = (*plan((8, 8), r#""f": Fill()"#, r#""f": "f""#)).clone();
    p.size = (gpu().max_dimension() + 1, 8);
    let Err(e) = gpu().prepare(Arc::new(p)) else { panic!("an oversized plan was prepared") };
    assert_eq!(e.kind, NodeErrorKind::User, "{e}");
}
