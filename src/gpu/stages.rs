//! The stage registry: each WGSL stage with its includes and its bindings, described once.
//! Bind group layouts are generated from these lists, and a CPU-only test checks with naga
//! that every shader declares exactly these bindings in this order.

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

/// One WGSL stage: `shaders/<name>.wgsl`, mirrored by `src/cpu/<name>.rs`.
#[derive(Clone, Copy, Debug)]
pub struct StageDef {
    pub name: &'static str,
    /// Shared files prepended to the stage, in order.
    pub includes: &'static [&'static str],
    pub entry_points: &'static [&'static str],
    pub bindings: &'static [Bind],
}

use Bind::{Read, ReadWrite, Uniform};

pub const GAUSS: StageDef = StageDef {
    name: "gauss",
    includes: &["common", "gauss4", "colour"],
    entry_points: &["main"],
    bindings: &[Uniform, Read, ReadWrite],
};
pub const PIXEL_MASKS: StageDef = StageDef {
    name: "pixel_masks",
    includes: &["common", "gauss4"],
    entry_points: &["main", "subtract_ddt"],
    bindings: &[Uniform, Read, Read, Read, ReadWrite, ReadWrite],
};
pub const FRAME_ERROR: StageDef = StageDef {
    name: "frame_error",
    includes: &["common"],
    entry_points: &["main"],
    bindings: &[Uniform, ReadWrite, ReadWrite],
};
pub const LSPD: StageDef = StageDef {
    name: "lspd",
    includes: &["common", "mask_read"],
    entry_points: &["median_or"],
    bindings: &[Uniform, ReadWrite, ReadWrite],
};
pub const MORPHOLOGY: StageDef = StageDef {
    name: "morphology",
    includes: &["common", "mask_read"],
    entry_points: &[
        "column_distance",
        "column_distance_median",
        "row_cover",
        "median",
    ],
    bindings: &[Uniform, ReadWrite, ReadWrite, ReadWrite],
};
pub const TMCSU_UPDATE: StageDef = StageDef {
    name: "tmcsu_update",
    includes: &["common"],
    entry_points: &["main"],
    bindings: &[Uniform, Read, Read, ReadWrite, ReadWrite, ReadWrite],
};
pub const MEDIAN_SMOOTH: StageDef = StageDef {
    name: "median_smooth",
    includes: &["common"],
    entry_points: &["coarse", "fine"],
    bindings: &[Uniform, Read, ReadWrite],
};
pub const FOREGROUND: StageDef = StageDef {
    name: "foreground",
    includes: &["common"],
    entry_points: &["main"],
    bindings: &[Uniform, ReadWrite, ReadWrite],
};

pub const NET_MOTION: StageDef = StageDef {
    name: "net_motion",
    includes: &["common"],
    entry_points: &["pool", "coarse", "refine"],
    bindings: &[Uniform, Read, ReadWrite, ReadWrite, ReadWrite],
};

/// Every stage, in METHOD.md order (then the stages beyond it).
pub const STAGES: &[StageDef] = &[
    GAUSS,
    PIXEL_MASKS,
    FRAME_ERROR,
    LSPD,
    MORPHOLOGY,
    TMCSU_UPDATE,
    MEDIAN_SMOOTH,
    FOREGROUND,
    NET_MOTION,
];

/// The WGSL text of a shader file, embedded at build time.
pub fn shader_file(name: &str) -> &'static str {
    match name {
        "common" => include_str!("../../shaders/common.wgsl"),
        "mask_read" => include_str!("../../shaders/mask_read.wgsl"),
        "gauss4" => include_str!("../../shaders/gauss4.wgsl"),
        "colour" => include_str!("../../shaders/colour.wgsl"),
        "gauss" => include_str!("../../shaders/gauss.wgsl"),
        "pixel_masks" => include_str!("../../shaders/pixel_masks.wgsl"),
        "frame_error" => include_str!("../../shaders/frame_error.wgsl"),
        "lspd" => include_str!("../../shaders/lspd.wgsl"),
        "morphology" => include_str!("../../shaders/morphology.wgsl"),
        "tmcsu_update" => include_str!("../../shaders/tmcsu_update.wgsl"),
        "median_smooth" => include_str!("../../shaders/median_smooth.wgsl"),
        "foreground" => include_str!("../../shaders/foreground.wgsl"),
        "net_motion" => include_str!("../../shaders/net_motion.wgsl"),
        _ => panic!("no shader file {name}"),
    }
}

