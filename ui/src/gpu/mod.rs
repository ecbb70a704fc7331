//! The GPU composite: eq. 3 evaluated per displayed pixel by a small WGSL shader
//! (`composite.wgsl`), so α, quad, feather and tint changes — and every pan or zoom — are
//! drawn at display rate at full resolution without touching the worker.
//!
//! The image is uploaded once as a linear `Rgba32Float` texture, each layer's mask
//! (`R32Float`) in the rectangles that strokes change, each layer's symmetry maps
//! (`R32Float`, at whatever factor the worker computed them) when a new result arrives;
//! everything else is a uniform. Up to [`GPU_LAYERS`] caustic layers are composited in one
//! pass (`Lc = L + Σ layers Σ maps α S′`, each layer's light coloured by the photo's pixel,
//! as the engine's `LightSum` has it); slot 0 is always the selected layer, whose mask the
//! overlay and the mask view show. The same
//! pipeline renders into an offscreen `Rgba32Float` target for [`GpuCompositor::render_linear`],
//! which the tests compare with the engine's CPU composite.

mod patch;
mod uniforms;

pub use patch::Patch;
pub use uniforms::{inverse_rows, GpuLayer, Placement, UniformInputs, Uniforms, GPU_LAYERS};

use caustics::raster::{Image, Plane, Rect};
use eframe::egui_wgpu::{self, wgpu};
use std::collections::HashMap;

/// What the canvas shows through the shader.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ShaderMode {
    Composite = 0,
    Original = 1,
    Mask = 2,
    Projected = 3,
}

/// The display transform (the data stay linear).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Display {
    /// Exposure in stops.
    pub exposure: f32,
    /// Roll off highlights smoothly instead of clipping (HDR images).
    pub rolloff: bool,
}

impl Default for Display {
    fn default() -> Self {
        Display {
            exposure: 0.0,
            rolloff: false,
        }
    }
}

struct Tex {
    texture: wgpu::Texture,
    view: wgpu::TextureView,
    w: usize,
    h: usize,
}

/// Rows `y0..y1` of `image` reduced by `k`: each pixel the mean of its k × k block (the
/// blocks of the last row and column are partial).
fn reduce_rgba(image: &Image, k: usize, y0: usize, y1: usize) -> Vec<[f32; 4]> {
    let w = image.width.div_ceil(k);
    let mut out = Vec::with_capacity(w * (y1 - y0));
    for ty in y0..y1 {
        for tx in 0..w {
            let (xa, ya) = (tx * k, ty * k);
            let (xb, yb) = ((xa + k).min(image.width), (ya + k).min(image.height));
            let mut s = [0.0f64; 4];
            for y in ya..yb {
                for p in &image.pixels[y * image.width + xa..y * image.width + xb] {
                    for c in 0..4 {
                        s[c] += p[c] as f64;
                    }
                }
            }
            let n = ((xb - xa) * (yb - ya)) as f64;
            out.push(s.map(|v| (v / n) as f32));
        }
    }
    out
}

fn create_tex(
    device: &wgpu::Device,
    w: usize,
    h: usize,
    format: wgpu::TextureFormat,
    label: &str,
) -> Tex {
    let texture = device.create_texture(&wgpu::TextureDescriptor {
        label: Some(label),
        size: wgpu::Extent3d {
            width: w.max(1) as u32,
            height: h.max(1) as u32,
            depth_or_array_layers: 1,
        },
        mip_level_count: 1,
        sample_count: 1,
        dimension: wgpu::TextureDimension::D2,
        format,
        usage: wgpu::TextureUsages::TEXTURE_BINDING | wgpu::TextureUsages::COPY_DST,
        view_formats: &[],
    });
    let view = texture.create_view(&Default::default());
    Tex {
        texture,
        view,
        w,
        h,
    }
}

