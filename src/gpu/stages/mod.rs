//! One module per shader: each owns its [`StageDef`] (WGSL, bindings, uniform types), its
//! typed `Params`, the passes it records and their traffic, as one or more
//! [`Step`](super::plan::Step)s that [`Plan::new`](super::plan::Plan::new) lists in order.
//! Each has the stem of its shader (`shaders/<stage>.wgsl`) and CPU mirror
//! (`src/cpu/<stage>.rs`).

pub mod appearance;
pub mod assessable;
pub mod evidence;
pub mod foreground;
pub mod frame_error;
pub mod gauss;
pub mod lspd;
pub mod median_smooth;
pub mod mesh_pitch;
pub mod morphology;
pub mod net_difference;
pub mod net_motion;
pub mod pixel_masks;
pub mod tmcsu_update;

use super::shader::StageDef;

/// Every stage, in METHOD.md order: compiled once per engine and checked by naga.
pub const STAGES: &[StageDef] = &[
    gauss::DEF,
    pixel_masks::DEF,
    frame_error::DEF,
    lspd::DEF,
    assessable::DEF,
    morphology::DEF,
    tmcsu_update::DEF,
    median_smooth::DEF,
    foreground::DEF,
    appearance::DEF,
    evidence::DEF,
    net_motion::DEF,
    mesh_pitch::DEF,
];

#[cfg(test)]
mod tests {
    use super::*;
    use crate::gpu::shader::Bind;

    /// Member (name, offset) pairs and size of a WGSL struct.
    fn struct_members(
        module: &naga::Module,
        ty: naga::Handle<naga::Type>,
    ) -> (Vec<(String, usize)>, usize) {
        let naga::TypeInner::Struct { members, span } = &module.types[ty].inner else {
            panic!("not a struct");
        };
        let members = members
            .iter()
            .map(|m| (m.name.clone().unwrap_or_default(), m.offset as usize))
            .collect();
        (members, *span as usize)
    }

    /// The structs a type holds, through arrays and struct members.
    fn nested_structs(module: &naga::Module, ty: naga::Handle<naga::Type>, out: &mut Vec<String>) {
        match &module.types[ty].inner {
            naga::TypeInner::Struct { members, .. } => {
                out.push(module.types[ty].name.clone().unwrap_or_default());
                for m in members {
                    nested_structs(module, m.ty, out);
                }
            }
            naga::TypeInner::Array { base, .. } => nested_structs(module, *base, out),
            _ => {}
        }
    }

    /// Every shader parses, validates and compiles to SPIR-V with naga, declares exactly the
    /// stage's bindings (group 0, index = position, same address space and access) and entry
    /// points, and its uniform struct and every struct inside it have the member names,
    /// offsets and size of the Rust `Params` type and its parts.
    #[test]
    fn shaders_validate_and_match_their_stage_modules() {
        for def in STAGES {
            let source = def.source();
            let module = naga::front::wgsl::parse_str(&source)
                .unwrap_or_else(|e| panic!("{}: {}", def.name, e.emit_to_string(&source)));
            let info = naga::valid::Validator::new(
                naga::valid::ValidationFlags::all(),
                naga::valid::Capabilities::empty(),
            )
            .validate(&module)
            .unwrap_or_else(|e| panic!("{}: {e:?}", def.name));
            // The SPIR-V backend Vulkan drivers get must accept it too (with the
            // pipeline-overridable constants at their defaults).
            let (spv_module, spv_info) = naga::back::pipeline_constants::process_overrides(
                &module,
                &info,
                None,
                &Default::default(),
            )
            .unwrap_or_else(|e| panic!("{}: overrides: {e}", def.name));
            naga::back::spv::write_vec(&spv_module, &spv_info, &Default::default(), None)
                .unwrap_or_else(|e| panic!("{}: SPIR-V: {e}", def.name));
            let mut found = Vec::new();
            let mut uniform_ty = None;
            for (_, var) in module.global_variables.iter() {
                let Some(rb) = &var.binding else { continue };
                assert_eq!(rb.group, 0, "{}", def.name);
                let kind = match var.space {
                    naga::AddressSpace::Uniform => {
                        uniform_ty = Some(var.ty);
                        Bind::Uniform
                    }
                    naga::AddressSpace::Storage { access } => {
                        if access.contains(naga::StorageAccess::STORE) {
                            Bind::ReadWrite
                        } else {
                            Bind::Read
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

            let layouts = (def.uniforms)();
            let uniform_ty = uniform_ty.unwrap_or_else(|| panic!("{}: no uniform", def.name));
            assert_eq!(
                module.types[uniform_ty].name.as_deref(),
                Some(layouts[0].name),
                "{}: the uniform's type",
                def.name
            );
            let mut nested = Vec::new();
            nested_structs(&module, uniform_ty, &mut nested);
            for name in &nested {
                assert!(
                    layouts.iter().any(|l| l.name == name),
                    "{}: struct {name} has no Rust layout in its StageDef",
                    def.name
                );
            }
            for rust in &layouts {
                let (ty, _) = module
                    .types
                    .iter()
                    .find(|(_, t)| t.name.as_deref() == Some(rust.name))
                    .unwrap_or_else(|| panic!("{}: no WGSL struct {}", def.name, rust.name));
                let (members, size) = struct_members(&module, ty);
                let rust_members: Vec<(String, usize)> = rust
                    .members
                    .iter()
                    .map(|&(name, offset)| (name.to_string(), offset))
                    .collect();
                assert_eq!(
                    members, rust_members,
                    "{}: struct {} members (name, offset): WGSL left, Rust right",
                    def.name, rust.name
                );
                assert_eq!(size, rust.size, "{}: size of {}", def.name, rust.name);
            }
        }
    }
}
