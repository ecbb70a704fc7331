//! `caustics render`: the whole edit (depth, maps, projection, composite) from flags, a
//! project (of one or several caustic layers), or several projects' layers over one photo
//! (`--layer A.caustics --layer B.caustics`), written as an image and/or a project.

use super::args::{parse_light, parse_quad, parse_tint, progress_control, warn_non_finite};
use super::args::{warn_profile_ignored, ColourArg, DepthArgs, FilterArgs, HighlightArg};
use caustics::edit::{EditParams, MapParams};
use caustics::lens::Mode;
use caustics::pipeline::{plane_key, Inputs, LayerEdit, LayeredPipeline, LayeredRender};
use caustics::project::{Project, FIRST_LAYER_NAME};
use caustics::raster::{Image, Plane};
use caustics::{io, Error, Result};
use clap::Args;
use std::path::{Path, PathBuf};
use std::sync::Arc;

#[derive(Args, Debug)]
pub struct RenderCmd {
    /// The photograph the caustic is added to.
    #[arg(required_unless_present = "project")]
    pub image: Option<PathBuf>,
    /// A project file holding the whole edit (one caustic layer or several).
    #[arg(long, conflicts_with_all = ["image", "mask", "quad", "auto_quad", "depth_source"])]
    pub project: Option<PathBuf>,
    /// A project whose caustic layers are composited over IMAGE (repeat it: every
    /// project's layers, in order, make one edit; their own photos are not read).
    #[arg(
        long = "layer",
        value_name = "PROJECT",
        requires = "image",
        conflicts_with_all = ["project", "mask", "quad", "auto_quad", "depth_source"]
    )]
    pub layers: Vec<PathBuf>,
    #[arg(long, required_unless_present_any = ["project", "layers"])]
    pub mask: Option<PathBuf>,
    /// Corners "x1,y1 x2,y2 x3,y3 x4,y4" in image pixels: top-left, top-right,
    /// bottom-right, bottom-left of the map.
    #[arg(
        long,
        required_unless_present_any = ["project", "auto_quad", "layers"],
        allow_hyphen_values = true
    )]
    pub quad: Option<String>,
    /// The quad proposed from the object's cast shadow (as `caustics suggest-quad` prints
    /// it) instead of --quad.
    #[arg(long = "auto-quad", conflicts_with = "quad")]
    pub auto_quad: bool,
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
    /// Grow every mask by PX pixels before the edit (shrink it when negative; at most 64):
    /// takes in the object's edge a mask misses, which the glass would show as an outline.
    #[arg(
        long = "mask-grow",
        value_name = "PX",
        allow_negative_numbers = true,
        conflicts_with = "save_project"
    )]
    pub mask_grow: Option<i32>,
    /// Let the caustic fall on the object's own pixels.
    #[arg(long = "on-object")]
    pub on_object: bool,
    /// Light colour "r,g,b" (linear) for coloured glass.
    #[arg(long)]
    pub tint: Option<String>,
    /// Output image; the format follows the extension (png, jpg, tif, exr).
    #[arg(short, long)]
    pub output: Option<PathBuf>,
    /// Also write the caustic alone, the light the edit adds, as an additive layer over the
    /// original (format from the extension: exr linear float, png/tif 16-bit sRGB).
    #[arg(long = "caustic-out", value_name = "LAYER", requires = "output")]
    pub caustic_out: Option<PathBuf>,
    /// Write OUT (which must be .exr) with named layers: the composite (R,G,B[,A]),
    /// caustic.R/G/B, mask.Y, depth.Y, map1.Y, map2.Y.
    #[arg(long = "exr-layers", requires = "output")]
    pub exr_layers: bool,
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
    /// PNG/JPEG/TIFF colour: `source` (the photo's embedded ICC profile, written into OUT;
    /// sRGB when it has none) or `srgb` (converted to sRGB, no profile).
    #[arg(long, value_enum, default_value_t = ColourArg::Source)]
    pub colour: ColourArg,
    /// The look: `focused` (default; the light gathered through the glass into cores and
    /// crescents) or `paper` (the paper's eq. 1 maps warped onto the quad, as published).
    #[arg(long, value_parser = ["paper", "focused"])]
    pub mode: Option<String>,
    /// Focused mode: 0 soft … 1 sharp (default 0.8).
    #[arg(long, value_name = "F")]
    pub focus: Option<f64>,
    /// Focused mode: the share of the light the object withholds from its shadow that comes
    /// back focused (default 1).
    #[arg(long, value_name = "S")]
    pub strength: Option<f64>,
    /// Focused mode: set the light by hand instead of fitting it to the shadow in the quad:
    /// where the shadow runs in the image (degrees anticlockwise from image right, as the
    /// `light:` line prints it), the elevation (5-85 degrees) and the distance in object
    /// heights (1.2-1000) or `far` (the default: parallel light).
    #[arg(long, value_name = "D,E[,DIST]", allow_hyphen_values = true)]
    pub light: Option<String>,
    /// Focused mode: the shape of the glass body the light goes through: `auto` (the
    /// default: a block where the silhouette is a box's, else a body of revolution, a
    /// sphere where it is a disc), `turned` (a body of revolution: a glass, a bottle, a
    /// vase; a sphere where the silhouette is a disc) or `block` (the box that
    /// best matches the silhouette, however loosely the mask was painted). With --glass, the
    /// view through a standing object goes through the same body. The `body:` line says
    /// which was used.
    #[arg(long, value_parser = ["auto", "turned", "block"])]
    pub shape: Option<String>,
    /// The glass's index of refraction (default 1.5): the focused caustic's and, with
    /// --glass, what is seen through the object (1 bends nothing).
    #[arg(long, value_name = "N")]
    pub ior: Option<f64>,
    /// Make the object glass first (Khan et al. 2006): what it hides rebuilt from the
    /// photo, seen through it bent by its depth, its highlights kept; then the caustic is
    /// added. Depth comes from IMAGE itself unless --depth-source names another.
    #[arg(long)]
    pub glass: bool,
    /// The glass's colour "r,g,b" (linear; transmittance at its thickest part). Default:
    /// the caustic's light colour (--tint).
    #[arg(long = "glass-tint", value_name = "R,G,B")]
    pub glass_tint: Option<String>,
    /// Frosting of the glass, 0 clear … 1 frosted (a blur of what is seen through).
    #[arg(long, value_name = "F")]
    pub frost: Option<f64>,
    /// The share of the opaque object's highlights the glass keeps, 0 … 1 (default 1).
    #[arg(long = "glass-highlights", value_name = "H")]
    pub glass_highlights: Option<f64>,
    /// How the glass body stands: `auto` (default: lying where the photo shows a hole
    /// through the object, a ring; else standing), `standing` (a bottle, a vase) or `lying`
    /// (a ring, a dish).
    #[arg(long = "glass-body", value_parser = ["auto", "standing", "lying"])]
    pub glass_body: Option<String>,
    #[command(flatten)]
    pub filter: FilterArgs,
    #[command(flatten)]
    pub depth: DepthArgs,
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
    if let Some(m) = &c.mode {
        p.mode = Mode::parse(m).expect("clap checks the value");
    }
    if let Some(f) = c.focus {
        p.lens.focus = f;
    }
    if let Some(s) = c.strength {
        p.lens.strength = s;
    }
    if let Some(n) = c.ior {
        p.lens.ior = n;
    }
    if let Some(b) = &c.shape {
        p.lens.shape = caustics::lens::BodyShape::parse(b).expect("clap checks the value");
    }
    if let Some(l) = &c.light {
        p.lens.light = Some(parse_light(l)?);
    }
    if c.glass {
        p.glass.enabled = true;
    }
    if let Some(t) = &c.glass_tint {
        p.glass.tint = Some(parse_tint(t)?);
    }
    if let Some(f) = c.frost {
        p.glass.frost = f;
    }
    if let Some(h) = c.glass_highlights {
        p.glass.highlights = h;
    }
    if let Some(b) = &c.glass_body {
        p.glass.body = caustics::glass::BodyPose::parse(b).expect("clap checks the value");
    }
    p.validate()
}

