//! `caustics suggest-quad IMAGE --mask M`: the draft quad from the object's cast shadow
//! ([`caustics::shadow`]), printed in the `--quad` format with the light's direction, so
//! `caustics render --auto-quad` and a script can use it.

use super::args::warn_non_finite;
use caustics::projection::Quad;
use caustics::shadow::{find_shadow, ShadowEstimate, ShadowParams};
use caustics::{io, Error, Result};
use clap::Args;
use std::path::{Path, PathBuf};

#[derive(Args, Debug)]
pub struct SuggestCmd {
    /// The photograph.
    pub image: PathBuf,
    /// The object's mask (white = object), the image's size.
    #[arg(long)]
    pub mask: PathBuf,
}

/// `x1,y1 x2,y2 x3,y3 x4,y4`, what `--quad` reads.
pub fn format_quad(q: &Quad) -> String {
    q.iter()
        .map(|c| format!("{:.1},{:.1}", c[0], c[1]))
        .collect::<Vec<_>>()
        .join(" ")
}

/// The two lines `suggest-quad` prints: `quad: …` and
/// `shadow: DIRECTION_DEG confidence C [elevation ELEVATION_DEG]`.
pub fn report(e: &ShadowEstimate) -> String {
    let mut shadow = format!(
        "shadow: {:.1} confidence {:.2}",
        e.direction_deg, e.confidence
    );
    if let Some(el) = e.elevation_deg {
        shadow.push_str(&format!(" elevation {el:.1}"));
    }
    format!("quad: {}\n{shadow}", format_quad(&e.quad))
}

/// The shadow of `image`'s object under `mask`; no shadow is an error saying why.
pub fn estimate(image: &caustics::Image, mask: &caustics::Plane) -> Result<ShadowEstimate> {
    find_shadow(image, mask, &ShadowParams::default())?.map_err(|why| Error::Stage {
        stage: "suggest-quad",
        reason: why.to_string(),
    })
}

fn load(image: &Path, mask: &Path) -> Result<(caustics::Image, caustics::Plane)> {
    let (img, info) = io::load_image(image)?;
    warn_non_finite(image, &info);
    let mask = io::load_mask(mask, Some(img.size()))?;
    Ok((img, mask))
}

/// Runs `caustics suggest-quad`.
pub fn run(c: &SuggestCmd) -> Result<()> {
    let (image, mask) = load(&c.image, &c.mask)?;
    println!("{}", report(&estimate(&image, &mask)?));
    Ok(())
}
