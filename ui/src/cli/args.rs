//! What the subcommands share: the filter and depth flags (paper names, on top of the
//! defaults or a project's values), the quad and tint syntax, the terminal's progress bar
//! and the warning for sanitised pixels.

use caustics::control::Control;
use caustics::depth::DepthParams;
use caustics::projection::{validate_quad, Quad};
use caustics::symmetry::{FilterParams, Spread, ThetaSearch};
use caustics::{io, Error, Result};
use clap::{Args, ValueEnum};
use std::io::IsTerminal;
use std::path::Path;
use std::sync::{Arc, Mutex};

#[derive(Clone, Copy, Debug, ValueEnum)]
pub enum SpreadArg {
    Gaussian,
    Cosine,
}

#[derive(Clone, Copy, Debug, ValueEnum)]
pub enum SearchArg {
    Exhaustive,
    CoarseToFine,
}

/// Filter flags shared by `symmetry` and `render` (paper names).
#[derive(Args, Debug, Clone)]
pub struct FilterArgs {
    /// Number of wavelet scales n.
    #[arg(long, value_name = "N")]
    pub scales: Option<u32>,
    /// Ratio between successive scales' wavelengths.
    #[arg(long, value_name = "X")]
    pub mult: Option<f64>,
    /// Log-Gabor bandwidth σ/f0.
    #[arg(long = "sigma-onf", value_name = "X")]
    pub sigma_onf: Option<f64>,
    /// Angular overlap θ/σθ (paper: 1.2).
    #[arg(long = "dtheta-on-sigma", value_name = "X")]
    pub dtheta_on_sigma: Option<f64>,
    /// Noise threshold factor k: T = μR + k σR (paper: 2 or 3).
    #[arg(long, value_name = "X", conflicts_with = "noise_threshold")]
    pub k: Option<f64>,
    /// Fixed noise threshold T instead of the automatic estimate.
    #[arg(long = "noise-threshold", value_name = "T")]
    pub noise_threshold: Option<f64>,
    /// ε of eq. 1.
    #[arg(long, value_name = "X")]
    pub epsilon: Option<f64>,
    /// 0: both; 1: bright symmetric features only; -1: dark only.
    #[arg(long, value_name = "P", allow_hyphen_values = true)]
    pub polarity: Option<i32>,
    /// Angular spread: the paper's Gaussian or Kovesi's raised cosine.
    #[arg(long, value_enum)]
    pub spread: Option<SpreadArg>,
    /// θ* in degrees (anticlockwise from +x as displayed); searched when absent.
    #[arg(long, value_name = "DEG", allow_hyphen_values = true)]
    pub theta: Option<f64>,
    /// How θ* is searched when --theta is absent.
    #[arg(long = "theta-search", value_enum)]
    pub theta_search: Option<SearchArg>,
}

impl FilterArgs {
    /// Sets the filter parameters given on the command line.
    pub fn apply(&self, f: &mut FilterParams) {
        if let Some(v) = self.scales {
            f.nscale = v;
        }
        if let Some(v) = self.mult {
            f.mult = v;
        }
        if let Some(v) = self.sigma_onf {
            f.sigma_onf = v;
        }
        if let Some(v) = self.dtheta_on_sigma {
            f.dtheta_on_sigma = v;
        }
        if let Some(v) = self.k {
            f.k = v;
        }
        if let Some(v) = self.noise_threshold {
            f.noise_threshold = Some(v);
        }
        if let Some(v) = self.epsilon {
            f.epsilon = v;
        }
        if let Some(v) = self.polarity {
            f.polarity = v;
        }
        if let Some(s) = self.spread {
            f.spread = match s {
                SpreadArg::Gaussian => Spread::Gaussian,
                SpreadArg::Cosine => Spread::Cosine,
            };
        }
    }

    /// The θ* search asked for, if any.
    pub fn search(&self) -> Option<ThetaSearch> {
        self.theta_search.map(|s| match s {
            SearchArg::Exhaustive => ThetaSearch::Exhaustive,
            SearchArg::CoarseToFine => ThetaSearch::CoarseToFine,
        })
    }
}

/// Depth-stage flags (paper 3.1; see `caustics::depth`).
#[derive(Args, Debug, Clone, Default)]
pub struct DepthArgs {
    /// Sigmoid compression exponent n (0: off).
    #[arg(long, value_name = "N")]
    pub compression: Option<f64>,
    /// Bilateral spatial σ, fraction of the object's size.
    #[arg(long = "spatial-sigma", value_name = "F")]
    pub spatial_sigma: Option<f64>,
    /// Bilateral range σ, fraction of the object's luminance spread.
    #[arg(long = "range-sigma", value_name = "F")]
    pub range_sigma: Option<f64>,
    /// Reshaping exponent on the normalised luminance.
    #[arg(long, value_name = "X")]
    pub gamma: Option<f64>,
    /// Depth of the object's darkest point.
    #[arg(long, value_name = "F")]
    pub lift: Option<f64>,
    /// Width of the fall to 0 at the silhouette, fraction of the object's size.
    #[arg(long = "edge-falloff", value_name = "F")]
    pub edge_falloff: Option<f64>,
    /// Bright is deep (dark objects).
    #[arg(long)]
    pub invert: bool,
    /// Mask feather radius, pixels.
    #[arg(long, value_name = "PX")]
    pub feather: Option<f64>,
}

