//! `compliant fit`.

/// Arguments of `compliant fit`.
#[derive(Debug, clap::Args)]
pub struct Args {}

/// Run `compliant fit`.
pub fn run(_args: Args) -> anyhow::Result<()> {
    anyhow::bail!("`compliant fit` is not built yet")
}
