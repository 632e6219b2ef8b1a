//! What every stage module shares: a stage's description ([`StageDef`]: its WGSL, includes,
//! entry points, bindings and uniform types), its compilation ([`Stage`]), and the typed
//! uniforms (`uniform!`) whose layout a CPU-only naga test checks against the shader.
//!
//! A stage's source is the generated constants (count slots for all, [`StageDef::consts`]
//! such as table sizes for each; written once in Rust), its includes from `shaders/`, then its
//! own file.

use crate::config::Config;

/// How a shader sees one binding (its `@binding` index is its position in the list).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Bind {
    /// `var<uniform>`.
    Uniform,
    /// `var<storage, read>`.
    Read,
    /// `var<storage, read_write>`.
    ReadWrite,
}

/// Member names and byte offsets of a uniform struct as Rust lays it out, for the naga test
/// that compares it with the WGSL struct of the same name.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct StructLayout {
    pub name: &'static str,
    pub size: usize,
    pub members: Vec<(&'static str, usize)>,
}

/// A `#[repr(C)]` Pod type that mirrors a WGSL struct.
pub trait Uniform: bytemuck::Pod {
    fn layout() -> StructLayout;
}

/// Declares a uniform struct: `#[repr(C)]`, `bytemuck::Pod`, and its [`Uniform`] layout
/// from the field names, so the naga test can hold it against the shader's struct.
macro_rules! uniform {
    ($(#[$meta:meta])* pub struct $name:ident {
        $($(#[$fmeta:meta])* pub $field:ident : $ty:ty),* $(,)?
    }) => {
        $(#[$meta])*
        #[repr(C)]
        #[derive(Clone, Copy, Debug, bytemuck::Pod, bytemuck::Zeroable)]
        pub struct $name {
            $($(#[$fmeta])* pub $field: $ty),*
        }

        impl $crate::gpu::shader::Uniform for $name {
            fn layout() -> $crate::gpu::shader::StructLayout {
                $crate::gpu::shader::StructLayout {
                    name: stringify!($name),
                    size: std::mem::size_of::<$name>(),
                    members: vec![$((stringify!($field), std::mem::offset_of!($name, $field))),*],
                }
            }
        }
    };
}
pub(crate) use uniform;

/// One WGSL stage: `shaders/<name>.wgsl`, mirrored by `src/cpu/<name>.rs`.
#[derive(Clone, Copy)]
pub struct StageDef {
    pub name: &'static str,
    /// The stage's own WGSL (`include_str!` of `shaders/<name>.wgsl`).
    pub wgsl: &'static str,
    /// Shared files prepended to the stage, in order (see [`include_file`]).
    pub includes: &'static [&'static str],
    pub entry_points: &'static [&'static str],
    pub bindings: &'static [Bind],
    /// Constants the Rust side sizes things by (table lengths), prepended as WGSL `const`s.
    pub consts: &'static [(&'static str, u32)],
    /// The Rust layouts of its uniform structs (binding 0's type first, then nested ones).
    pub uniforms: fn() -> Vec<StructLayout>,
    /// Values of its pipeline-overridable constants for a configuration.
    pub constants: fn(&Config) -> Vec<(&'static str, f64)>,
    /// Whether workgroup memory is zeroed before each dispatch (wgpu's default).
    pub zero_workgroup_memory: bool,
}

/// [`StageDef::constants`] of a stage without overrides.
pub fn no_constants(_: &Config) -> Vec<(&'static str, f64)> {
    Vec::new()
}

/// `a` then `b`, for a stage's [`StageDef::consts`] that holds an include's list too (`N` =
/// A + B, checked when the constant is evaluated).
pub const fn concat_consts<const A: usize, const B: usize, const N: usize>(
    a: [(&'static str, u32); A],
    b: [(&'static str, u32); B],
) -> [(&'static str, u32); N] {
    assert!(A + B == N, "N must be A + B");
    let mut out = [("", 0); N];
    let mut i = 0;
    while i < A {
        out[i] = a[i];
        i += 1;
    }
    while i < N {
        out[i] = b[i - A];
        i += 1;
    }
    out
}

/// A shared WGSL file a stage may include.
pub fn include_file(name: &str) -> &'static str {
    match name {
        "common" => include_str!("../../shaders/common.wgsl"),
        "mask_read" => include_str!("../../shaders/mask_read.wgsl"),
        "gauss4" => include_str!("../../shaders/gauss4.wgsl"),
        "colour" => include_str!("../../shaders/colour.wgsl"),
        "background_state" => include_str!("../../shaders/background_state.wgsl"),
        "pitch_masks" => include_str!("../../shaders/pitch_masks.wgsl"),
        "appearance_gate" => include_str!("../../shaders/appearance_gate.wgsl"),
        "net_difference" => include_str!("../../shaders/net_difference.wgsl"),
        "lspd_word" => include_str!("../../shaders/lspd_word.wgsl"),
        "pitch_pick" => include_str!("../../shaders/pitch_pick.wgsl"),
        _ => panic!("no shared shader file {name}"),
    }
}

/// Constants written once in Rust and prepended to every stage: the count slots
/// ([`super::counts`]).
pub fn generated_wgsl() -> String {
    let mut s = String::from("// Generated from src/gpu/counts.rs.\n");
    for (name, slot) in super::counts::SLOTS {
        s.push_str(&format!("const COUNT_{name}: u32 = {slot}u;\n"));
    }
    s
}

impl StageDef {
    /// The stage's full source: generated constants, its includes, then its own file.
    pub fn source(&self) -> String {
        let mut s = generated_wgsl();
        for (name, value) in self.consts {
            s.push_str(&format!("const {name}: u32 = {value}u;\n"));
        }
        for inc in self.includes {
            s.push_str(include_file(inc));
            s.push('\n');
        }
        s.push_str(self.wgsl);
        s
    }

    /// The bind group layout entries generated from [`StageDef::bindings`].
    pub fn layout_entries(&self) -> Vec<wgpu::BindGroupLayoutEntry> {
        self.bindings
            .iter()
            .enumerate()
            .map(|(i, b)| wgpu::BindGroupLayoutEntry {
                binding: i as u32,
                visibility: wgpu::ShaderStages::COMPUTE,
                ty: wgpu::BindingType::Buffer {
                    ty: match b {
                        Bind::Uniform => wgpu::BufferBindingType::Uniform,
                        Bind::Read => wgpu::BufferBindingType::Storage { read_only: true },
                        Bind::ReadWrite => wgpu::BufferBindingType::Storage { read_only: false },
                    },
                    has_dynamic_offset: false,
                    min_binding_size: None,
                },
                count: None,
            })
            .collect()
    }
}

/// A compiled stage: its layout and one pipeline per entry point.
pub struct Stage {
    pub def: StageDef,
    pub layout: wgpu::BindGroupLayout,
    pub pipelines: Vec<wgpu::ComputePipeline>,
}

impl Stage {
    /// Compiles a stage with its constants for `config`; shader or layout errors come back as
    /// the error scope's message.
    pub fn build(device: &wgpu::Device, def: StageDef, config: &Config) -> Result<Self, String> {
        let scope = device.push_error_scope(wgpu::ErrorFilter::Validation);
        let module = device.create_shader_module(wgpu::ShaderModuleDescriptor {
            label: Some(def.name),
            source: wgpu::ShaderSource::Wgsl(def.source().into()),
        });
        let layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some(def.name),
            entries: &def.layout_entries(),
        });
        let pipeline_layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some(def.name),
            bind_group_layouts: &[Some(&layout)],
            immediate_size: 0,
        });
        let constants = (def.constants)(config);
        let options = wgpu::PipelineCompilationOptions {
            constants: &constants,
            zero_initialize_workgroup_memory: def.zero_workgroup_memory,
        };
        let pipelines = def
            .entry_points
            .iter()
            .map(|entry| {
                device.create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
                    label: Some(entry),
                    layout: Some(&pipeline_layout),
                    module: &module,
                    entry_point: Some(entry),
                    compilation_options: options.clone(),
                    cache: None,
                })
            })
            .collect();
        if let Some(err) = pollster::block_on(scope.pop()) {
            return Err(format!(
                "shader stage {} failed to compile: {err}",
                def.name
            ));
        }
        Ok(Self {
            def,
            layout,
            pipelines,
        })
    }

    /// The pipeline of a named entry point.
    pub fn pipeline(&self, entry: &str) -> &wgpu::ComputePipeline {
        let i = self
            .def
            .entry_points
            .iter()
            .position(|e| *e == entry)
            .unwrap_or_else(|| panic!("{} has no entry point {entry}", self.def.name));
        &self.pipelines[i]
    }

    /// A bind group with `buffers` in binding order (whole buffers).
    pub fn bind(&self, device: &wgpu::Device, buffers: &[&wgpu::Buffer]) -> wgpu::BindGroup {
        assert_eq!(
            buffers.len(),
            self.def.bindings.len(),
            "{} bindings",
            self.def.name
        );
        let entries: Vec<wgpu::BindGroupEntry> = buffers
            .iter()
            .enumerate()
            .map(|(i, b)| wgpu::BindGroupEntry {
                binding: i as u32,
                resource: b.as_entire_binding(),
            })
            .collect();
        device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some(self.def.name),
            layout: &self.layout,
            entries: &entries,
        })
    }
}

/// Every stage of [`super::stages::STAGES`], compiled once per engine.
pub struct Shaders(Vec<Stage>);

impl Shaders {
    pub fn compile(device: &wgpu::Device, config: &Config) -> Result<Self, String> {
        super::stages::STAGES
            .iter()
            .map(|def| Stage::build(device, *def, config))
            .collect::<Result<_, _>>()
            .map(Self)
    }

    /// The compiled stage of a definition.
    pub fn get(&self, def: &StageDef) -> &Stage {
        self.0
            .iter()
            .find(|s| s.def.name == def.name)
            .unwrap_or_else(|| panic!("stage {} is not in stages::STAGES", def.name))
    }
}
