//! The GPU backend's own baseline: each scene as a minimal hand-written wgpu program, what
//! lavapipe can do with no framework around it. One pipeline, one forward render pass per frame
//! (per subframe for accumulation: additive blending with a constant 1/16 weight into an
//! Rgba16Float target, then one pass converting it to Rgba8), a copy to a buffer, map, and the
//! 8-bit pixels copied out to host memory. Buffers, textures, pipelines and bind groups are made
//! once; a frame records one command encoder and submits it once.

use crate::scenes::{self, accum_sphere, fog_floor};
use glam::{Mat4, Vec3};
use std::sync::{Arc, Mutex, mpsc};
use wgpu::util::DeviceExt;

/// A device opened as mirage-gpu opens its own: Vulkan first (lavapipe where there is no GPU).
pub struct Gpu {
    pub device: wgpu::Device,
    pub queue: wgpu::Queue,
    pub adapter: String,
    errors: Arc<Mutex<Vec<String>>>,
}

impl Gpu {
    pub fn new() -> Result<Gpu, String> {
        let mut tried = Vec::new();
        for backends in [wgpu::Backends::VULKAN, wgpu::Backends::all()] {
            let instance = wgpu::Instance::new(wgpu::InstanceDescriptor {
                backends,
                flags: wgpu::InstanceFlags::from_env_or_default(),
                ..wgpu::InstanceDescriptor::new_without_display_handle()
            });
            let options = wgpu::RequestAdapterOptions { power_preference: wgpu::PowerPreference::HighPerformance, ..Default::default() };
            let adapter = match pollster::block_on(instance.request_adapter(&options)) {
                Ok(a) => a,
                Err(e) => {
                    tried.push(format!("{backends:?}: {e}"));
                    continue;
                }
            };
            let info = adapter.get_info();
            let required_limits = wgpu::Limits::default().using_resolution(adapter.limits());
            let desc = wgpu::DeviceDescriptor { label: Some("peer baseline"), required_limits, ..Default::default() };
            let (device, queue) = pollster::block_on(adapter.request_device(&desc)).map_err(|e| format!("cannot open the device on {}: {e}", info.name))?;
            // wgpu's default handler panics; record instead and report after the frame.
            let errors = Arc::new(Mutex::new(Vec::new()));
            let log = errors.clone();
            device.on_uncaptured_error(Arc::new(move |e: wgpu::Error| log.lock().unwrap_or_else(|p| p.into_inner()).push(e.to_string())));
            return Ok(Gpu { device, queue, adapter: format!("{} via {:?}", info.name, info.backend), errors });
        }
        Err(format!("no GPU adapter ({}); install Mesa's Vulkan drivers (Debian: mesa-vulkan-drivers)", tried.join("; ")))
    }

    /// Fails with whatever wgpu reported since the last check.
    fn check(&self, what: &str) -> Result<(), String> {
        let errors = std::mem::take(&mut *self.errors.lock().unwrap_or_else(|p| p.into_inner()));
        if errors.is_empty() { Ok(()) } else { Err(format!("wgpu baseline, {what}: {}", errors.join("; "))) }
    }
}

/// One scene, set up: `frame` renders it once and leaves its RGBA8 pixels (row 0 at the top,
/// linear values as the framebuffer holds them) in `pixels`.
pub trait Baseline {
    fn frame(&mut self, gpu: &Gpu, pixels: &mut Vec<u8>) -> Result<(), String>;
}

/// Sets a scene's program up on `gpu` at (width, height).
pub type Build = fn(&Gpu, (u32, u32)) -> Result<Box<dyn Baseline>, String>;

const DEPTH: wgpu::TextureFormat = wgpu::TextureFormat::Depth32Float;

fn texture(gpu: &Gpu, label: &str, size: (u32, u32), format: wgpu::TextureFormat, usage: wgpu::TextureUsages) -> wgpu::TextureView {
    gpu.device
        .create_texture(&wgpu::TextureDescriptor {
            label: Some(label),
            size: wgpu::Extent3d { width: size.0, height: size.1, depth_or_array_layers: 1 },
            mip_level_count: 1,
            sample_count: 1,
            dimension: wgpu::TextureDimension::D2,
            format,
            usage,
            view_formats: &[],
        })
        .create_view(&wgpu::TextureViewDescriptor::default())
}

/// The Rgba8Unorm colour target a frame ends in, and the buffer it is read back through.
struct Readback {
    texture: wgpu::Texture,
    view: wgpu::TextureView,
    buffer: wgpu::Buffer,
    size: (u32, u32),
    padded_row: u32,
}

