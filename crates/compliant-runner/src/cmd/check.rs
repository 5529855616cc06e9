//! `compliant check`.

/// Arguments of `compliant check`.
#[derive(Debug, clap::Args)]
pub struct Args {}

/// Run `compliant check`.
pub fn run(_args: Args) -> anyhow::Result<()> {
    anyhow::bail!("`compliant check` is not built yet")
}
