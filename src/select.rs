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
    Engines::open(choice, adapter, config)?.backend(config)
}

/// [`choose_backend`] without the fallback reason.
pub fn make_backend(
    choice: BackendChoice,
    adapter: Option<&str>,
    config: &Config,
) -> Result<Box<dyn Backend>> {
    choose_backend(choice, adapter, config).map(|c| c.backend)
}

/// Where a run's engines are made: one GPU device and queue opened once and shared by every
/// pipeline of the run (`detect a.mp4 b.mp4`, `bench --streams`), or the CPU reference.
/// [`Engines::backend`] makes one engine per pipeline; it is `Sync`, so each pipeline's
/// thread can make its own.
pub struct Engines {
    choice: BackendChoice,
    /// The GPU context and its description, or why `Auto` has none.
    gpu: std::result::Result<(crate::gpu::GpuContext, String), String>,
}

impl Engines {
    /// Validates the config and opens the GPU device where `choice` may use one; `Gpu` fails
    /// here without an adapter, `Auto` goes on with the reason kept for
    /// [`Chosen::fallback`].
    pub fn open(choice: BackendChoice, adapter: Option<&str>, config: &Config) -> Result<Self> {
        config.validate()?;
        let gpu = match (choice, adapter) {
            (BackendChoice::Cpu, Some(name)) => {
                return Err(Error::Gpu(format!(
                    "--adapter {name:?} selects a GPU adapter; it has no meaning with --backend cpu"
                )))
            }
            (BackendChoice::Cpu, None) => Err(String::new()),
            (_, adapter) => match crate::gpu::GpuContext::new(adapter) {
                Ok(ctx) => {
                    let name = crate::gpu::context::describe(&ctx.info);
                    Ok((ctx, name))
                }
                Err(e) if choice == BackendChoice::Gpu => return Err(e),
                Err(Error::Gpu(why)) => Err(why),
                Err(e) => Err(e.to_string()),
            },
        };
        Ok(Self { choice, gpu })
    }

    /// The shared GPU context, if the engines run on one.
    pub fn gpu(&self) -> Option<&crate::gpu::GpuContext> {
        self.gpu.as_ref().ok().map(|(ctx, _)| ctx)
    }

    /// A new engine (fresh state) on the shared device; with `Auto`, the CPU reference where
    /// the GPU has no adapter or refuses to set the engine up, with the reason.
    pub fn backend(&self, config: &Config) -> Result<Chosen> {
        let cpu = |fallback| Chosen {
            backend: Box::new(crate::cpu::CpuBackend::new(config)),
            fallback,
        };
        let (ctx, name) = match (&self.gpu, self.choice) {
            (_, BackendChoice::Cpu) => return Ok(cpu(None)),
            (Err(why), _) => return Ok(cpu(Some(why.clone()))),
            (Ok(gpu), _) => gpu,
        };
        match crate::gpu::GpuBackend::new(&ctx.device, &ctx.queue, config, Some(name.clone())) {
            Ok(engine) => Ok(Chosen {
                backend: Box::new(engine),
                fallback: None,
            }),
            Err(e) if self.choice == BackendChoice::Gpu => Err(e),
            Err(Error::Gpu(why)) => Ok(cpu(Some(why))),
            Err(e) => Ok(cpu(Some(e.to_string()))),
        }
    }
}
