//! The `caustics` command line: the engine driven headless.
//!
//! `caustics symmetry`, `caustics depth`, `caustics render` and `caustics bench`; the binary
//! in `ui/` opens the editor when it gets no subcommand.

use crate::control::Control;
use crate::depth::DepthParams;
use crate::edit::{EditParams, MapParams};
use crate::pipeline::{self, Inputs, Pipeline};
use crate::project::Project;
use crate::projection::Quad;
use crate::raster::Plane;
use crate::symmetry::{self, FilterParams, Spectrum, Spread, ThetaSearch};
use crate::{io, Error, Result};
use clap::{Args, Parser, Subcommand, ValueEnum};
use std::io::IsTerminal;
use std::path::{Path, PathBuf};
use std::sync::{Arc, Mutex};

/// The subcommands, so the editor binary knows what to hand to the CLI.
pub const SUBCOMMANDS: &[&str] = &["symmetry", "depth", "render", "bench", "help"];

#[derive(Parser, Debug)]
#[command(
    name = "caustics",
    version,
    about = "Procedural caustics in single images (Gutierrez et al. 2008)",
    long_about = "Adds plausible caustics to a photograph: depth from the object's luminance, \
                  phase symmetry of that depth, projected onto a quadrilateral and added to the \
                  image's luminance. Without a subcommand, `caustics [FILE]` opens the editor."
)]
pub struct Cli {
    #[command(subcommand)]
    pub command: Command,
}