/// The edit the command line names: flags, a project, or several projects' layers.
fn edit_of(c: &RenderCmd) -> Result<Project> {
    if let Some(path) = &c.project {
        return Project::load(path);
    }
    let image = absolute(c.image.as_ref().expect("clap requires it"));
    if c.layers.is_empty() {
        return Ok(Project::single(
            image,
            c.depth_source.as_ref().map(|p| absolute(p)),
            absolute(c.mask.as_ref().expect("clap requires it")),
            EditParams::default(),
        ));
    }
    merge_layers(image, &c.layers)
}

/// One edit of every layer of `projects`, in order, over `image`. The projects must agree on
/// the depth source (one per photo); a project's one layer still named
/// [`FIRST_LAYER_NAME`] takes the project's file name, so the merged layers say where they
/// came from.
fn merge_layers(image: PathBuf, projects: &[PathBuf]) -> Result<Project> {
    let mut merged = Project {
        image,
        depth_source: None,
        layers: Vec::new(),
    };
    for (n, path) in projects.iter().enumerate() {
        let p = Project::load(path)?;
        if n == 0 {
            merged.depth_source = p.depth_source.clone();
        } else if p.depth_source != merged.depth_source {
            return Err(Error::param(
                "layer",
                path.display(),
                format!(
                    "its depth source ({}) differs from the first project's ({}): the layers \
                     of one edit share the photo's depth source",
                    describe(&p.depth_source),
                    describe(&merged.depth_source)
                ),
            ));
        }
        let single = p.layers.len() == 1;
        for mut l in p.layers {
            if single && l.name == FIRST_LAYER_NAME {
                if let Some(stem) = path.file_stem().and_then(|s| s.to_str()) {
                    l.name = stem.to_string();
                }
            }
            merged.layers.push(l);
        }
    }
    merged.validate()?;
    Ok(merged)
}