impl Readback {
    fn new(gpu: &Gpu, size: (u32, u32)) -> Result<Readback, String> {
        let max = gpu.device.limits().max_texture_dimension_2d;
        if size.0 > max || size.1 > max {
            return Err(format!("{}×{} is larger than the device's largest texture ({max})", size.0, size.1));
        }
        let padded_row = (size.0 * 4).next_multiple_of(wgpu::COPY_BYTES_PER_ROW_ALIGNMENT);
        let bytes = padded_row as u64 * size.1 as u64;
        if bytes > gpu.device.limits().max_buffer_size {
            return Err(format!("{}×{} needs a {bytes}-byte readback buffer, more than the device allows", size.0, size.1));
        }
        let texture = gpu.device.create_texture(&wgpu::TextureDescriptor {
            label: Some("baseline rgba8"),
            size: wgpu::Extent3d { width: size.0, height: size.1, depth_or_array_layers: 1 },
            mip_level_count: 1,
            sample_count: 1,
            dimension: wgpu::TextureDimension::D2,
            format: wgpu::TextureFormat::Rgba8Unorm,
            usage: wgpu::TextureUsages::RENDER_ATTACHMENT | wgpu::TextureUsages::COPY_SRC,
            view_formats: &[],
        });
        let view = texture.create_view(&wgpu::TextureViewDescriptor::default());
        let buffer = gpu.device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("baseline readback"),
            size: bytes,
            usage: wgpu::BufferUsages::COPY_DST | wgpu::BufferUsages::MAP_READ,
            mapped_at_creation: false,
        });
        Ok(Readback { texture, view, buffer, size, padded_row })
    }

    /// Copies the target into the buffer, submits `encoder`, waits, and unpads the rows into
    /// `pixels`.
    fn finish(&self, gpu: &Gpu, mut encoder: wgpu::CommandEncoder, pixels: &mut Vec<u8>) -> Result<(), String> {
        encoder.copy_texture_to_buffer(
            wgpu::TexelCopyTextureInfo { texture: &self.texture, mip_level: 0, origin: wgpu::Origin3d::ZERO, aspect: wgpu::TextureAspect::All },
            wgpu::TexelCopyBufferInfo {
                buffer: &self.buffer,
                layout: wgpu::TexelCopyBufferLayout { offset: 0, bytes_per_row: Some(self.padded_row), rows_per_image: Some(self.size.1) },
            },
            wgpu::Extent3d { width: self.size.0, height: self.size.1, depth_or_array_layers: 1 },
        );
        gpu.queue.submit([encoder.finish()]);
        let (done, result) = mpsc::channel();
        self.buffer.map_async(wgpu::MapMode::Read, .., move |r| {
            let _ = done.send(r);
        });
        gpu.device.poll(wgpu::PollType::wait_indefinitely()).map_err(|e| format!("waiting for the GPU failed: {e}"))?;
        gpu.check("frame")?;
        match result.try_recv() {
            Ok(Ok(())) => {}
            Ok(Err(e)) => return Err(format!("cannot map the readback buffer: {e}")),
            Err(_) => return Err("the readback buffer was not mapped".into()),
        }
        let row = self.size.0 as usize * 4;
        pixels.clear();
        pixels.reserve(row * self.size.1 as usize);
        {
            let data = self.buffer.get_mapped_range(..).map_err(|e| format!("cannot read the readback buffer: {e}"))?;
            for src in data.chunks(self.padded_row as usize).take(self.size.1 as usize) {
                pixels.extend_from_slice(&src[..row]);
            }
        }
        self.buffer.unmap();
        Ok(())
    }
}

fn shader(gpu: &Gpu, label: &str, source: &str) -> wgpu::ShaderModule {
    gpu.device.create_shader_module(wgpu::ShaderModuleDescriptor { label: Some(label), source: wgpu::ShaderSource::Wgsl(source.into()) })
}

fn depth_state() -> wgpu::DepthStencilState {
    wgpu::DepthStencilState {
        format: DEPTH,
        depth_write_enabled: Some(true),
        depth_compare: Some(wgpu::CompareFunction::Less),
        stencil: Default::default(),
        bias: Default::default(),
    }
}

const POSITION: [wgpu::VertexAttribute; 1] = wgpu::vertex_attr_array![0 => Float32x3];

