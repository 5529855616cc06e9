//! `compliant merge`.

/// Arguments of `compliant merge`.
#[derive(Debug, clap::Args)]
pub struct Args {}

/// Run `compliant merge`.
pub fn run(_args: Args) -> anyhow::Result<()> {
    anyhow::bail!("`compliant merge` is not built yet")
}