impl StageDef {
    /// The stage's full source: its includes, then its own file.
    pub fn source(&self) -> String {
        let mut s = String::new();
        for inc in self.includes {
            s.push_str(shader_file(inc));
            s.push('\n');
        }
        s.push_str(shader_file(self.name));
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
                        Uniform => wgpu::BufferBindingType::Uniform,
                        Read => wgpu::BufferBindingType::Storage { read_only: true },
                        ReadWrite => wgpu::BufferBindingType::Storage { read_only: false },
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
    /// Compiles a stage; shader or layout errors come back as the error scope's message.
    pub fn build(device: &wgpu::Device, def: StageDef) -> Result<Self, String> {
        Self::build_with(device, def, Default::default())
    }

    /// As [`Stage::build`], with compilation options for every entry point: values for the
    /// shader's pipeline-overridable constants (`override` declarations; the others keep
    /// their defaults) and whether workgroup memory is zeroed first.
    pub fn build_with(
        device: &wgpu::Device,
        def: StageDef,
        options: wgpu::PipelineCompilationOptions,
    ) -> Result<Self, String> {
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

#[cfg(test)]
mod tests {
    use super::*;

    /// Every shader parses, validates and compiles to SPIR-V with naga, and declares exactly the registry's
    /// bindings (group 0, index = position, same address space and access).
    #[test]
    fn shaders_validate_and_match_the_registry() {
        for def in STAGES {
            let module = naga::front::wgsl::parse_str(&def.source())
                .unwrap_or_else(|e| panic!("{}: {}", def.name, e.emit_to_string(&def.source())));
            let info = naga::valid::Validator::new(
                naga::valid::ValidationFlags::all(),
                naga::valid::Capabilities::empty(),
            )
            .validate(&module)
            .unwrap_or_else(|e| panic!("{}: {e:?}", def.name));
            // The SPIR-V backend Vulkan drivers get must accept it too (with the
            // pipeline-overridable constants at their defaults).
            let (module, info) = naga::back::pipeline_constants::process_overrides(
                &module,
                &info,
                None,
                &Default::default(),
            )
            .unwrap_or_else(|e| panic!("{}: overrides: {e}", def.name));
            naga::back::spv::write_vec(&module, &info, &Default::default(), None)
                .unwrap_or_else(|e| panic!("{}: SPIR-V: {e}", def.name));
            let mut found = Vec::new();
            for (_, var) in module.global_variables.iter() {
                let Some(rb) = &var.binding else { continue };
                assert_eq!(rb.group, 0, "{}", def.name);
                let kind = match var.space {
                    naga::AddressSpace::Uniform => Uniform,
                    naga::AddressSpace::Storage { access } => {
                        if access.contains(naga::StorageAccess::STORE) {
                            ReadWrite
                        } else {
                            Read
                        }
                    }
                    other => panic!("{}: unexpected space {other:?}", def.name),
                };
                found.push((rb.binding, kind));
            }
            found.sort_by_key(|(b, _)| *b);
            let want: Vec<(u32, Bind)> = def
                .bindings
                .iter()
                .enumerate()
                .map(|(i, b)| (i as u32, *b))
                .collect();
            assert_eq!(found, want, "{} bindings", def.name);
            for entry in def.entry_points {
                assert!(
                    module.entry_points.iter().any(|e| e.name == *entry),
                    "{} lacks entry point {entry}",
                    def.name
                );
            }
        }
    }
}
