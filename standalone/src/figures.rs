//! placeholder
use anyhow::Result;
#[derive(Debug, Clone, clap::Args)]
pub struct FiguresArgs {}
pub fn run(_: &FiguresArgs) -> Result<()> { Ok(()) }
