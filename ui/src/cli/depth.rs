//! `caustics depth`: the depth recovered from an image's luminance over a mask (paper 3.1),
//! at the image's size.

use super::args::{warn_non_finite, DepthArgs};
use caustics::edit::EditParams;
use caustics::{io, pipeline, Result};
use clap::Args;
use std::path::PathBuf;

#[derive(Args, Debug)]
pub struct DepthCmd {
    pub image: PathBuf,
    /// Read the image's OpenEXR layer NAME (NAME.R/G/B or NAME.Y) instead of its main
    /// channels.
    #[arg(long, value_name = "NAME")]
    pub layer: Option<String>,
    #[arg(long)]
    pub mask: PathBuf,
    /// Output depth map (EXR float, or PNG/TIFF 16-bit).
    #[arg(short, long)]
    pub output: PathBuf,
    #[command(flatten)]
    pub depth: DepthArgs,
}

/// Runs `caustics depth`.
pub fn run(c: &DepthCmd) -> Result<()> {
    let (image, info) = io::load_image_layer(&c.image, c.layer.as_deref())?;
    warn_non_finite(&c.image, &info);
    let mask = io::load_mask(&c.mask, Some(image.size()))?;
    let mut params = EditParams::default();
    c.depth.apply(&mut params.depth);
    params.validate()?;
    let geom = pipeline::frame_geometry(&mask, &params, 1)?;
    let lum = image.luminance_in(geom.frame);
    let m = mask.crop(geom.frame);
    let d = caustics::depth::recover_depth(&lum, &m, geom.object_size, 1.0, &params.depth)?;
    let full = d.placed(geom.frame.x, geom.frame.y, image.width, image.height)?;
    match io::FileFormat::from_path(&c.output)? {
        io::FileFormat::Exr => io::save_plane_exr(&c.output, &full),
        _ => io::save_plane_png16(&c.output, &full),
    }
}
