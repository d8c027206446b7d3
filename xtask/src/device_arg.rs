//! The `--device cpu|wgpu` flag, shared by the subcommands that run a network.

use anyhow::Context;
use semgat::Device;

/// Where a command's networks run.
#[derive(Clone, Copy, Debug, clap::Args)]
pub struct DeviceArg {
    /// `cpu` (burn-ndarray) or `wgpu` (burn-wgpu: a GPU, or the software Vulkan driver
    /// lavapipe; needs a build with the `wgpu` feature: `cargo xtask-wgpu ...`).
    #[arg(long, default_value = "cpu")]
    pub device: Device,
}

impl DeviceArg {
    /// The device, once it is known to run; a wgpu device's adapter is named on stderr.
    ///
    /// # Errors
    /// `--device wgpu` in a build without the feature, or without an adapter.
    pub fn checked(self) -> anyhow::Result<Device> {
        let what = self
            .device
            .describe()
            .with_context(|| format!("--device {}", self.device))?;
        if self.device != Device::Cpu {
            eprintln!("running on {what}");
        }
        Ok(self.device)
    }
}