fn describe(p: &Option<PathBuf>) -> String {
    match p {
        Some(p) => p.display().to_string(),
        None => "the photo itself".into(),
    }
}

/// Runs `caustics render`.
pub fn run(c: &RenderCmd) -> Result<()> {
    let mut project = edit_of(c)?;
    // Flags given with a project apply to each of its layers.
    for l in &mut project.layers {
        apply_render_flags(c, &mut l.params)?;
    }
    if c.output.is_none() && c.save_project.is_none() {
        return Err(Error::param(
            "output",
            "none",
            "give -o OUT for the image and/or --save-project P",
        ));
    }
    if let Some(out) = &c.output {
        // Refuse an unknown extension before the long computation.
        let format = io::FileFormat::from_path(out)?;
        if c.exr_layers && format != io::FileFormat::Exr {
            return Err(Error::param(
                "exr-layers",
                out.display(),
                "layers are written only into an OpenEXR file: give -o OUT.exr",
            ));
        }
    }
    if let Some(layer) = &c.caustic_out {
        io::caustic_layer_format(layer)?;
    }
    // Named by its flag here, once, rather than by the engine for each layer.
    if let Some(by) = c.mask_grow {
        if by.unsigned_abs() as usize > caustics::raster::MAX_MASK_GROW {
            return Err(Error::param(
                "mask-grow",
                by,
                format!(
                    "a mask grows or shrinks by at most {} px",
                    caustics::raster::MAX_MASK_GROW
                ),
            ));
        }
    }
    let (image, info, meta) = io::load_image_with_metadata(&project.image)?;
    warn_non_finite(&project.image, &info);
    warn_profile_ignored(&project.image, &info);
    let depth_source = match &project.depth_source {
        Some(p) => {
            let (d, i) = io::load_image(p)?;
            warn_non_finite(p, &i);
            Some(Arc::new(d))
        }
        None => None,
    };
    // The photo's content key is computed once; each layer brings its mask.
    let (w, h) = image.size();
    let base = Inputs::new(Arc::new(image), depth_source, Arc::new(Plane::new(w, h)))?;
    let mut inputs = Vec::new();
    for l in &mut project.layers {
        let mut mask = io::load_mask(&l.mask, Some(base.image.size()))?;
        if let Some(by) = c.mask_grow {
            if let Some((r, v)) = caustics::raster::grow_mask(&mask, by)? {
                mask.write_rect(r, &v);
            }
        }
        if c.auto_quad {
            let e = super::suggest::estimate(&base.image, &mask)?;
            println!("{}", super::suggest::report(&e));
            // The quad as printed (0.1 px), so `--auto-quad` renders what `--quad` with
            // `suggest-quad`'s line renders, bit for bit.
            l.params.projection.quad = Some(parse_quad(&super::suggest::format_quad(&e.quad))?);
        }
        inputs.push(Inputs {
            mask_key: plane_key(&mask),
            mask: Arc::new(mask),
            ..base.clone()
        });
    }
    if let (Some(p), None) = (&c.save_project, &c.output) {
        project.save(p)?;
    }
    if let Some(out) = &c.output {
        let edits: Vec<LayerEdit> = project
            .layers
            .iter()
            .zip(&inputs)
            .enumerate()
            .map(|(i, (l, inputs))| LayerEdit {
                id: i as u64,
                visible: l.visible,
                inputs,
                params: &l.params,
            })
            .collect();
        if let Some(l) = edits
            .iter()
            .find(|l| l.visible && l.params.projection.quad.is_none())
        {
            return Err(Error::param(
                "quad",
                "none",
                format!(
                    "layer {} ({}) has no quad: place the four corners of the quad first",
                    l.id + 1,
                    project.layers[l.id as usize].name
                ),
            ));
        }
        let (ctl, bar) = progress_control();
        let with_caustic = c.caustic_out.is_some() || c.exr_layers;
        let r = LayeredPipeline::new().render(&edits, None, with_caustic, &ctl)?;
        if let Some(b) = bar {
            b.finish_and_clear();
        }
        let several = project.layers.len() > 1;
        for l in &r.layers {
            let name = &project.layers[l.id as usize].name;
            for w in &l.maps.warnings {
                if several {
                    eprintln!("warning: layer {name}: {w}");
                } else {
                    eprintln!("warning: {w}");
                }
            }
        }
        let opts = io::ExportOptions {
            bits: c.bits,
            exr_half: c.exr_half,
            highlights: match c.highlights {
                HighlightArg::Clip => io::Highlights::Clip,
                HighlightArg::Rolloff => io::Highlights::Rolloff,
            },
            colour: c.colour.into(),
            ..io::ExportOptions::default()
        };
        // With glass the caustic is added to the glass image: the layer is what goes over
        // that, and the original it adds back onto.
        let original = r.glass_base.as_ref().unwrap_or(&base.image);
        if c.exr_layers {
            write_exr_layers(out, &base.image, &inputs, &r, c)?;
        } else {
            io::save_image_with_metadata(out, &r.image, &opts, &meta)?;
        }
        if let (Some(path), Some(layer)) = (&c.caustic_out, &r.caustic) {
            io::save_caustic_layer(path, original, &r.image, layer, &opts)?;
        }
        // Only an edit that rendered is worth a project file.
        if let Some(p) = &c.save_project {
            project.save(p)?;
        }
        for l in &r.layers {
            let layer = &project.layers[l.id as usize];
            if several {
                println!("layer: {}", layer.name);
            }
            println!("theta: {}", l.maps.theta);
            println!("mode: {}", layer.params.mode.name());
            if l.glass.is_some() {
                println!("glass: ior {}", layer.params.lens.ior);
            }
            if let Some(light) = &l.maps.light {
                let distance = light.light.distance_label();
                let how = if layer.params.lens.light.is_some() {
                    "set by hand, shadow overlap"
                } else {
                    "fit"
                };
                println!(
                    "light: shadow towards {:.0}° elevation {:.0}°, {distance} ({how} IoU {:.2})",
                    light
                        .light
                        .image_direction_deg(caustics::lens::CAMERA_TILT_DEG.to_radians().sin()),
                    light.light.elevation.to_degrees(),
                    light.light.iou
                );
                println!("body: {}", light.body_label());
            }
        }
    }
    Ok(())
}