/// Writes `bytes` (`bpp` bytes a texel) into the rectangle `(x, y, w, h)` of `t`.
fn write_tex(
    queue: &wgpu::Queue,
    t: &Tex,
    (x, y, w, h): (usize, usize, usize, usize),
    bytes: &[u8],
    bpp: usize,
) {
    if w == 0 || h == 0 {
        return;
    }
    queue.write_texture(
        wgpu::TexelCopyTextureInfo {
            texture: &t.texture,
            mip_level: 0,
            origin: wgpu::Origin3d {
                x: x as u32,
                y: y as u32,
                z: 0,
            },
            aspect: wgpu::TextureAspect::All,
        },
        bytes,
        wgpu::TexelCopyBufferLayout {
            offset: 0,
            bytes_per_row: Some((w * bpp) as u32),
            rows_per_image: Some(h as u32),
        },
        wgpu::Extent3d {
            width: w as u32,
            height: h as u32,
            depth_or_array_layers: 1,
        },
    );
}

/// Uploads `plane` as an R32Float texture.
fn plane_tex(device: &wgpu::Device, queue: &wgpu::Queue, p: &Plane, label: &str) -> Tex {
    let t = create_tex(
        device,
        p.width,
        p.height,
        wgpu::TextureFormat::R32Float,
        label,
    );
    write_tex(
        queue,
        &t,
        (0, 0, p.width, p.height),
        bytemuck::cast_slice(&p.data),
        4,
    );
    t
}

/// The GPU side of the preview; lives in egui-wgpu's callback resources.
pub struct GpuCompositor {
    layout: wgpu::BindGroupLayout,
    pipeline_layout: wgpu::PipelineLayout,
    shader: wgpu::ShaderModule,
    pipelines: HashMap<wgpu::TextureFormat, wgpu::RenderPipeline>,
    uniform: wgpu::Buffer,
    image: Tex,
    /// Each slot's mask and two maps (slot 0: the selected layer).
    masks: [Tex; GPU_LAYERS],
    maps: [[Tex; 2]; GPU_LAYERS],
    map_present: [[bool; 2]; GPU_LAYERS],
    bind_group: wgpu::BindGroup,
    /// Keys of what is uploaded: the image's key, and each slot's (layer id, mask
    /// generation); 0 for nothing yet.
    pub image_key: u64,
    pub mask_keys: [(u64, u64); GPU_LAYERS],
    /// Largest texture side the device takes.
    pub max_side: usize,
    /// The image's own size, and the box-filter reduction of its GPU copy (1 when it fits).
    full_size: (usize, usize),
    reduction: usize,
    /// The key of the patches pasted into the image texture (the glass; 0: none), and the
    /// texel rectangles they changed (what is written back when they go).
    pub patch_key: u64,
    patched: Vec<(usize, usize, usize, usize)>,
}

