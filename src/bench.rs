//! `caustics bench` (being written).
#[derive(clap::Args, Debug)]
pub struct BenchCmd {
    /// Under a minute.
    #[arg(long)]
    pub quick: bool,
}

pub fn run(_c: &BenchCmd) -> crate::Result<()> {
    Err(crate::Error::Stage { stage: "bench", reason: "not built yet".into() })
}
