//! Backend choice (`--backend auto|gpu|cpu`, `--adapter NAME`): the one module above both
//! engines that knows them both.

use serde::Serialize;

use crate::config::Config;
use crate::contract::Backend;
use crate::error::{Error, Result};

/// Which engine a run asks for (`--backend auto|gpu|cpu`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum BackendChoice {
    /// The GPU engine where one can be used, else the CPU reference.
    #[default]
    Auto,
    Gpu,
    Cpu,
}

impl std::str::FromStr for BackendChoice {
    type Err = String;

    fn from_str(s: &str) -> Result<Self, String> {
        match s.to_ascii_lowercase().as_str() {
            "auto" => Ok(Self::Auto),
            "gpu" => Ok(Self::Gpu),
            "cpu" => Ok(Self::Cpu),
            _ => Err(format!("unknown backend {s:?}; choose auto, gpu or cpu")),
        }
    }
}

/// The engine [`choose_backend`] picked and, when `Auto` fell back to the CPU, why.
pub struct Chosen {
    pub backend: Box<dyn Backend>,
    pub fallback: Option<String>,
}

/// Builds the engine for a run. `adapter` picks a GPU adapter by name (part of it) and is an
/// error with the CPU backend. `Auto` takes the best GPU adapter (hardware first, a software
/// one such as lavapipe too), or the one named, and otherwise the CPU reference: no adapter
/// or a failure to set the engine up, which [`Chosen::fallback`] reports.
pub fn choose_backend(
    choice: BackendChoice,
    adapter: Option<&str>,
    config: &Config,
) -> Result<Chosen> {
    config.validate()?;
    let cpu = |fallback| Chosen {
        backend: Box::new(crate::cpu::CpuBackend::new(config)),
        fallback,
    };
    match choice {
        BackendChoice::Cpu => match adapter {
            Some(name) => Err(Error::Gpu(format!(
                "--adapter {name:?} selects a GPU adapter; it has no meaning with --backend cpu"
            ))),
            None => Ok(cpu(None)),
        },
        BackendChoice::Gpu => Ok(Chosen {
            backend: gpu_backend(adapter, config)?,
            fallback: None,
        }),
        BackendChoice::Auto => match gpu_backend(adapter, config) {
            Ok(backend) => Ok(Chosen {
                backend,
                fallback: None,
            }),
            Err(Error::Gpu(why)) => Ok(cpu(Some(why))),
            Err(e) => Ok(cpu(Some(e.to_string()))),
        },
    }
}

/// [`choose_backend`] without the fallback reason.
pub fn make_backend(
    choice: BackendChoice,
    adapter: Option<&str>,
    config: &Config,
) -> Result<Box<dyn Backend>> {
    choose_backend(choice, adapter, config).map(|c| c.backend)
}

/// Opens the GPU engine on the named or best adapter.
fn gpu_backend(adapter: Option<&str>, config: &Config) -> Result<Box<dyn Backend>> {
    let ctx = crate::gpu::GpuContext::new(adapter)?;
    let name = crate::gpu::context::describe(&ctx.info);
    let engine = crate::gpu::GpuBackend::new(&ctx.device, &ctx.queue, config, Some(name))?;
    Ok(Box::new(engine))
}