fn position_buffer() -> wgpu::VertexBufferLayout<'static> {
    wgpu::VertexBufferLayout { array_stride: 12, step_mode: wgpu::VertexStepMode::Vertex, attributes: &POSITION }
}

fn depth_attachment(view: &wgpu::TextureView) -> Option<wgpu::RenderPassDepthStencilAttachment<'_>> {
    Some(wgpu::RenderPassDepthStencilAttachment {
        view,
        depth_ops: Some(wgpu::Operations { load: wgpu::LoadOp::Clear(1.0), store: wgpu::StoreOp::Discard }),
        stencil_ops: None,
    })
}

fn uniform_entry(dynamic: bool, visibility: wgpu::ShaderStages, size: u64) -> wgpu::BindGroupLayoutEntry {
    wgpu::BindGroupLayoutEntry {
        binding: 0,
        visibility,
        ty: wgpu::BindingType::Buffer { ty: wgpu::BufferBindingType::Uniform, has_dynamic_offset: dynamic, min_binding_size: wgpu::BufferSize::new(size) },
        count: None,
    }
}

// ---- scene (a): an unlit floor under exp2 fog, forward shaded ------------------------------------

const FOG_WGSL: &str = r#"
struct Fog { clip_from_eye: mat4x4<f32>, eye_from_world: mat4x4<f32>, color: vec4<f32>, fog_color: vec4<f32>, density: f32 }
@group(0) @binding(0) var<uniform> u: Fog;
struct Out { @builtin(position) clip: vec4<f32>, @location(0) eye_z: f32 }
@vertex fn vs(@location(0) p: vec3<f32>) -> Out {
    let eye = u.eye_from_world * vec4<f32>(p, 1.0);
    return Out(u.clip_from_eye * eye, eye.z);
}
@fragment fn fs(i: Out) -> @location(0) vec4<f32> {
    let d = u.density * abs(i.eye_z);
    let f = clamp(exp(-d * d), 0.0, 1.0);
    return vec4<f32>(mix(u.fog_color.rgb, u.color.rgb, f), 1.0);
}
"#;

#[repr(C)]
#[derive(Clone, Copy, bytemuck::Pod, bytemuck::Zeroable)]
struct FogUniform {
    clip_from_eye: [[f32; 4]; 4],
    eye_from_world: [[f32; 4]; 4],
    color: [f32; 4],
    fog_color: [f32; 4],
    /// density, then padding to the WGSL struct's 16-byte size.
    density: [f32; 4],
}

struct FogFloor {
    pipeline: wgpu::RenderPipeline,
    group: wgpu::BindGroup,
    vertices: wgpu::Buffer,
    indices: wgpu::Buffer,
    depth: wgpu::TextureView,
    out: Readback,
}

pub fn fog_floor(gpu: &Gpu, size: (u32, u32)) -> Result<Box<dyn Baseline>, String> {
    let out = Readback::new(gpu, size)?;
    let uniform = FogUniform {
        clip_from_eye: scenes::projection(fog_floor::FOV_Y, size, fog_floor::NEAR, fog_floor::FAR).to_cols_array_2d(),
        eye_from_world: Mat4::look_to_rh(Vec3::ZERO, Vec3::NEG_Z, Vec3::Y).to_cols_array_2d(),
        color: [fog_floor::COLOR[0], fog_floor::COLOR[1], fog_floor::COLOR[2], 1.0],
        // OpenGL's default fog colour.
        fog_color: [0.0; 4],
        density: [fog_floor::DENSITY, 0.0, 0.0, 0.0],
    };
    let d = &gpu.device;
    let buffer = d.create_buffer_init(&wgpu::util::BufferInitDescriptor {
        label: Some("fog uniform"),
        contents: bytemuck::bytes_of(&uniform),
        usage: wgpu::BufferUsages::UNIFORM,
    });
    let vertices = d.create_buffer_init(&wgpu::util::BufferInitDescriptor {
        label: Some("floor"),
        contents: bytemuck::cast_slice(&fog_floor::CORNERS),
        usage: wgpu::BufferUsages::VERTEX,
    });
    let indices = d.create_buffer_init(&wgpu::util::BufferInitDescriptor {
        label: Some("floor"),
        contents: bytemuck::cast_slice(&fog_floor::INDICES),
        usage: wgpu::BufferUsages::INDEX,
    });
    let layout = d.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
        label: Some("fog"),
        entries: &[uniform_entry(false, wgpu::ShaderStages::VERTEX | wgpu::ShaderStages::FRAGMENT, size_of::<FogUniform>() as u64)],
    });
    let group = d.create_bind_group(&wgpu::BindGroupDescriptor {
        label: Some("fog"),
        layout: &layout,
        entries: &[wgpu::BindGroupEntry { binding: 0, resource: buffer.as_entire_binding() }],
    });
    let module = shader(gpu, "fog", FOG_WGSL);
    let pipeline_layout =
        d.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor { label: Some("fog"), bind_group_layouts: &[Some(&layout)], immediate_size: 0 });
    let pipeline = d.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
        label: Some("fog"),
        layout: Some(&pipeline_layout),
        vertex: wgpu::VertexState { module: &module, entry_point: Some("vs"), compilation_options: Default::default(), buffers: &[Some(position_buffer())] },
        // The floor is seen from above; no culling (it is double-sided in mirage's scene).
        primitive: wgpu::PrimitiveState {
            topology: wgpu::PrimitiveTopology::TriangleList,
            front_face: wgpu::FrontFace::Ccw,
            cull_mode: None,
            ..Default::default()
        },
        depth_stencil: Some(depth_state()),
        multisample: wgpu::MultisampleState::default(),
        fragment: Some(wgpu::FragmentState {
            module: &module,
            entry_point: Some("fs"),
            compilation_options: Default::default(),
            targets: &[Some(wgpu::ColorTargetState { format: wgpu::TextureFormat::Rgba8Unorm, blend: None, write_mask: wgpu::ColorWrites::ALL })],
        }),
        multiview_mask: None,
        cache: None,
    });
    let depth = texture(gpu, "fog depth", size, DEPTH, wgpu::TextureUsages::RENDER_ATTACHMENT);
    gpu.check("setting up the fog scene")?;
    Ok(Box::new(FogFloor { pipeline, group, vertices, indices, depth, out }))
}

