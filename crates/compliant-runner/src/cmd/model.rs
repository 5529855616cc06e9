//! `compliant model`.

/// Arguments of `compliant model`.
#[derive(Debug, clap::Args)]
pub struct Args {}

/// Run `compliant model`.
pub fn run(_args: Args) -> anyhow::Result<()> {
    anyhow::bail!("`compliant model` is not built yet")
}
