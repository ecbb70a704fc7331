//! `caustics symmetry`: the phase symmetry S of a depth map (paper eq. 1), read as is,
//! written as a float EXR; prints `theta: DEG`.

use super::args::{progress_control, FilterArgs};
use caustics::edit::EditParams;
use caustics::pipeline;
use caustics::symmetry::{self, FilterParams, Padding, Spectrum};
use caustics::{io, Result};
use clap::Args;
use std::path::PathBuf;
use std::sync::Arc;

#[derive(Args, Debug)]
pub struct SymmetryCmd {
    /// Depth map, read as is (multi-channel: luminance; 8/16-bit: normalised to [0, 1]).
    pub input: PathBuf,
    /// Read the input's OpenEXR layer NAME (its NAME.Y channel, e.g. `depth` of a
    /// `render --exr-layers` file) instead of its main channels.
    #[arg(long, value_name = "NAME")]
    pub layer: Option<String>,
    /// Output: S as a single-channel float EXR of the input's size.
    #[arg(short, long)]
    pub output: PathBuf,
    /// Mask whose pixels weight the θ* search (white = object).
    #[arg(long)]
    pub mask: Option<PathBuf>,
    /// Number of directions d, 1..=20.
    #[arg(long, short = 'd', default_value_t = 1)]
    pub directions: u32,
    /// Smallest wavelength, in the input's pixels.
    #[arg(long = "min-wavelength", value_name = "PX", default_value_t = 3.0)]
    pub min_wavelength: f64,
    /// Zero padding on each side, in pixels, for every scale (default: the export's exact
    /// rule for d, as the pipeline's full-resolution maps: within 5e-3 of an unbounded
    /// padding); 0 analyses the input periodically, as Kovesi's code does.
    #[arg(long, value_name = "PX")]
    pub pad: Option<usize>,
    #[command(flatten)]
    pub filter: FilterArgs,
}

/// Runs `caustics symmetry`.
pub fn run(c: &SymmetryCmd) -> Result<()> {
    let depth = io::load_plane_layer(&c.input, c.layer.as_deref())?;
    let mask = match &c.mask {
        Some(m) => Some(io::load_mask(m, Some((depth.width, depth.height)))?),
        None => None,
    };
    let mut f = FilterParams {
        min_wavelength: c.min_wavelength,
        ..FilterParams::default()
    };
    c.filter.apply(&mut f);
    f.validate()?;
    symmetry::validate_d(c.directions)?;
    // The pipeline's padding rules, so a map from here matches `render`'s: the θ* search's
    // (`frame.pad` largest wavelengths) and the export's exact one for the map.
    let frame = EditParams::default().frame;
    let (search_pad, pad) = match c.pad {
        Some(p) => (p, Padding::uniform(p, f.nscale)),
        None => (
            pipeline::pad_pixels(&frame, &f),
            pipeline::export_padding(&frame, &f, c.directions, (depth.width, depth.height)),
        ),
    };
    let (ctl, bar) = progress_control();
    let spectra = pad.spectra(&depth, &f)?;
    let theta = match c.filter.theta {
        Some(t) => t.rem_euclid(180.0),
        None => {
            let spec = if pad.is_uniform() && search_pad == pad.largest() {
                spectra[0].clone()
            } else {
                Arc::new(Spectrum::try_new(&depth, search_pad)?)
            };
            symmetry::search_theta(
                &spec,
                &f,
                mask.as_ref(),
                c.filter.search().unwrap_or_default(),
                &ctl,
            )?
            .theta_deg
        }
    };
    let spectra: Vec<&Spectrum> = spectra.iter().map(|s| &**s).collect();
    let map = symmetry::phase_symmetry_scales(&spectra, &f, c.directions, theta, &ctl)?;
    if let Some(b) = bar {
        b.finish_and_clear();
    }
    if let Some(reason) = &map.empty {
        eprintln!("warning: the map is empty: {reason}");
    }
    io::save_plane_exr(&c.output, &map.map)?;
    println!("theta: {theta}");
    Ok(())
}