impl Baseline for FogFloor {
    fn frame(&mut self, gpu: &Gpu, pixels: &mut Vec<u8>) -> Result<(), String> {
        let mut encoder = gpu.device.create_command_encoder(&wgpu::CommandEncoderDescriptor { label: Some("fog frame") });
        {
            let mut pass = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
                label: Some("fog"),
                color_attachments: &[Some(wgpu::RenderPassColorAttachment {
                    view: &self.out.view,
                    depth_slice: None,
                    resolve_target: None,
                    ops: wgpu::Operations { load: wgpu::LoadOp::Clear(wgpu::Color::BLACK), store: wgpu::StoreOp::Store },
                })],
                depth_stencil_attachment: depth_attachment(&self.depth),
                timestamp_writes: None,
                occlusion_query_set: None,
                multiview_mask: None,
            });
            pass.set_pipeline(&self.pipeline);
            pass.set_bind_group(0, &self.group, &[]);
            pass.set_vertex_buffer(0, self.vertices.slice(..));
            pass.set_index_buffer(self.indices.slice(..), wgpu::IndexFormat::Uint32);
            pass.draw_indexed(0..fog_floor::INDICES.len() as u32, 0, 0..1);
        }
        self.out.finish(gpu, encoder, pixels)
    }
}

// ---- scene (c): 16 jittered subframes of a white sphere, summed by additive blending ---------------

const SPHERE_WGSL: &str = r#"
@group(0) @binding(0) var<uniform> clip_from_world: mat4x4<f32>;
@vertex fn vs(@location(0) p: vec3<f32>) -> @builtin(position) vec4<f32> {
    return clip_from_world * vec4<f32>(p, 1.0);
}
// Unlit white; the blend constant weighs it by 1/16.
@fragment fn fs() -> @location(0) vec4<f32> {
    return vec4<f32>(1.0);
}
"#;

const RETURN_WGSL: &str = r#"
@group(0) @binding(0) var accum: texture_2d<f32>;
@vertex fn vs(@builtin(vertex_index) i: u32) -> @builtin(position) vec4<f32> {
    let uv = vec2<f32>(f32((i << 1u) & 2u), f32(i & 2u));
    return vec4<f32>(uv.x * 2.0 - 1.0, 1.0 - uv.y * 2.0, 0.0, 1.0);
}
@fragment fn fs(@builtin(position) p: vec4<f32>) -> @location(0) vec4<f32> {
    return textureLoad(accum, vec2<i32>(p.xy), 0);
}
"#;

const ACCUM: wgpu::TextureFormat = wgpu::TextureFormat::Rgba16Float;