// Parsed once per process: the size difference between variants costs nothing.
#[allow(clippy::large_enum_variant)]
#[derive(Subcommand, Debug)]
pub enum Command {
    /// Phase symmetry S of a depth map (paper eq. 1), written as a float EXR.
    Symmetry(SymmetryCmd),
    /// Depth recovered from an image's luminance over a mask (paper 3.1).
    Depth(DepthCmd),
    /// The whole edit: depth, maps, projection, composite.
    Render(RenderCmd),
    /// Benchmarks each stage and the speed/accuracy trade of the preview.
    Bench(crate::bench::BenchCmd),
}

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
    fn apply(&self, f: &mut FilterParams) {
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

    fn search(&self) -> Option<ThetaSearch> {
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
    fn apply(&self, d: &mut DepthParams) {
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

#[derive(Args, Debug)]
pub struct SymmetryCmd {
    /// Depth map, read as is (multi-channel: luminance; 8/16-bit: normalised to [0, 1]).
    pub input: PathBuf,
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
    /// Zero padding on each side, in pixels (default: `frame.pad`, 1 largest wavelength, as
    /// in the pipeline); 0 analyses the input periodically, as Kovesi's code does.
    #[arg(long, value_name = "PX")]
    pub pad: Option<usize>,
    #[command(flatten)]
    pub filter: FilterArgs,
}

#[derive(Args, Debug)]
pub struct DepthCmd {
    pub image: PathBuf,
    #[arg(long)]
    pub mask: PathBuf,
    /// Output depth map (EXR float, or PNG/TIFF 16-bit).
    #[arg(short, long)]
    pub output: PathBuf,
    #[command(flatten)]
    pub depth: DepthArgs,
}

#[derive(Args, Debug)]
pub struct RenderCmd {
    /// The photograph the caustic is added to.
    #[arg(required_unless_present = "project")]
    pub image: Option<PathBuf>,
    /// A project file holding the whole edit.
    #[arg(long, conflicts_with_all = ["image", "mask", "quad", "depth_source"])]
    pub project: Option<PathBuf>,
    #[arg(long, required_unless_present = "project")]
    pub mask: Option<PathBuf>,
    /// Corners "x1,y1 x2,y2 x3,y3 x4,y4" in image pixels: top-left, top-right,
    /// bottom-right, bottom-left of the map.
    #[arg(long, required_unless_present = "project", allow_hyphen_values = true)]
    pub quad: Option<String>,
    /// Directions of map 1.
    #[arg(long)]
    pub d1: Option<u32>,
    /// Strength α of map 1.
    #[arg(long)]
    pub alpha1: Option<f64>,
    /// Directions of map 2 (switches map 2 on).
    #[arg(long)]
    pub d2: Option<u32>,
    /// Strength α of map 2 (switches map 2 on).
    #[arg(long)]
    pub alpha2: Option<f64>,
    /// The opaque original depth is recovered from (same size as IMAGE).
    #[arg(long = "depth-source")]
    pub depth_source: Option<PathBuf>,
    /// Smallest wavelength as a fraction of the object's size.
    #[arg(long = "min-wavelength-frac", value_name = "F")]
    pub min_wavelength_frac: Option<f64>,
    /// Quad edge feather, fraction of the map's frame.
    #[arg(long = "quad-feather", value_name = "F")]
    pub quad_feather: Option<f64>,
    /// Let the caustic fall on the object's own pixels.
    #[arg(long = "on-object")]
    pub on_object: bool,
    /// Light colour "r,g,b" (linear) for coloured glass.
    #[arg(long)]
    pub tint: Option<String>,
    /// Output image; the format follows the extension (png, jpg, tif, exr).
    #[arg(short, long)]
    pub output: Option<PathBuf>,
    /// Also write the edit as a project file.
    #[arg(long = "save-project")]
    pub save_project: Option<PathBuf>,
    /// Bits per sample for PNG/TIFF output (8 or 16).
    #[arg(long)]
    pub bits: Option<u8>,
    /// Write EXR as half floats.
    #[arg(long = "exr-half")]
    pub exr_half: bool,
    /// LDR highlights above 1: clip, or roll off smoothly.
    #[arg(long, value_enum, default_value_t = HighlightArg::Clip)]
    pub highlights: HighlightArg,
    #[command(flatten)]
    pub filter: FilterArgs,
    #[command(flatten)]
    pub depth: DepthArgs,
}

#[derive(Clone, Copy, Debug, ValueEnum)]
pub enum HighlightArg {
    Clip,
    Rolloff,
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
    crate::projection::validate_quad(&q)?;
    Ok(q)
}

fn parse_tint(s: &str) -> Result<[f32; 3]> {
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

/// A progress bar on a terminal, nothing otherwise.
fn progress_control() -> (Control, Option<indicatif::ProgressBar>) {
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

fn warn_non_finite(path: &Path, info: &io::ImageInfo) {
    if info.non_finite > 0 {
        eprintln!(
            "warning: {}: {} pixels held NaN or infinite values and were replaced",
            path.display(),
            info.non_finite
        );
    }
}

fn run_symmetry(c: &SymmetryCmd) -> Result<()> {
    let depth = io::load_plane(&c.input)?;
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
    // The pipeline's padding rule, so a map from here matches the editor's and `render`'s.
    let pad = c
        .pad
        .unwrap_or_else(|| pipeline::pad_pixels(&EditParams::default().frame, &f));
    let (ctl, bar) = progress_control();
    let spec = Spectrum::try_new(&depth, pad)?;
    let theta = match c.filter.theta {
        Some(t) => t.rem_euclid(180.0),
        None => {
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
    let map = symmetry::phase_symmetry(&spec, &f, c.directions, theta, &ctl)?;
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

fn run_depth(c: &DepthCmd) -> Result<()> {
    let (image, info) = io::load_image(&c.image)?;
    warn_non_finite(&c.image, &info);
    let mask = io::load_mask(&c.mask, Some(image.size()))?;
    let mut params = EditParams::default();
    c.depth.apply(&mut params.depth);
    params.validate()?;
    let geom = pipeline::frame_geometry(&mask, &params, 1)?;
    let lum = image.luminance_in(geom.frame);
    let m = mask.crop(geom.frame);
    let d = crate::depth::recover_depth(&lum, &m, geom.object_size, 1.0, &params.depth)?;
    // Paste the frame back at image size.
    let mut full = Plane::new(image.width, image.height);
    for y in 0..d.height {
        for x in 0..d.width {
            let (ix, iy) = (geom.frame.x + x as i64, geom.frame.y + y as i64);
            if ix >= 0 && iy >= 0 && (ix as usize) < image.width && (iy as usize) < image.height {
                full.set(ix as usize, iy as usize, d.get(x, y));
            }
        }
    }
    match io::FileFormat::from_path(&c.output)? {
        io::FileFormat::Exr => io::save_plane_exr(&c.output, &full),
        _ => io::save_plane_png16(&c.output, &full),
    }
}

/// Applies the flags given on the command line on top of `p` (defaults, or a project's
/// parameters): a flag that is absent leaves its parameter as it is.
fn apply_render_flags(c: &RenderCmd, p: &mut EditParams) -> Result<()> {
    c.depth.apply(&mut p.depth);
    c.filter.apply(&mut p.filter);
    if c.filter.theta.is_some() {
        p.theta = c.filter.theta;
    }
    if let Some(s) = c.filter.search() {
        p.theta_search = s;
    }
    if let Some(v) = c.min_wavelength_frac {
        p.filter.min_wavelength = v;
    }
    if let Some(d) = c.d1 {
        p.maps[0].d = d;
    }
    if let Some(a) = c.alpha1 {
        p.maps[0].alpha = a;
    }
    if c.d1.is_some() || c.alpha1.is_some() {
        p.maps[0].enabled = true;
    }
    if c.d2.is_some() || c.alpha2.is_some() {
        p.maps[1] = MapParams {
            enabled: true,
            d: c.d2.unwrap_or(p.maps[1].d),
            alpha: c.alpha2.unwrap_or(p.maps[1].alpha),
        };
    }
    if let Some(q) = &c.quad {
        p.projection.quad = Some(parse_quad(q)?);
    }
    if let Some(f) = c.quad_feather {
        p.projection.feather = f;
    }
    if c.on_object {
        p.projection.on_object = true;
    }
    if let Some(t) = &c.tint {
        p.composite.tint = parse_tint(t)?;
    }
    p.validate()
}

fn run_render(c: &RenderCmd) -> Result<()> {
    let mut project = match &c.project {
        Some(path) => Project::load(path)?,
        None => Project {
            image: absolute(c.image.as_ref().expect("clap requires it")),
            depth_source: c.depth_source.as_ref().map(|p| absolute(p)),
            mask: absolute(c.mask.as_ref().expect("clap requires it")),
            params: EditParams::default(),
        },
    };
    apply_render_flags(c, &mut project.params)?;
    if c.output.is_none() && c.save_project.is_none() {
        return Err(Error::param(
            "output",
            "none",
            "give -o OUT for the image and/or --save-project P",
        ));
    }
    if let Some(out) = &c.output {
        // Refuse an unknown extension before the long computation.
        io::FileFormat::from_path(out)?;
    }
    let (image, info) = io::load_image(&project.image)?;
    warn_non_finite(&project.image, &info);
    let depth_source = match &project.depth_source {
        Some(p) => {
            let (d, i) = io::load_image(p)?;
            warn_non_finite(p, &i);
            Some(Arc::new(d))
        }
        None => None,
    };
    let mask = io::load_mask(&project.mask, Some(image.size()))?;
    let inputs = Inputs::new(Arc::new(image), depth_source, Arc::new(mask))?;
    if let (Some(p), None) = (&c.save_project, &c.output) {
        project.save(p)?;
    }
    if let Some(out) = &c.output {
        let (ctl, bar) = progress_control();
        let r = Pipeline::new().render(&inputs, &project.params, &ctl)?;
        if let Some(b) = bar {
            b.finish_and_clear();
        }
        for w in &r.maps.warnings {
            eprintln!("warning: {w}");
        }
        let opts = io::ExportOptions {
            bits: c.bits,
            exr_half: c.exr_half,
            highlights: match c.highlights {
                HighlightArg::Clip => io::Highlights::Clip,
                HighlightArg::Rolloff => io::Highlights::Rolloff,
            },
            ..io::ExportOptions::default()
        };
        io::save_image(out, &r.image, &opts)?;
        // Only an edit that rendered is worth a project file.
        if let Some(p) = &c.save_project {
            project.save(p)?;
        }
        println!("theta: {}", r.maps.theta);
    }
    Ok(())
}

fn absolute(p: &Path) -> PathBuf {
    std::path::absolute(p).unwrap_or_else(|_| p.to_path_buf())
}

/// Runs a parsed command.
pub fn run(cli: &Cli) -> Result<()> {
    match &cli.command {
        Command::Symmetry(c) => run_symmetry(c),
        Command::Depth(c) => run_depth(c),
        Command::Render(c) => run_render(c),
        Command::Bench(c) => crate::bench::run(c),
    }
}

/// Parses `args` (program name first) and runs; returns the exit status.
pub fn main_with_args<I, T>(args: I) -> i32
where
    I: IntoIterator<Item = T>,
    T: Into<std::ffi::OsString> + Clone,
{
    let cli = match Cli::try_parse_from(args) {
        Ok(c) => c,
        Err(e) => {
            let _ = e.print();
            return if e.use_stderr() { 2 } else { 0 };
        }
    };
    match run(&cli) {
        Ok(()) => 0,
        Err(e) => {
            eprintln!("error: {e}");
            1
        }
    }
}

pub fn main() -> i32 {
    main_with_args(std::env::args_os())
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