/// `render --exr-layers`: the composite, the caustic, and for each visible layer its mask,
/// its depth placed into its frame and each projected map S'ᵢ (0 for a map switched off),
/// all at the image's size. One layer's are `mask`, `depth`, `map1`, `map2`; with several,
/// the `n`th (from 1, in the project's order) has them as `layerN_mask` and so on.
fn write_exr_layers(
    out: &Path,
    photo: &Image,
    inputs: &[Inputs],
    r: &LayeredRender,
    c: &RenderCmd,
) -> Result<()> {
    let (w, h) = photo.size();
    let caustic = r.caustic.as_ref().expect("asked for");
    let prefix = |id: u64, what: &str| {
        if inputs.len() > 1 {
            format!("layer{}_{what}", id + 1)
        } else {
            what.to_string()
        }
    };
    let mut planes: Vec<(String, Plane)> = Vec::new();
    for l in &r.layers {
        let frame = l.maps.geometry.frame;
        planes.push((prefix(l.id, "mask"), (*inputs[l.id as usize].mask).clone()));
        planes.push((
            prefix(l.id, "depth"),
            l.maps.depth.placed(frame.x, frame.y, w, h)?,
        ));
        for (i, p) in l.projected.iter().enumerate() {
            let placed = match p {
                Some(p) => p.plane.placed(p.rect.x, p.rect.y, w, h)?,
                None => Plane::new(0, 0).placed(0, 0, w, h)?,
            };
            planes.push((prefix(l.id, ["map1", "map2"][i]), placed));
        }
    }
    let named: Vec<(&str, &Plane)> = planes.iter().map(|(n, p)| (n.as_str(), p)).collect();
    io::save_exr_layers(
        out,
        &[("", &r.image), ("caustic", caustic)],
        &named,
        c.exr_half,
    )
}

fn absolute(p: &Path) -> PathBuf {
    std::path::absolute(p).unwrap_or_else(|_| p.to_path_buf())
}