struct AccumSphere {
    sphere: wgpu::RenderPipeline,
    /// One clip_from_world per subframe, each at its own dynamic offset.
    matrices: wgpu::BindGroup,
    stride: u32,
    subframes: u32,
    vertices: wgpu::Buffer,
    indices: wgpu::Buffer,
    index_count: u32,
    depth: wgpu::TextureView,
    accum: wgpu::TextureView,
    resolve: wgpu::RenderPipeline,
    accum_group: wgpu::BindGroup,
    out: Readback,
}

pub fn accum_sphere(gpu: &Gpu, size: (u32, u32)) -> Result<Box<dyn Baseline>, String> {
    let out = Readback::new(gpu, size)?;
    let d = &gpu.device;
    let offsets = scenes::grid_offsets(accum_sphere::GRID);
    let projection = scenes::projection(accum_sphere::FOV_Y, size, accum_sphere::NEAR, accum_sphere::FAR);
    let view = Mat4::look_to_rh(Vec3::ZERO, Vec3::NEG_Z, Vec3::Y);
    let stride = d.limits().min_uniform_buffer_offset_alignment.max(64);
    let mut bytes = vec![0u8; stride as usize * offsets.len()];
    for (slot, o) in bytes.chunks_mut(stride as usize).zip(&offsets) {
        let m = scenes::jittered(projection, size, *o) * view;
        slot[..64].copy_from_slice(bytemuck::bytes_of(&m.to_cols_array()));
    }
    let matrices =
        d.create_buffer_init(&wgpu::util::BufferInitDescriptor { label: Some("subframe matrices"), contents: &bytes, usage: wgpu::BufferUsages::UNIFORM });
    let (positions, index_data) = scenes::placed_sphere();
    let vertices = d.create_buffer_init(&wgpu::util::BufferInitDescriptor {
        label: Some("sphere"),
        contents: bytemuck::cast_slice(&positions),
        usage: wgpu::BufferUsages::VERTEX,
    });
    let indices = d.create_buffer_init(&wgpu::util::BufferInitDescriptor {
        label: Some("sphere"),
        contents: bytemuck::cast_slice(&index_data),
        usage: wgpu::BufferUsages::INDEX,
    });

    let matrix_layout = d.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
        label: Some("subframe"),
        entries: &[uniform_entry(true, wgpu::ShaderStages::VERTEX, 64)],
    });
    let matrix_group = d.create_bind_group(&wgpu::BindGroupDescriptor {
        label: Some("subframe"),
        layout: &matrix_layout,
        entries: &[wgpu::BindGroupEntry {
            binding: 0,
            resource: wgpu::BindingResource::Buffer(wgpu::BufferBinding { buffer: &matrices, offset: 0, size: wgpu::BufferSize::new(64) }),
        }],
    });
    let module = shader(gpu, "sphere", SPHERE_WGSL);
    let add = wgpu::BlendComponent { src_factor: wgpu::BlendFactor::Constant, dst_factor: wgpu::BlendFactor::One, operation: wgpu::BlendOperation::Add };
    let sphere_layout =
        d.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor { label: Some("sphere"), bind_group_layouts: &[Some(&matrix_layout)], immediate_size: 0 });
    let sphere = d.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
        label: Some("sphere"),
        layout: Some(&sphere_layout),
        vertex: wgpu::VertexState { module: &module, entry_point: Some("vs"), compilation_options: Default::default(), buffers: &[Some(position_buffer())] },
        // Back faces culled: each covered pixel gets exactly one fragment of the convex sphere,
        // so additive blending adds each subframe's colour once.
        primitive: wgpu::PrimitiveState {
            topology: wgpu::PrimitiveTopology::TriangleList,
            front_face: wgpu::FrontFace::Ccw,
            cull_mode: Some(wgpu::Face::Back),
            ..Default::default()
        },
        depth_stencil: Some(depth_state()),
        multisample: wgpu::MultisampleState::default(),
        fragment: Some(wgpu::FragmentState {
            module: &module,
            entry_point: Some("fs"),
            compilation_options: Default::default(),
            targets: &[Some(wgpu::ColorTargetState {
                format: ACCUM,
                blend: Some(wgpu::BlendState { color: add, alpha: add }),
                write_mask: wgpu::ColorWrites::ALL,
            })],
        }),
        multiview_mask: None,
        cache: None,
    });

    let accum = texture(gpu, "accumulation", size, ACCUM, wgpu::TextureUsages::RENDER_ATTACHMENT | wgpu::TextureUsages::TEXTURE_BINDING);
    let accum_layout = d.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
        label: Some("return"),
        entries: &[wgpu::BindGroupLayoutEntry {
            binding: 0,
            visibility: wgpu::ShaderStages::FRAGMENT,
            ty: wgpu::BindingType::Texture {
                sample_type: wgpu::TextureSampleType::Float { filterable: false },
                view_dimension: wgpu::TextureViewDimension::D2,
                multisampled: false,
            },
            count: None,
        }],
    });
    let accum_group = d.create_bind_group(&wgpu::BindGroupDescriptor {
        label: Some("return"),
        layout: &accum_layout,
        entries: &[wgpu::BindGroupEntry { binding: 0, resource: wgpu::BindingResource::TextureView(&accum) }],
    });
    let module = shader(gpu, "return", RETURN_WGSL);
    let resolve_layout =
        d.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor { label: Some("return"), bind_group_layouts: &[Some(&accum_layout)], immediate_size: 0 });
    let resolve = d.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
        label: Some("return"),
        layout: Some(&resolve_layout),
        vertex: wgpu::VertexState { module: &module, entry_point: Some("vs"), compilation_options: Default::default(), buffers: &[] },
        primitive: wgpu::PrimitiveState::default(),
        depth_stencil: None,
        multisample: wgpu::MultisampleState::default(),
        fragment: Some(wgpu::FragmentState {
            module: &module,
            entry_point: Some("fs"),
            compilation_options: Default::default(),
            targets: &[Some(wgpu::ColorTargetState { format: wgpu::TextureFormat::Rgba8Unorm, blend: None, write_mask: wgpu::ColorWrites::ALL })],
        }),
        multiview_mask: None,
        cache: None,
    });
    let depth = texture(gpu, "sphere depth", size, DEPTH, wgpu::TextureUsages::RENDER_ATTACHMENT);
    gpu.check("setting up the accumulation scene")?;
    Ok(Box::new(AccumSphere {
        sphere,
        matrices: matrix_group,
        stride,
        subframes: offsets.len() as u32,
        vertices,
        indices,
        index_count: index_data.len() as u32,
        depth,
        accum,
        resolve,
        accum_group,
        out,
    }))
}

