//! The backend a network runs on, chosen at run time: the CPU (burn-ndarray, always built)
//! or, with the `wgpu` feature, a GPU through burn-wgpu (Vulkan, Metal or DX12; on a machine
//! without a GPU, Mesa's software Vulkan driver lavapipe).
//!
//! A caller that should not carry burn's type parameters writes its work once as a job
//! generic over the backend ([`BackendJob`] for inference, [`AutodiffJob`] for training) and
//! hands it to the [`Device`] it was given:
//!
//! ```
//! use semgat::{BackendJob, Device, FusedBackend, ModelConfig};
//!
//! struct CountParameters;
//! impl BackendJob for CountParameters {
//!     type Output = usize;
//!     fn run<B: FusedBackend>(self, device: &B::Device) -> usize {
//!         use burn::module::Module;
//!         ModelConfig::paper().init::<B>(device).num_params()
//!     }
//! }
//! let device: Device = "cpu".parse()?;
//! assert_eq!(device.run(CountParameters)?, 101_649);
//! # Ok::<(), semgat::Error>(())
//! ```

use crate::{Error, Result};
use crate::{FusedAutodiffBackend, FusedBackend};
use std::fmt;
use std::str::FromStr;

/// Where a network runs.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub enum Device {
    /// burn-ndarray on the CPU ([`crate::CpuBackend`]).
    #[default]
    Cpu,
    /// burn-wgpu on the first high-performance adapter wgpu finds (`GpuBackend`, the
    /// `wgpu` feature).
    Wgpu,
}

/// Inference (or any work) generic over the backend, run by [`Device::run`].
pub trait BackendJob {
    /// What the job returns.
    type Output;
    /// Runs the job on backend `B`.
    fn run<B: FusedBackend>(self, device: &B::Device) -> Self::Output;
}

/// Training generic over the autodiff backend, run by [`Device::train`].
pub trait AutodiffJob {
    /// What the job returns.
    type Output;
    /// Runs the job on autodiff backend `B`.
    fn run<B: FusedAutodiffBackend>(self, device: &B::Device) -> Self::Output;
}

impl Device {
    /// Every device, in the order of their names.
    pub const ALL: [Device; 2] = [Device::Cpu, Device::Wgpu];

    /// The device's name on the command line: `cpu` or `wgpu`.
    pub fn name(self) -> &'static str {
        match self {
            Device::Cpu => "cpu",
            Device::Wgpu => "wgpu",
        }
    }

    /// What will run the work: `burn-ndarray`, or `burn-wgpu on` the adapter's name, kind,
    /// API and driver.
    ///
    /// # Errors
    /// [`Error::Device`] for `wgpu` when the crate was built without the `wgpu` feature or
    /// when wgpu finds no adapter.
    pub fn describe(self) -> Result<String> {
        match self {
            Device::Cpu => Ok("burn-ndarray".into()),
            Device::Wgpu => wgpu_backend::adapter(),
        }
    }

    /// Runs `job` on this device's backend.
    ///
    /// # Errors
    /// The errors of [`Device::describe`], before the job starts.
    pub fn run<J: BackendJob>(self, job: J) -> Result<J::Output> {
        match self {
            Device::Cpu => Ok(job.run::<crate::CpuBackend>(&Default::default())),
            Device::Wgpu => wgpu_backend::run(job),
        }
    }

    /// Runs `job` on this device's autodiff backend.
    ///
    /// # Errors
    /// The errors of [`Device::describe`], before the job starts.
    pub fn train<J: AutodiffJob>(self, job: J) -> Result<J::Output> {
        match self {
            Device::Cpu => {
                Ok(job.run::<burn::backend::Autodiff<crate::CpuBackend>>(&Default::default()))
            }
            Device::Wgpu => wgpu_backend::train(job),
        }
    }
}

impl fmt::Display for Device {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

impl FromStr for Device {
    type Err = Error;

    fn from_str(s: &str) -> Result<Self> {
        Device::ALL
            .into_iter()
            .find(|d| d.name() == s)
            .ok_or_else(|| Error::Device(format!("`{s}` is not a device: `cpu` or `wgpu`")))
    }
}

/// The wgpu side, with the feature.
#[cfg(feature = "wgpu")]
mod wgpu_backend {
    use super::{AutodiffJob, BackendJob};
    use crate::{Error, GpuBackend, Result};
    use burn_wgpu::WgpuDevice;
    use burn_wgpu::graphics::{AutoGraphicsApi, GraphicsApi};
    use std::sync::OnceLock;

    /// The adapter burn-wgpu's default device will take (its own choice: the graphics API
    /// of `AutoGraphicsApi`, high-performance preference), asked of wgpu once per process:
    /// burn-wgpu panics where there is none.
    pub fn adapter() -> Result<String> {
        static ADAPTER: OnceLock<std::result::Result<String, String>> = OnceLock::new();
        ADAPTER
            .get_or_init(|| {
                let backend = AutoGraphicsApi::backend();
                let instance = wgpu::Instance::new(wgpu::InstanceDescriptor {
                    backends: backend.into(),
                    ..wgpu::InstanceDescriptor::new_without_display_handle()
                });
                let options = wgpu::RequestAdapterOptions {
                    power_preference: wgpu::PowerPreference::HighPerformance,
                    force_fallback_adapter: false,
                    compatible_surface: None,
                };
                let adapter = futures_lite::future::block_on(instance.request_adapter(&options))
                    .map_err(|e| {
                        format!(
                            "wgpu finds no {backend:?} adapter ({e}): install a driver (on \
                                 Debian, mesa-vulkan-drivers brings the software driver \
                                 lavapipe) or run on the CPU (--device cpu)"
                        )
                    })?;
                let info = adapter.get_info();
                Ok(format!(
                    "burn-wgpu on {} ({:?}, {:?}, {} {})",
                    info.name, info.device_type, info.backend, info.driver, info.driver_info
                ))
            })
            .clone()
            .map_err(Error::Device)
    }

    /// Runs `job` on [`GpuBackend`] once an adapter is known to exist.
    pub fn run<J: BackendJob>(job: J) -> Result<J::Output> {
        adapter()?;
        Ok(job.run::<GpuBackend>(&WgpuDevice::default()))
    }

    /// Runs `job` on `Autodiff<GpuBackend>` once an adapter is known to exist.
    pub fn train<J: AutodiffJob>(job: J) -> Result<J::Output> {
        adapter()?;
        Ok(job.run::<burn::backend::Autodiff<GpuBackend>>(&WgpuDevice::default()))
    }
}

/// The wgpu side, without the feature: every call is an error.
#[cfg(not(feature = "wgpu"))]
mod wgpu_backend {
    use super::{AutodiffJob, BackendJob};
    use crate::{Error, Result};

    fn not_built() -> Error {
        Error::Device(
            "this build has no wgpu backend: build with the `wgpu` feature of semgat \
             (`cargo xtask-wgpu`, or `--features semgat/wgpu`)"
                .into(),
        )
    }

    pub fn adapter() -> Result<String> {
        Err(not_built())
    }

    pub fn run<J: BackendJob>(_job: J) -> Result<J::Output> {
        Err(not_built())
    }

    pub fn train<J: AutodiffJob>(_job: J) -> Result<J::Output> {
        Err(not_built())
    }
}
