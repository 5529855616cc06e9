//! `compliant run`.

/// Arguments of `compliant run`.
#[derive(Debug, clap::Args)]
pub struct Args {}

/// Run `compliant run`.
pub fn run(_args: Args) -> anyhow::Result<()> {
    anyhow::bail!("`compliant run` is not built yet")
}