impl Baseline for AccumSphere {
    fn frame(&mut self, gpu: &Gpu, pixels: &mut Vec<u8>) -> Result<(), String> {
        let mut encoder = gpu.device.create_command_encoder(&wgpu::CommandEncoderDescriptor { label: Some("accumulation frame") });
        for s in 0..self.subframes {
            // The first subframe clears the accumulation buffer (glClear(GL_ACCUM_BUFFER_BIT)).
            let load = if s == 0 { wgpu::LoadOp::Clear(wgpu::Color::TRANSPARENT) } else { wgpu::LoadOp::Load };
            let mut pass = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
                label: Some("subframe"),
                color_attachments: &[Some(wgpu::RenderPassColorAttachment {
                    view: &self.accum,
                    depth_slice: None,
                    resolve_target: None,
                    ops: wgpu::Operations { load, store: wgpu::StoreOp::Store },
                })],
                depth_stencil_attachment: depth_attachment(&self.depth),
                timestamp_writes: None,
                occlusion_query_set: None,
                multiview_mask: None,
            });
            pass.set_pipeline(&self.sphere);
            let w = 1.0 / self.subframes as f64;
            pass.set_blend_constant(wgpu::Color { r: w, g: w, b: w, a: w });
            pass.set_bind_group(0, &self.matrices, &[s * self.stride]);
            pass.set_vertex_buffer(0, self.vertices.slice(..));
            pass.set_index_buffer(self.indices.slice(..), wgpu::IndexFormat::Uint32);
            pass.draw_indexed(0..self.index_count, 0, 0..1);
        }
        {
            // glAccum(GL_RETURN, 1): the sum into the 8-bit target.
            let mut pass = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
                label: Some("return"),
                color_attachments: &[Some(wgpu::RenderPassColorAttachment {
                    view: &self.out.view,
                    depth_slice: None,
                    resolve_target: None,
                    ops: wgpu::Operations { load: wgpu::LoadOp::Clear(wgpu::Color::BLACK), store: wgpu::StoreOp::Store },
                })],
                depth_stencil_attachment: None,
                timestamp_writes: None,
                occlusion_query_set: None,
                multiview_mask: None,
            });
            pass.set_pipeline(&self.resolve);
            pass.set_bind_group(0, &self.accum_group, &[]);
            pass.draw(0..3, 0..1);
        }
        self.out.finish(gpu, encoder, pixels)
    }
}
