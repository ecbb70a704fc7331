//! The shader's uniforms: the display, and per caustic layer its quad's inverse
//! homography, weights, feather and tint (layout as `composite.wgsl`'s `U` and `L`).

use super::Display;
use super::ShaderMode;
use caustics::edit::EditParams;
use caustics::projection::{Homography, Quad};

/// How many caustic layers the preview composites in one pass: each has a mask and two
/// maps, so with the image 13 textures, within the 16 every device binds to a stage.
/// Further visible layers are in the export, not in the live preview (the editor says so).
pub const GPU_LAYERS: usize = 4;

/// One layer's uniforms (`composite.wgsl`'s `L`).
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, bytemuck::Pod, bytemuck::Zeroable)]
pub struct LayerUniforms {
    m0: [f32; 4],
    m1: [f32; 4],
    m2: [f32; 4],
    centre: [f32; 4],
    alpha: [f32; 4],
    tint: [f32; 4],
    map_sizes: [f32; 4],
    flags: [f32; 4],
}

#[repr(C)]
#[derive(Clone, Copy, Debug, Default, bytemuck::Pod, bytemuck::Zeroable)]
pub struct Uniforms {
    view: [f32; 4],
    display: [f32; 4],
    overlay: [f32; 4],
    pub(super) sizes: [f32; 4],
    bg: [f32; 4],
    texels: [f32; 4],
    layers: [LayerUniforms; GPU_LAYERS],
}

/// Where the image lies on the framebuffer.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Placement {
    /// Framebuffer pixel position of image pixel (0, 0)'s corner.
    pub origin_px: [f32; 2],
    /// Framebuffer pixels per image pixel.
    pub scale: f32,
}

/// One layer as the shader takes it: its parameters, whether it adds light, and which of
/// its maps are on the GPU (α of an absent map is treated as 0).
#[derive(Clone, Copy)]
pub struct GpuLayer<'a> {
    pub params: &'a EditParams,
    pub visible: bool,
    pub maps_present: [bool; 2],
    pub map_sizes: [(usize, usize); 2],
}

/// Everything the shader needs besides the textures.
pub struct UniformInputs<'a> {
    /// The layers in the GPU's slots, the selected one first; at most [`GPU_LAYERS`].
    pub layers: Vec<GpuLayer<'a>>,
    pub mode: ShaderMode,
    pub display: Display,
    /// Mask overlay colour (sRGB) and opacity; `None` hides it.
    pub overlay: Option<([f32; 3], f32)>,
    pub background: [f32; 3],
    /// The target applies sRGB encoding itself.
    pub target_is_srgb: bool,
}

/// The inverse homography of `quad`, relative to its centroid (better conditioned in f32),
/// normalised; `None` for a degenerate quad.
pub fn inverse_rows(quad: &Quad) -> Option<([[f32; 4]; 3], [f32; 2])> {
    let h = Homography::unit_square_to(quad).ok()?;
    let inv = h.inverse().0;
    let cx = quad.iter().map(|c| c[0]).sum::<f64>() / 4.0;
    let cy = quad.iter().map(|c| c[1]).sum::<f64>() / 4.0;
    let mut m = inv;
    for r in 0..3 {
        m[r * 3 + 2] = inv[r * 3] * cx + inv[r * 3 + 1] * cy + inv[r * 3 + 2];
    }
    let scale = m.iter().fold(0.0f64, |a, v| a.max(v.abs()));
    if !(scale.is_finite() && scale > 0.0) {
        return None;
    }
    let row = |r: usize| {
        [
            (m[r * 3] / scale) as f32,
            (m[r * 3 + 1] / scale) as f32,
            (m[r * 3 + 2] / scale) as f32,
            0.0,
        ]
    };
    Some(([row(0), row(1), row(2)], [cx as f32, cy as f32]))
}

impl LayerUniforms {
    fn new(l: &GpuLayer) -> Self {
        let p = l.params;
        let quad = p.projection.quad.as_ref().and_then(inverse_rows);
        let (rows, centre) = quad.unwrap_or(([[0.0; 4]; 3], [0.0, 0.0]));
        let weights = p.composite_alphas();
        let alpha = |i: usize| {
            if l.maps_present[i] && p.maps[i].enabled {
                weights[i] as f32
            } else {
                0.0
            }
        };
        let t = p.composite.tint;
        LayerUniforms {
            m0: rows[0],
            m1: rows[1],
            m2: rows[2],
            centre: [centre[0], centre[1], 0.0, 0.0],
            alpha: [
                alpha(0),
                alpha(1),
                p.projection.feather as f32,
                p.projection.on_object as u8 as f32,
            ],
            tint: [t[0], t[1], t[2], p.composite.black_level],
            map_sizes: [
                l.map_sizes[0].0 as f32,
                l.map_sizes[0].1 as f32,
                l.map_sizes[1].0 as f32,
                l.map_sizes[1].1 as f32,
            ],
            flags: [
                (quad.is_some() && l.visible) as u8 as f32,
                (t == [1.0, 1.0, 1.0]) as u8 as f32,
                0.0,
                0.0,
            ],
        }
    }
}

impl Uniforms {
    /// `texture_size`: the size of the image and mask textures, smaller than `image_size`
    /// when the image exceeds the GPU's texture limit (see
    /// [`GpuCompositor::set_image`](super::GpuCompositor::set_image)).
    pub fn new(
        inp: &UniformInputs,
        image_size: (usize, usize),
        texture_size: (usize, usize),
        at: Placement,
        supersample: u32,
    ) -> Self {
        let (ov, op) = inp.overlay.unwrap_or(([0.0; 3], 0.0));
        let mut layers = [LayerUniforms::default(); GPU_LAYERS];
        for (u, l) in layers.iter_mut().zip(&inp.layers) {
            *u = LayerUniforms::new(l);
        }
        Uniforms {
            view: [
                at.origin_px[0],
                at.origin_px[1],
                at.scale,
                supersample as f32,
            ],
            display: [
                inp.display.exposure.exp2(),
                inp.display.rolloff as u8 as f32,
                (!inp.target_is_srgb) as u8 as f32,
                inp.mode as u8 as f32,
            ],
            overlay: [ov[0], ov[1], ov[2], op],
            sizes: [
                image_size.0 as f32,
                image_size.1 as f32,
                inp.layers.len().min(GPU_LAYERS) as f32,
                0.0,
            ],
            bg: [inp.background[0], inp.background[1], inp.background[2], 0.0],
            texels: [
                texture_size.0 as f32 / image_size.0.max(1) as f32,
                texture_size.1 as f32 / image_size.1.max(1) as f32,
                0.0,
                0.0,
            ],
            layers,
        }
    }
}
