//! Several caustic layers over one photo (`Lc = L + Σ layers Σ maps α S′`): one [`Pipeline`]
//! per layer, each with its own caches, so editing one layer recomputes that layer only,
//! and the layers' light summed through one [`LightSum`]. A layer whose object is made glass
//! ([`crate::glass`]) puts its glass into the photo first, in the layers' order, and every
//! layer's light is added to that.

use super::{weighted_layers, GlassOutput, MapsOutput, Pipeline};
use crate::composite::{CausticTerms, LightSum};
use crate::control::Control;
use crate::edit::EditParams;
use crate::projection::PlacedPlane;
use crate::raster::Image;
use crate::{Error, Result};
use std::sync::Arc;

use super::Inputs;

/// One caustic layer as the pipeline takes it.
#[derive(Clone, Copy)]
pub struct LayerEdit<'a> {
    /// Names the layer's pipeline (and caches) across runs; unique within an edit.
    pub id: u64,
    /// A hidden layer is neither computed nor composited.
    pub visible: bool,
    /// The photo (shared by every layer), the depth source and this layer's mask.
    pub inputs: &'a Inputs,
    pub params: &'a EditParams,
}

/// What one visible layer computed.
pub struct LayerRender {
    pub id: u64,
    pub maps: MapsOutput,
    pub projected: [Option<Arc<PlacedPlane>>; 2],
    /// The layer's object made glass, when its edit asks for it.
    pub glass: Option<GlassOutput>,
}

/// Every visible layer at full resolution and their composite.
pub struct LayeredRender {
    /// The visible layers, in compositing order.
    pub layers: Vec<LayerRender>,
    pub image: Image,
    /// The light the layers added, alone (see [`LightSum::into_caustic`]), when asked for.
    pub caustic: Option<Image>,
    /// The photo with the glass layers' objects made glass, when a layer has glass: the
    /// image the light was added to (the photo itself otherwise).
    pub glass_base: Option<Image>,
}

/// One [`Pipeline`] per layer, by the layer's id.
#[derive(Default)]
pub struct LayeredPipeline {
    pipes: Vec<(u64, Pipeline)>,
}

impl LayeredPipeline {
    pub fn new() -> Self {
        Self::default()
    }

    /// The pipeline of layer `id`, made on first use.
    pub fn pipe(&mut self, id: u64) -> &mut Pipeline {
        let i = match self.pipes.iter().position(|(k, _)| *k == id) {
            Some(i) => i,
            None => {
                self.pipes.push((id, Pipeline::new()));
                self.pipes.len() - 1
            }
        };
        &mut self.pipes[i].1
    }

    /// Drops the pipelines (and caches) of the layers `keep` refuses (deleted layers).
    pub fn retain(&mut self, keep: impl Fn(u64) -> bool) {
        self.pipes.retain(|(id, _)| keep(*id));
    }

    /// Drops every layer's caches (and the shared FFT plans and filter banks).
    pub fn clear(&mut self) {
        for (_, p) in &mut self.pipes {
            p.clear();
        }
        self.pipes.clear();
    }

