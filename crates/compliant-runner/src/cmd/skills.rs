//! `compliant skills`.

/// Arguments of `compliant skills`.
#[derive(Debug, clap::Args)]
pub struct Args {}

/// Run `compliant skills`.
pub fn run(_args: Args) -> anyhow::Result<()> {
    anyhow::bail!("`compliant skills` is not built yet")
}