impl GpuCompositor {
    pub fn new(device: &wgpu::Device, queue: &wgpu::Queue) -> Self {
        let shader = device.create_shader_module(wgpu::ShaderModuleDescriptor {
            label: Some("caustics composite"),
            source: wgpu::ShaderSource::Wgsl(include_str!("composite.wgsl").into()),
        });
        let tex_entry = |binding| wgpu::BindGroupLayoutEntry {
            binding,
            visibility: wgpu::ShaderStages::FRAGMENT,
            ty: wgpu::BindingType::Texture {
                sample_type: wgpu::TextureSampleType::Float { filterable: false },
                view_dimension: wgpu::TextureViewDimension::D2,
                multisampled: false,
            },
            count: None,
        };
        let layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("caustics composite"),
            entries: &[
                wgpu::BindGroupLayoutEntry {
                    binding: 0,
                    visibility: wgpu::ShaderStages::FRAGMENT,
                    ty: wgpu::BindingType::Buffer {
                        ty: wgpu::BufferBindingType::Uniform,
                        has_dynamic_offset: false,
                        min_binding_size: None,
                    },
                    count: None,
                },
                tex_entry(1),
                tex_entry(2),
                tex_entry(3),
                tex_entry(4),
                tex_entry(5),
                tex_entry(6),
                tex_entry(7),
                tex_entry(8),
                tex_entry(9),
                tex_entry(10),
                tex_entry(11),
                tex_entry(12),
                tex_entry(13),
            ],
        });
        let pipeline_layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("caustics composite"),
            bind_group_layouts: &[Some(&layout)],
            immediate_size: 0,
        });
        let uniform = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("caustics uniforms"),
            size: std::mem::size_of::<Uniforms>() as u64,
            usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        let image = create_tex(device, 1, 1, wgpu::TextureFormat::Rgba32Float, "image");
        let masks = std::array::from_fn(|_| {
            create_tex(device, 1, 1, wgpu::TextureFormat::R32Float, "mask")
        });
        let zero = Plane::new(1, 1);
        let maps = std::array::from_fn(|_| {
            [
                plane_tex(device, queue, &zero, "map1"),
                plane_tex(device, queue, &zero, "map2"),
            ]
        });
        let bind_group = Self::bind(device, &layout, &uniform, &image, &masks, &maps);
        GpuCompositor {
            layout,
            pipeline_layout,
            shader,
            pipelines: HashMap::new(),
            uniform,
            image,
            masks,
            maps,
            map_present: [[false; 2]; GPU_LAYERS],
            bind_group,
            image_key: 0,
            mask_keys: [(0, 0); GPU_LAYERS],
            max_side: device.limits().max_texture_dimension_2d as usize,
            full_size: (1, 1),
            reduction: 1,
            patch_key: 0,
            patched: Vec::new(),
        }
    }

    fn bind(
        device: &wgpu::Device,
        layout: &wgpu::BindGroupLayout,
        uniform: &wgpu::Buffer,
        image: &Tex,
        masks: &[Tex; GPU_LAYERS],
        maps: &[[Tex; 2]; GPU_LAYERS],
    ) -> wgpu::BindGroup {
        // Bindings: 0 uniforms, 1 image, 2.. the slots' masks, then each slot's two maps.
        let mut views: Vec<&wgpu::TextureView> = vec![&image.view];
        views.extend(masks.iter().map(|m| &m.view));
        views.extend(maps.iter().flat_map(|m| [&m[0].view, &m[1].view]));
        let mut entries = vec![wgpu::BindGroupEntry {
            binding: 0,
            resource: uniform.as_entire_binding(),
        }];
        entries.extend(views.iter().enumerate().map(|(i, v)| wgpu::BindGroupEntry {
            binding: i as u32 + 1,
            resource: wgpu::BindingResource::TextureView(v),
        }));
        device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("caustics composite"),
            layout,
            entries: &entries,
        })
    }

    fn rebind(&mut self, device: &wgpu::Device) {
        self.bind_group = Self::bind(
            device,
            &self.layout,
            &self.uniform,
            &self.image,
            &self.masks,
            &self.maps,
        );
    }

    fn pipeline(
        &mut self,
        device: &wgpu::Device,
        format: wgpu::TextureFormat,
    ) -> &wgpu::RenderPipeline {
        let (layout, shader) = (&self.pipeline_layout, &self.shader);
        self.pipelines.entry(format).or_insert_with(|| {
            device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
                label: Some("caustics composite"),
                layout: Some(layout),
                vertex: wgpu::VertexState {
                    module: shader,
                    entry_point: Some("vs_main"),
                    compilation_options: Default::default(),
                    buffers: &[],
                },
                primitive: wgpu::PrimitiveState::default(),
                depth_stencil: None,
                multisample: wgpu::MultisampleState::default(),
                fragment: Some(wgpu::FragmentState {
                    module: shader,
                    entry_point: Some("fs_main"),
                    compilation_options: Default::default(),
                    targets: &[Some(wgpu::ColorTargetState {
                        format,
                        blend: None,
                        write_mask: wgpu::ColorWrites::ALL,
                    })],
                }),
                multiview_mask: None,
                cache: None,
            })
        })
    }

    /// Makes sure a pipeline exists for `format` (call before painting into it).
    pub fn prepare_format(&mut self, device: &wgpu::Device, format: wgpu::TextureFormat) {
        self.pipeline(device, format);
    }

    /// Uploads a new image (and a zero mask of its size). An image past the device's
    /// texture limit is uploaded reduced by the smallest whole factor that fits (box
    /// filter), and so is its mask: the live preview stays on, coarser, while the maps and
    /// the quad keep full-resolution coordinates (export is always full resolution). Returns
    /// the reduction factor.
    pub fn set_image(
        &mut self,
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        image: &Image,
        key: u64,
    ) -> usize {
        let k = image
            .width
            .max(image.height)
            .div_ceil(self.max_side.max(1))
            .max(1);
        let (w, h) = (image.width.div_ceil(k), image.height.div_ceil(k));
        self.full_size = (image.width, image.height);
        self.reduction = k;
        self.image = create_tex(device, w, h, wgpu::TextureFormat::Rgba32Float, "image");
        // Upload in bands so no single staging copy is huge.
        let band = ((16 << 20) / (w * 16).max(1)).max(1);
        for y0 in (0..h).step_by(band) {
            let y1 = (y0 + band).min(h);
            if k == 1 {
                let px = &image.pixels[y0 * w..y1 * w];
                write_tex(
                    queue,
                    &self.image,
                    (0, y0, w, y1 - y0),
                    bytemuck::cast_slice(px),
                    16,
                );
            } else {
                let px = reduce_rgba(image, k, y0, y1);
                write_tex(
                    queue,
                    &self.image,
                    (0, y0, w, y1 - y0),
                    bytemuck::cast_slice(&px),
                    16,
                );
            }
        }
        for m in &mut self.masks {
            *m = create_tex(device, w, h, wgpu::TextureFormat::R32Float, "mask");
        }
        self.mask_keys = [(0, 0); GPU_LAYERS];
        self.image_key = key;
        self.patch_key = 0;
        self.patched.clear();
        self.rebind(device);
        k
    }

    /// Uploads the part `rect` of slot `slot`'s mask (all of it for `None`), the mask of
    /// layer `id` at generation `gen`.
    pub fn update_mask(
        &mut self,
        queue: &wgpu::Queue,
        slot: usize,
        mask: &Plane,
        rect: Option<Rect>,
        (id, gen): (u64, u64),
    ) {
        if (mask.width, mask.height) != self.full_size {
            return;
        }
        let r = rect
            .and_then(|r| r.clip(mask.width, mask.height))
            .unwrap_or(Rect::new(0, 0, mask.width, mask.height));
        let k = self.reduction;
        if k > 1 {
            // The texels the rectangle touches, each the mean of its k × k block.
            let (x0, y0) = (r.x as usize / k, r.y as usize / k);
            let x1 = (r.x as usize + r.width).div_ceil(k).min(self.masks[slot].w);
            let y1 = (r.y as usize + r.height)
                .div_ceil(k)
                .min(self.masks[slot].h);
            let mut buf = Vec::with_capacity((x1 - x0) * (y1 - y0));
            for ty in y0..y1 {
                for tx in x0..x1 {
                    buf.push(mask.block_mean(k, tx, ty));
                }
            }
            write_tex(
                queue,
                &self.masks[slot],
                (x0, y0, x1 - x0, y1 - y0),
                bytemuck::cast_slice(&buf),
                4,
            );
            self.mask_keys[slot] = (id, gen);
            return;
        }
        if r.width == mask.width {
            let rows =
                &mask.data[r.y as usize * mask.width..(r.y as usize + r.height) * mask.width];
            write_tex(
                queue,
                &self.masks[slot],
                (0, r.y as usize, r.width, r.height),
                bytemuck::cast_slice(rows),
                4,
            );
        } else {
            let mut buf = Vec::with_capacity(r.area());
            for y in r.y as usize..r.y as usize + r.height {
                let o = y * mask.width + r.x as usize;
                buf.extend_from_slice(&mask.data[o..o + r.width]);
            }
            write_tex(
                queue,
                &self.masks[slot],
                (r.x as usize, r.y as usize, r.width, r.height),
                bytemuck::cast_slice(&buf),
                4,
            );
        }
        self.mask_keys[slot] = (id, gen);
    }

    /// Pastes `patches` (in order) into the texture's copy of `image`, the image uploaded,
    /// under the key `key` (0: no patches): the rectangles the previous patches changed are
    /// written again and those of the new ones, nothing else. Unchanged key: nothing.
    pub fn set_patches(&mut self, queue: &wgpu::Queue, image: &Image, patches: &[Patch], key: u64) {
        if key == self.patch_key || (image.width, image.height) != self.full_size {
            return;
        }
        let k = self.reduction;
        let full = |r: &(usize, usize, usize, usize)| {
            Rect::new((r.0 * k) as i64, (r.1 * k) as i64, r.2 * k, r.3 * k)
        };
        let mut rects: Vec<Rect> = self.patched.iter().map(full).collect();
        let mut patched = Vec::new();
        for p in patches {
            if let Some(r) = p.rect(image.width, image.height) {
                rects.push(r);
            }
        }
        let n_old = self.patched.len();
        for (i, r) in rects.into_iter().enumerate() {
            // Out of memory: this rectangle keeps what it shows (the preview only; the
            // export pastes the glass itself).
            let Some((t, px)) = patch::texels(image, patches, r, k) else {
                continue;
            };
            if t.2 == 0 || t.3 == 0 {
                continue;
            }
            write_tex(queue, &self.image, t, bytemuck::cast_slice(&px), 16);
            if i >= n_old {
                patched.push(t);
            }
        }
        self.patched = patched;
        self.patch_key = key;
    }

    /// Uploads map `i` of slot `slot` (`None` removes it).
    pub fn set_map(
        &mut self,
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        slot: usize,
        i: usize,
        map: Option<&Plane>,
    ) {
        let zero = Plane::new(1, 1);
        let p = map.unwrap_or(&zero);
        self.maps[slot][i] = plane_tex(device, queue, p, ["map1", "map2"][i]);
        self.map_present[slot][i] = map.is_some();
        self.rebind(device);
    }

    /// Which maps of slot `slot` are uploaded.
    pub fn maps_present(&self, slot: usize) -> [bool; 2] {
        self.map_present[slot]
    }

    /// The sizes of slot `slot`'s map textures.
    pub fn map_sizes(&self, slot: usize) -> [(usize, usize); 2] {
        let m = &self.maps[slot];
        [(m[0].w, m[0].h), (m[1].w, m[1].h)]
    }

    /// The image's size (its GPU copy may be reduced, see [`GpuCompositor::texture_size`]).
    pub fn image_size(&self) -> (usize, usize) {
        self.full_size
    }

    /// The size of the image and mask textures.
    pub fn texture_size(&self) -> (usize, usize) {
        (self.image.w, self.image.h)
    }

    /// The factor the GPU copy of the image is reduced by (1: full resolution).
    pub fn reduction(&self) -> usize {
        self.reduction
    }

    pub fn write_uniforms(&self, queue: &wgpu::Queue, u: &Uniforms) {
        queue.write_buffer(&self.uniform, 0, bytemuck::bytes_of(u));
    }

    /// Draws into a render pass whose pipeline for `format` was prepared.
    pub fn draw(&self, pass: &mut wgpu::RenderPass<'_>, format: wgpu::TextureFormat) {
        let Some(p) = self.pipelines.get(&format) else {
            return;
        };
        pass.set_pipeline(p);
        pass.set_bind_group(0, &self.bind_group, &[]);
        pass.draw(0..3, 0..1);
    }

    /// Renders the linear composite at image resolution offscreen and reads it back
    /// (the same shader arithmetic as the display path, with no display transform).
    pub fn render_linear(
        &mut self,
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        inp: &UniformInputs,
    ) -> Vec<[f32; 4]> {
        let (w, h) = self.full_size;
        let format = wgpu::TextureFormat::Rgba32Float;
        self.pipeline(device, format);
        let mut u = Uniforms::new(
            inp,
            (w, h),
            self.texture_size(),
            Placement {
                origin_px: [0.0, 0.0],
                scale: 1.0,
            },
            1,
        );
        u.sizes[3] = 1.0;
        self.write_uniforms(queue, &u);
        let target = device.create_texture(&wgpu::TextureDescriptor {
            label: Some("linear composite"),
            size: wgpu::Extent3d {
                width: w as u32,
                height: h as u32,
                depth_or_array_layers: 1,
            },
            mip_level_count: 1,
            sample_count: 1,
            dimension: wgpu::TextureDimension::D2,
            format,
            usage: wgpu::TextureUsages::RENDER_ATTACHMENT | wgpu::TextureUsages::COPY_SRC,
            view_formats: &[],
        });
        let view = target.create_view(&Default::default());
        let mut enc = device.create_command_encoder(&Default::default());
        {
            let mut pass = enc.begin_render_pass(&wgpu::RenderPassDescriptor {
                label: Some("linear composite"),
                color_attachments: &[Some(wgpu::RenderPassColorAttachment {
                    view: &view,
                    resolve_target: None,
                    ops: wgpu::Operations {
                        load: wgpu::LoadOp::Clear(wgpu::Color::TRANSPARENT),
                        store: wgpu::StoreOp::Store,
                    },
                    depth_slice: None,
                })],
                ..Default::default()
            });
            self.draw(&mut pass, format);
        }
        let row = w * 16;
        let padded = row.div_ceil(wgpu::COPY_BYTES_PER_ROW_ALIGNMENT as usize)
            * wgpu::COPY_BYTES_PER_ROW_ALIGNMENT as usize;
        let buf = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("readback"),
            size: (padded * h) as u64,
            usage: wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        enc.copy_texture_to_buffer(
            target.as_image_copy(),
            wgpu::TexelCopyBufferInfo {
                buffer: &buf,
                layout: wgpu::TexelCopyBufferLayout {
                    offset: 0,
                    bytes_per_row: Some(padded as u32),
                    rows_per_image: None,
                },
            },
            wgpu::Extent3d {
                width: w as u32,
                height: h as u32,
                depth_or_array_layers: 1,
            },
        );
        let idx = queue.submit(Some(enc.finish()));
        let (tx, rx) = std::sync::mpsc::channel();
        buf.slice(..)
            .map_async(wgpu::MapMode::Read, move |r| drop(tx.send(r)));
        device
            .poll(wgpu::PollType::Wait {
                submission_index: Some(idx),
                timeout: Some(std::time::Duration::from_secs(60)),
            })
            .expect("poll");
        rx.recv().expect("map").expect("map");
        let data = buf.slice(..).get_mapped_range().expect("mapped");
        let mut out = Vec::with_capacity(w * h);
        for y in 0..h {
            let r: &[f32] = bytemuck::cast_slice(&data[y * padded..y * padded + row]);
            out.extend(r.chunks_exact(4).map(|c| [c[0], c[1], c[2], c[3]]));
        }
        out
    }
}

/// The canvas's paint callback: writes this frame's uniforms, then draws.
pub struct CanvasCallback {
    pub uniforms: Uniforms,
    pub format: wgpu::TextureFormat,
}

impl egui_wgpu::CallbackTrait for CanvasCallback {
    fn prepare(
        &self,
        _device: &wgpu::Device,
        queue: &wgpu::Queue,
        _screen: &egui_wgpu::ScreenDescriptor,
        _encoder: &mut wgpu::CommandEncoder,
        resources: &mut egui_wgpu::CallbackResources,
    ) -> Vec<wgpu::CommandBuffer> {
        if let Some(g) = resources.get::<GpuCompositor>() {
            g.write_uniforms(queue, &self.uniforms);
        }
        Vec::new()
    }

    fn paint(
        &self,
        _info: egui::PaintCallbackInfo,
        pass: &mut wgpu::RenderPass<'static>,
        resources: &egui_wgpu::CallbackResources,
    ) {
        if let Some(g) = resources.get::<GpuCompositor>() {
            g.draw(pass, self.format);
        }
    }
}