    /// Every visible layer at full resolution (the exact export path), composited in the
    /// order given; `first` is computed before the others (the layer being edited), and
    /// `with_caustic` also keeps the added light alone. One layer renders bit for bit as
    /// [`Pipeline::render`] does.
    pub fn render(
        &mut self,
        layers: &[LayerEdit],
        first: Option<u64>,
        with_caustic: bool,
        ctl: &Control,
    ) -> Result<LayeredRender> {
        let photo = layers
            .first()
            .map(|l| l.inputs.image.clone())
            .ok_or_else(|| Error::param("layers", 0, "an edit has at least one layer"))?;
        if let Some(l) = layers
            .iter()
            .find(|l| l.inputs.image.size() != photo.size())
        {
            return Err(Error::param(
                "layers",
                l.id,
                "every layer must be over the same photo",
            ));
        }
        let ids: Vec<u64> = layers.iter().map(|l| l.id).collect();
        if (1..ids.len()).any(|i| ids[..i].contains(&ids[i])) {
            return Err(Error::param("layers", "ids", "two layers share an id"));
        }
        // The edited layer first: its errors (a bow-tie quad) come before the long work.
        let mut order: Vec<usize> = (0..layers.len()).filter(|&i| layers[i].visible).collect();
        if let Some(f) = first {
            order.sort_by_key(|&i| layers[i].id != f);
        }
        let mut rendered: Vec<Option<LayerRender>> = layers.iter().map(|_| None).collect();
        for i in order {
            let l = &layers[i];
            let pipe = self.pipe(l.id);
            let mut maps = pipe.maps(l.inputs, l.params, 1, ctl)?;
            let mut stats = std::mem::take(&mut maps.stats);
            let projected = pipe.project(l.inputs, l.params, &maps, &mut stats)?;
            ctl.check()?;
            let glass = pipe.glass(l.inputs, l.params, &maps, &mut stats, ctl)?;
            maps.stats = stats;
            ctl.check()?;
            rendered[i] = Some(LayerRender {
                id: l.id,
                maps,
                projected,
                glass,
            });
        }
        // The glass objects go into the photo in the layers' order (a later layer's glass
        // over an earlier one's where their masks overlap).
        let mut glass_base: Option<Image> = None;
        for (l, r) in layers.iter().zip(&rendered) {
            if let Some(g) = r.as_ref().and_then(|r| r.glass.as_ref()) {
                let under = glass_base.as_ref().unwrap_or(&*photo);
                glass_base = Some(crate::glass::paste_glass(
                    under,
                    &l.inputs.mask,
                    g.frame,
                    &g.glass,
                )?);
            }
        }
        let base = glass_base.as_ref().unwrap_or(&*photo);
        let (w, h) = photo.size();
        let mut sum = LightSum::new(w, h)?;
        for (l, r) in layers.iter().zip(&rendered) {
            if let Some(r) = r {
                sum.add(
                    base,
                    &CausticTerms {
                        layers: weighted_layers(&r.projected, l.params),
                        params: l.params.composite,
                    },
                );
            }
        }
        let image = sum.composite(base)?;
        Ok(LayeredRender {
            layers: rendered.into_iter().flatten().collect(),
            image,
            caustic: with_caustic.then(|| sum.into_caustic()),
            glass_base,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::raster::Plane;

    fn disc_mask(w: usize, h: usize, cx: f32, cy: f32, r: f32) -> Arc<Plane> {
        Arc::new(Plane::from_fn(w, h, |x, y| {
            let (dx, dy) = (x as f32 - cx, y as f32 - cy);
            ((dx * dx + dy * dy).sqrt() < r) as u8 as f32
        }))
    }

    fn two_layers() -> (Inputs, Inputs, EditParams, EditParams) {
        let (w, h) = (200, 120);
        let image = Arc::new(Image::from_fn(w, h, |x, y| {
            let v = 0.3
                + 0.4
                    * (((x as f32 - 50.0).powi(2) + (y as f32 - 50.0).powi(2)) < 600.0) as u8
                        as f32
                + 0.2
                    * (((x as f32 - 140.0).powi(2) + (y as f32 - 45.0).powi(2)) < 400.0) as u8
                        as f32;
            [v, v * 0.9, v * 0.8, 1.0]
        }));
        let a = Inputs::new(image.clone(), None, disc_mask(w, h, 50.0, 50.0, 24.0)).unwrap();
        let b = Inputs::new(image, None, disc_mask(w, h, 140.0, 45.0, 20.0)).unwrap();
        let mut pa = EditParams {
            mode: crate::lens::Mode::Paper,
            theta: Some(30.0),
            ..EditParams::default()
        };
        pa.projection.quad = Some([[70.0, 70.0], [130.0, 72.0], [135.0, 115.0], [65.0, 112.0]]);
        let mut pb = pa.clone();
        pb.projection.quad = Some([[120.0, 60.0], [190.0, 62.0], [195.0, 110.0], [115.0, 105.0]]);
        pb.maps[1].enabled = true;
        pb.composite.tint = [1.0, 0.7, 0.4];
        (a, b, pa, pb)
    }

    #[test]
    fn a_change_of_d_on_one_layer_runs_no_fft_of_the_other() {
        let (a, b, pa, mut pb) = two_layers();
        let mut pipe = LayeredPipeline::new();
        let ctl = Control::default();
        fn edit<'a>(
            a: &'a Inputs,
            pa: &'a EditParams,
            b: &'a Inputs,
            pb: &'a EditParams,
        ) -> [LayerEdit<'a>; 2] {
            [
                LayerEdit {
                    id: 1,
                    visible: true,
                    inputs: a,
                    params: pa,
                },
                LayerEdit {
                    id: 2,
                    visible: true,
                    inputs: b,
                    params: pb,
                },
            ]
        }
        let first = pipe
            .render(&edit(&a, &pa, &b, &pb), None, false, &ctl)
            .unwrap();
        assert!(first.layers.iter().all(|l| l.maps.stats.fft_count > 0));
        pb.maps[1].d = 12;
        let r = pipe
            .render(&edit(&a, &pa, &b, &pb), Some(2), false, &ctl)
            .unwrap();
        assert_eq!(r.layers[0].id, 1);
        assert_eq!(
            r.layers[0].maps.stats.fft_count, 0,
            "{:?}",
            r.layers[0].maps.stats
        );
        assert!(r.layers[0].maps.stats.computed.is_empty());
        // The edited map's inverse transforms, and one forward transform per spectrum its
        // new d's export padding needs.
        let spectra = crate::pipeline::tests::spectra_run(&r.layers[1].maps.stats);
        assert_eq!(
            r.layers[1].maps.stats.fft_count,
            (12 * pb.filter.nscale) as usize + spectra
        );
        // A corner of one quad: no FFT anywhere.
        pb.projection.quad.as_mut().unwrap()[2] = [190.0, 112.0];
        let r = pipe
            .render(&edit(&a, &pa, &b, &pb), Some(2), false, &ctl)
            .unwrap();
        assert!(r.layers.iter().all(|l| l.maps.stats.fft_count == 0));
        assert!(r.layers[1].maps.stats.ran("projection1"));
        assert!(!r.layers[0].maps.stats.ran("projection1"));
    }

    #[test]
    fn one_layer_is_the_single_render_bit_for_bit_and_layers_add_their_light() {
        let (a, b, pa, pb) = two_layers();
        let ctl = Control::default();
        let single_a = Pipeline::new().render(&a, &pa, &ctl).unwrap();
        let single_b = Pipeline::new().render(&b, &pb, &ctl).unwrap();
        let la = LayerEdit {
            id: 7,
            visible: true,
            inputs: &a,
            params: &pa,
        };
        let lb = LayerEdit {
            id: 9,
            visible: true,
            inputs: &b,
            params: &pb,
        };
        let one = LayeredPipeline::new()
            .render(&[la], None, true, &ctl)
            .unwrap();
        assert!(
            one.image == single_a.image,
            "one layer differs from the single render"
        );
        let both = LayeredPipeline::new()
            .render(&[la, lb], None, true, &ctl)
            .unwrap();
        let light = both.caustic.as_ref().unwrap();
        let photo = &a.image;
        let mut lit = 0;
        for i in 0..photo.pixels.len() {
            for c in 0..3 {
                let parts = (single_a.image.pixels[i][c] - photo.pixels[i][c])
                    + (single_b.image.pixels[i][c] - photo.pixels[i][c]);
                let merged = both.image.pixels[i][c] - photo.pixels[i][c];
                assert!(
                    (merged - parts).abs() <= 1e-5,
                    "pixel {i}: {merged} vs {parts}"
                );
                assert!((light.pixels[i][c] - parts).abs() <= 1e-5);
                lit += (merged > 0.0) as usize;
            }
        }
        assert!(lit > 100, "the layers must add light ({lit} samples)");
        // A hidden layer adds nothing and is not computed.
        let hidden = LayerEdit {
            visible: false,
            ..lb
        };
        let r = LayeredPipeline::new()
            .render(&[la, hidden], None, false, &ctl)
            .unwrap();
        assert_eq!(r.layers.len(), 1);
        assert!(r.image == single_a.image);
        // Two layers with one id are refused.
        let twin = LayerEdit { id: 7, ..lb };
        assert!(LayeredPipeline::new()
            .render(&[la, twin], None, false, &ctl)
            .is_err());
    }
}