impl DepthArgs {
    /// Sets the depth parameters given on the command line.
    pub fn apply(&self, d: &mut DepthParams) {
        if let Some(v) = self.compression {
            d.compression = v;
        }
        if let Some(v) = self.spatial_sigma {
            d.spatial_sigma = v;
        }
        if let Some(v) = self.range_sigma {
            d.range_sigma = v;
        }
        if let Some(v) = self.gamma {
            d.gamma = v;
        }
        if let Some(v) = self.lift {
            d.lift = v;
        }
        if let Some(v) = self.edge_falloff {
            d.edge_falloff = v;
        }
        if self.invert {
            d.invert = true;
        }
        if let Some(v) = self.feather {
            d.feather = v;
        }
    }
}

#[derive(Clone, Copy, Debug, ValueEnum)]
pub enum HighlightArg {
    Clip,
    Rolloff,
}

/// `--colour`: the export's colour encoding.
#[derive(Clone, Copy, Debug, ValueEnum)]
pub enum ColourArg {
    /// The photo's embedded ICC profile, written into the file (sRGB when it had none).
    Source,
    /// sRGB, no profile.
    Srgb,
}

impl From<ColourArg> for caustics::io::ExportColour {
    fn from(c: ColourArg) -> Self {
        match c {
            ColourArg::Source => caustics::io::ExportColour::Source,
            ColourArg::Srgb => caustics::io::ExportColour::Srgb,
        }
    }
}

/// A warning when the photo's embedded ICC profile could not be used (its colour was read as
/// sRGB).
pub fn warn_profile_ignored(path: &Path, info: &io::ImageInfo) {
    if info.colour == io::ColourSource::ProfileIgnored {
        eprintln!(
            "warning: {}: the embedded ICC profile cannot be used; the colours are read as sRGB",
            path.display()
        );
    }
}

/// Parses `"x1,y1 x2,y2 x3,y3 x4,y4"`.
pub fn parse_quad(s: &str) -> Result<Quad> {
    let bad = |why: &str| Error::param("quad", s, why.to_string());
    let pts: Vec<&str> = s.split_whitespace().collect();
    if pts.len() != 4 {
        return Err(bad("expected four corners \"x1,y1 x2,y2 x3,y3 x4,y4\""));
    }
    let mut q = [[0.0; 2]; 4];
    for (i, p) in pts.iter().enumerate() {
        let (x, y) = p.split_once(',').ok_or_else(|| bad("each corner is x,y"))?;
        q[i] = [
            x.trim()
                .parse()
                .map_err(|_| bad("corner coordinates must be numbers"))?,
            y.trim()
                .parse()
                .map_err(|_| bad("corner coordinates must be numbers"))?,
        ];
    }
    validate_quad(&q)?;
    Ok(q)
}

pub fn parse_tint(s: &str) -> Result<[f32; 3]> {
    let v: Vec<f32> = s
        .split(',')
        .map(|c| c.trim().parse::<f32>())
        .collect::<std::result::Result<_, _>>()
        .map_err(|_| Error::param("tint", s, "expected \"r,g,b\""))?;
    match v[..] {
        [r, g, b] => Ok([r, g, b]),
        _ => Err(Error::param("tint", s, "expected \"r,g,b\"")),
    }
}

/// `--light D,E[,DIST]`: the shadow's direction in the image and the light's elevation,
/// degrees, and its distance in object heights or `far` (the default).
pub fn parse_light(s: &str) -> Result<caustics::lens::LightSetting> {
    let bad = || {
        Error::param(
            "light",
            s,
            "expected \"direction,elevation[,distance|far]\"",
        )
    };
    let parts: Vec<&str> = s.split(',').map(str::trim).collect();
    let num = |t: &str| t.parse::<f64>().map_err(|_| bad());
    let (direction, elevation, distance) = match parts[..] {
        [d, e] => (num(d)?, num(e)?, None),
        [d, e, "far"] => (num(d)?, num(e)?, None),
        [d, e, k] => (num(d)?, num(e)?, Some(num(k)?)),
        _ => return Err(bad()),
    };
    Ok(caustics::lens::LightSetting {
        direction,
        elevation,
        distance,
    })
}

/// A progress bar on a terminal, nothing otherwise.
pub fn progress_control() -> (Control, Option<indicatif::ProgressBar>) {
    if !std::io::stderr().is_terminal() {
        return (Control::default(), None);
    }
    let bar = indicatif::ProgressBar::new(1000);
    bar.set_style(
        indicatif::ProgressStyle::with_template("{spinner} {msg:>12} [{bar:40}] {percent:>3}%")
            .unwrap()
            .progress_chars("=> "),
    );
    let b = bar.clone();
    let last = Mutex::new(String::new());
    let f = Arc::new(move |stage: &str, frac: f32| {
        let mut l = last.lock().unwrap();
        if *l != stage {
            b.set_message(stage.to_string());
            *l = stage.to_string();
        }
        b.set_position((frac * 1000.0) as u64);
    });
    (Control::default().with_progress(f), Some(bar))
}

/// Warns on stderr when decoding `path` replaced NaN or infinite values.
pub fn warn_non_finite(path: &Path, info: &io::ImageInfo) {
    if info.non_finite > 0 {
        eprintln!(
            "warning: {}: {} pixels held NaN or infinite values and were replaced",
            path.display(),
            info.non_finite
        );
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn quad_parsing() {
        let q = parse_quad("1,2 10,2 10.5,9 1,9").unwrap();
        assert_eq!(q[2], [10.5, 9.0]);
        assert!(parse_quad("1,2 3,4").is_err());
        assert!(parse_quad("a,2 10,2 10,9 1,9").is_err());
        assert!(parse_quad("0,0 0,0 10,9 1,9")
            .unwrap_err()
            .to_string()
            .contains("same point"));
    }
}
