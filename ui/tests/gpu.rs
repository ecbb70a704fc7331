//! Tests that render through wgpu (Mesa's lavapipe on a machine without a GPU; CI installs
//! `mesa-vulkan-drivers`): the GPU composite against the engine's CPU composite, and a
//! snapshot of the editor on the demo scene.
//!
//! Without any wgpu adapter these tests print why and pass, except under `CI`, where a
//! missing adapter is a failure.

mod common;

use caustics::edit::EditParams;
use caustics::pipeline::composite_projected;
use caustics::projection;
use caustics::raster::{Image, Plane};
use caustics_editor::app::AppOptions;
use caustics_editor::gpu::{Display, GpuCompositor, GpuLayer, ShaderMode, UniformInputs};
use caustics_editor::state::ViewMode;
use common::*;
use std::sync::Arc;
use std::time::Duration;

/// The largest difference allowed between the GPU and CPU composites, in linear units: the
/// shader computes the homography in f32 (the CPU in f64), which moves the bilinear sample
/// point by a tiny fraction of a pixel; measured: about 1e-5 on these inputs.
const TOLERANCE: f32 = 1e-4;

/// Size of the editor snapshot, points (one pixel per point).
const SNAP: (f32, f32) = (1024.0, 640.0);

fn render_state() -> Option<eframe::egui_wgpu::RenderState> {
    let r = std::panic::catch_unwind(|| {
        egui_kittest::wgpu::create_render_state(
            egui_kittest::wgpu::default_wgpu_setup(),
            eframe::egui_wgpu::RendererOptions::PREDICTABLE,
        )
    });
    match r {
        Ok(rs) => Some(rs),
        Err(_) if std::env::var_os("CI").is_some() => {
            panic!("no wgpu adapter under CI (install mesa-vulkan-drivers)")
        }
        Err(_) => {
            eprintln!("skipping: no wgpu adapter (install mesa-vulkan-drivers for lavapipe)");
            None
        }
    }
}

fn params_with_quad() -> EditParams {
    let mut p = EditParams::default();
    p.projection.quad = Some([[40.5, 30.2], [230.0, 55.0], [215.0, 170.5], [20.0, 150.0]]);
    p.maps[0].alpha = 0.8;
    p.maps[1].enabled = true;
    p.maps[1].alpha = 0.45;
    p
}

#[test]
fn gpu_composite_matches_the_engine_cpu_composite() {
    let Some(rs) = render_state() else { return };
    let (w, h) = (256usize, 192usize);
    // A colourful image with dark and HDR pixels, a soft mask, two maps of different sizes.
    let image = Image::from_fn(w, h, |x, y| {
        let fx = x as f32 / w as f32;
        let fy = y as f32 / h as f32;
        let dark = if (x / 16 + y / 16) % 5 == 0 {
            0.001
        } else {
            1.0
        };
        [
            dark * (0.2 + fx),
            dark * (0.1 + 0.6 * fy),
            dark * 0.3 * (1.0 - fx),
            1.0,
        ]
    });
    let mask = Plane::from_fn(w, h, |x, y| {
        let d = ((x as f32 - 100.0).powi(2) + (y as f32 - 90.0).powi(2)).sqrt();
        (1.0 - (d - 30.0) / 6.0).clamp(0.0, 1.0)
    });
    let map1 = Plane::from_fn(64, 48, |x, y| {
        (((x as f32) * 0.31).sin() * ((y as f32) * 0.23).cos()).abs()
    });
    let map2 = Plane::from_fn(120, 90, |x, y| ((x * 7 + y * 13) % 17) as f32 / 16.0);
    // A GPU whose texture limit is below the image's side gets a copy reduced 2×: the
    // composite must then equal the CPU composite of the block-averaged image and mask.
    let block = |v: &dyn Fn(usize, usize) -> [f64; 4], x: usize, y: usize| {
        let (x0, y0) = (x / 2 * 2, y / 2 * 2);
        let mut s = [0.0f64; 4];
        for yy in y0..y0 + 2 {
            for xx in x0..x0 + 2 {
                let p = v(xx, yy);
                for c in 0..4 {
                    s[c] += p[c];
                }
            }
        }
        s.map(|v| (v / 4.0) as f32)
    };
    let (full_image, full_mask) = (image.clone(), mask.clone());
    let reduced_image = Image::from_fn(w, h, |x, y| {
        block(&|x, y| image.get(x, y).map(|v| v as f64), x, y)
    });
    let reduced_mask = Plane::from_fn(w, h, |x, y| {
        block(&|x, y| [mask.get(x, y) as f64; 4], x, y)[0]
    });
    let cases = [
        ("default", params_with_quad(), None),
        (
            "tint, no feather, on object",
            {
                let mut p = params_with_quad();
                p.composite.tint = [1.0, 0.6, 0.3];
                p.projection.feather = 0.0;
                p.projection.on_object = true;
                p
            },
            None,
        ),
        (
            "texture limit 128: reduced 2×",
            params_with_quad(),
            Some(128),
        ),
    ];
    for (name, params, limit) in cases {
        params.validate().unwrap();
        let (image, mask) = match limit {
            None => (&image, &mask),
            Some(_) => (&reduced_image, &reduced_mask),
        };
        let quad = params.projection.quad.unwrap();
        let object = (!params.projection.on_object).then_some(mask);
        let projected = [
            Some(Arc::new(
                projection::project(&map1, &quad, params.projection.feather, object, w, h).unwrap(),
            )),
            Some(Arc::new(
                projection::project(&map2, &quad, params.projection.feather, object, w, h).unwrap(),
            )),
        ];
        let cpu = composite_projected(image, &projected, &params);

        let mut gpu = GpuCompositor::new(&rs.device, &rs.queue);
        if let Some(l) = limit {
            gpu.max_side = l;
        }
        // The GPU always gets the original image; its reduction is its own business.
        let original = if limit.is_some() { &full_image } else { image };
        let original_mask = if limit.is_some() { &full_mask } else { mask };
        let k = gpu.set_image(&rs.device, &rs.queue, original, 1);
        assert_eq!(k, if limit.is_some() { 2 } else { 1 });
        assert_eq!(gpu.image_size(), (w, h));
        gpu.update_mask(&rs.queue, 0, original_mask, None, (1, 1));
        gpu.set_map(&rs.device, &rs.queue, 0, 0, Some(&map1));
        gpu.set_map(&rs.device, &rs.queue, 0, 1, Some(&map2));
        let out = gpu.render_linear(
            &rs.device,
            &rs.queue,
            &UniformInputs {
                layers: vec![GpuLayer {
                    params: &params,
                    visible: true,
                    maps_present: [true, true],
                    map_sizes: gpu.map_sizes(0),
                }],
                mode: ShaderMode::Composite,
                display: Display::default(),
                overlay: None,
                background: [0.0; 3],
                target_is_srgb: false,
            },
        );
        let mut worst = 0.0f32;
        let mut over = 0usize;
        for (i, (g, c)) in out.iter().zip(&cpu.pixels).enumerate() {
            for k in 0..4 {
                let d = (g[k] - c[k]).abs();
                if d > worst {
                    worst = d;
                }
                if d > TOLERANCE {
                    over += 1;
                    if over < 5 {
                        eprintln!(
                            "{name}: pixel ({}, {}) channel {k}: gpu {} cpu {}",
                            i % w,
                            i / w,
                            g[k],
                            c[k]
                        );
                    }
                }
            }
        }
        eprintln!("{name}: largest |GPU − CPU| = {worst:.2e}");
        // With no feather the quad's edge is a hard step: a pixel centre that lies on it
        // within f32 rounding may fall on either side. Allow a handful such pixels there.
        let allowed = if params.projection.feather == 0.0 {
            8
        } else {
            0
        };
        assert!(
            over <= allowed,
            "{name}: {over} samples differ by more than {TOLERANCE}"
        );
        // And the composite did something.
        assert!(cpu.pixels.iter().zip(&image.pixels).any(|(a, b)| a != b));
    }
}

#[test]
fn snapshot_of_the_editor_on_the_demo_scene() {
    if render_state().is_none() {
        return;
    }
    let setup = Setup::new();
    let mut h = wgpu_harness(
        AppOptions {
            open_demo: true,
            ..setup.options()
        },
        egui::vec2(SNAP.0, SNAP.1),
    );
    // The demo is decoded off the UI thread: the first frames have no document yet.
    wait_open(&mut h);
    assert!(h.state().doc.is_some(), "the demo scene opened");
    // Wait for the full-resolution maps.
    let t0 = std::time::Instant::now();
    loop {
        h.step();
        if h.state().is_settled()
            && h.state().preview.kind == Some(caustics_editor::worker::JobKind::Refine)
        {
            break;
        }
        if h.state().is_settled()
            && h.state()
                .preview
                .maps
                .as_ref()
                .is_some_and(|m| m.geometry.factor == 1)
        {
            break;
        }
        assert!(
            t0.elapsed() < Duration::from_secs(300),
            "the demo did not settle"
        );
        std::thread::sleep(Duration::from_millis(50));
    }
    h.state_mut().notices.clear();
    h.step();
    h.step();
    assert!(
        h.state().preview.error.is_none(),
        "{:?}",
        h.state().preview.error
    );
    // Timings in the status bar change from run to run.
    let status =
        egui::Rect::from_min_max(egui::pos2(0.0, SNAP.1 - 28.0), egui::pos2(SNAP.0, SNAP.1));
    h.mask(status);
    h.snapshot_options(
        "editor_demo",
        &egui_kittest::SnapshotOptions::new()
            .threshold(1.0)
            .max_failed_pixels(2000),
    );
    // The projected caustic view renders too.
    h.state_mut().ui_state.view = ViewMode::Projected;
    h.step();
    let img = h.render().expect("render");
    assert!(
        img.pixels().any(|p| p[0] > 40),
        "the projected caustic is visible"
    );
}

#[test]
fn gpu_composite_of_two_layers_matches_the_engine_light_sum() {
    use caustics::composite::{try_composite_layers, CausticTerms, Layer};
    let Some(rs) = render_state() else { return };
    let (w, h) = (200usize, 150usize);
    let image = Image::from_fn(w, h, |x, y| {
        let v = 0.05 + 0.5 * (x as f32 / w as f32) * (y as f32 / h as f32);
        [v, v * 0.8, v * 0.6 + 0.02, 1.0]
    });
    let disc = |cx: f32, cy: f32, r: f32| {
        Plane::from_fn(w, h, move |x, y| {
            let d = ((x as f32 - cx).powi(2) + (y as f32 - cy).powi(2)).sqrt();
            (r + 0.5 - d).clamp(0.0, 1.0)
        })
    };
    let masks = [disc(60.0, 50.0, 20.0), disc(140.0, 60.0, 18.0)];
    let maps = [
        [
            Plane::from_fn(40, 30, |x, y| ((x * 3 + y * 5) % 11) as f32 / 10.0),
            Plane::from_fn(50, 40, |x, y| ((x + y) % 7) as f32 / 6.0),
        ],
        [
            Plane::from_fn(36, 36, |x, y| ((x * y) % 13) as f32 / 12.0),
            Plane::new(1, 1),
        ],
    ];
    let mut a = params_with_quad();
    a.projection.quad = Some([[30.0, 70.0], [150.0, 75.0], [160.0, 140.0], [20.0, 130.0]]);
    let mut b = params_with_quad();
    b.projection.quad = Some([[90.0, 60.0], [195.0, 70.0], [190.0, 148.0], [100.0, 140.0]]);
    b.maps[1].enabled = false;
    b.composite.tint = [1.0, 0.6, 0.3];
    let params = [a, b];
    // The CPU: each layer projected, the light summed (the export's path).
    let projected: Vec<Vec<projection::PlacedPlane>> = (0..2)
        .map(|k| {
            let p = &params[k];
            let quad = p.projection.quad.unwrap();
            p.enabled_maps()
                .map(|(i, _)| {
                    projection::project(
                        &maps[k][i],
                        &quad,
                        p.projection.feather,
                        Some(&masks[k]),
                        w,
                        h,
                    )
                    .unwrap()
                })
                .collect()
        })
        .collect();
    let terms: Vec<CausticTerms> = (0..2)
        .map(|k| {
            let alphas = params[k].composite_alphas();
            CausticTerms {
                layers: params[k]
                    .enabled_maps()
                    .zip(&projected[k])
                    .map(|((i, _), map)| Layer {
                        alpha: alphas[i] as f32,
                        map,
                    })
                    .collect(),
                params: params[k].composite,
            }
        })
        .collect();
    let cpu = try_composite_layers(&image, &terms).unwrap();
    let mut gpu = GpuCompositor::new(&rs.device, &rs.queue);
    gpu.set_image(&rs.device, &rs.queue, &image, 1);
    for k in 0..2 {
        gpu.update_mask(&rs.queue, k, &masks[k], None, (k as u64 + 1, 1));
        for (i, map) in maps[k].iter().enumerate() {
            let on = params[k].maps[i].enabled;
            gpu.set_map(&rs.device, &rs.queue, k, i, on.then_some(map));
        }
    }
    let layers = (0..2)
        .map(|k| GpuLayer {
            params: &params[k],
            visible: true,
            maps_present: gpu.maps_present(k),
            map_sizes: gpu.map_sizes(k),
        })
        .collect();
    let out = gpu.render_linear(
        &rs.device,
        &rs.queue,
        &UniformInputs {
            layers,
            mode: ShaderMode::Composite,
            display: Display::default(),
            overlay: None,
            background: [0.0; 3],
            target_is_srgb: false,
        },
    );
    let mut worst = 0.0f32;
    let mut both = 0;
    for (i, (g, c)) in out.iter().zip(&cpu.pixels).enumerate() {
        for k in 0..3 {
            worst = worst.max((g[k] - c[k]).abs());
        }
        let (x, y) = ((i % w) as f64, (i / w) as f64);
        both +=
            (x > 110.0 && x < 145.0 && y > 80.0 && y < 125.0 && c[0] > image.pixels[i][0] + 0.05)
                as usize;
    }
    eprintln!("two layers: largest |GPU − CPU| = {worst:.2e}");
    assert!(
        both > 50,
        "the layers must overlap with light ({both} pixels)"
    );
    assert!(worst <= TOLERANCE, "largest difference {worst}");
}

#[test]
fn gpu_composite_over_the_pasted_glass_is_the_engines_glass_export() {
    use caustics::control::Control;
    use caustics::pipeline::{Inputs, Pipeline};
    use caustics_editor::gpu::Patch;
    let Some(rs) = render_state() else { return };
    let (w, h) = (240usize, 180usize);
    // A checker floor, a shaded disc on it (the opaque object), its mask.
    let image = Image::from_fn(w, h, |x, y| {
        let d = ((x as f32 - 110.0).powi(2) + (y as f32 - 80.0).powi(2)).sqrt();
        if d < 40.0 {
            let v = 0.2 + 0.6 * (1.0 - d / 40.0);
            [v, v * 0.9, v * 0.8, 1.0]
        } else {
            let c = if (x / 12 + y / 12) % 2 == 0 {
                0.7
            } else {
                0.25
            };
            [c, c * 0.95, c * 0.9, 1.0]
        }
    });
    let mask = Plane::from_fn(w, h, |x, y| {
        let d = ((x as f32 - 110.0).powi(2) + (y as f32 - 80.0).powi(2)).sqrt();
        (40.5 - d).clamp(0.0, 1.0)
    });
    let mut params = params_with_quad();
    params.projection.quad = Some([[90.0, 120.0], [200.0, 125.0], [210.0, 175.0], [80.0, 170.0]]);
    params.glass.enabled = true;
    params.glass.tint = Some([0.8, 0.9, 1.0]);
    let inputs = Inputs::new(Arc::new(image.clone()), None, Arc::new(mask.clone())).unwrap();
    let r = Pipeline::new()
        .render(&inputs, &params, &Control::default())
        .unwrap();
    let g = r.glass.as_ref().expect("glass on");
    assert_eq!(r.maps.geometry.factor, 1);
    let mut gpu = GpuCompositor::new(&rs.device, &rs.queue);
    gpu.set_image(&rs.device, &rs.queue, &image, 1);
    gpu.update_mask(&rs.queue, 0, &mask, None, (1, 1));
    for i in 0..2 {
        let m = r.maps.maps[i].as_ref().map(|m| &m.map);
        gpu.set_map(&rs.device, &rs.queue, 0, i, m);
    }
    let patch = Patch::Glass {
        frame: g.frame,
        factor: g.factor,
        glass: g.glass.clone(),
        mask: Arc::new(mask.clone()),
    };
    let render = |gpu: &mut GpuCompositor, mode| {
        gpu.render_linear(
            &rs.device,
            &rs.queue,
            &UniformInputs {
                layers: vec![GpuLayer {
                    params: &params,
                    visible: true,
                    maps_present: gpu.maps_present(0),
                    map_sizes: gpu.map_sizes(0),
                }],
                mode,
                display: Display::default(),
                overlay: None,
                background: [0.0; 3],
                target_is_srgb: false,
            },
        )
    };
    gpu.set_patches(&rs.queue, &image, std::slice::from_ref(&patch), 7);
    let out = render(&mut gpu, ShaderMode::Composite);
    // Relative where the export exceeds 1: the disc, taken for a glass sphere, focuses the
    // light it withholds into a spot some 80 times the floor's brightness (57 at its
    // peak), where the f32 homography's sub-pixel shift alone moves a sample by 1e-4.
    let mut worst = 0.0f32;
    let mut changed = 0;
    for (i, (a, b)) in out.iter().zip(&r.image.pixels).enumerate() {
        for c in 0..3 {
            worst = worst.max((a[c] - b[c]).abs() / b[c].abs().max(1.0));
        }
        changed += (mask.data[i] >= 1.0 && (b[0] - image.pixels[i][0]).abs() > 0.02) as usize;
    }
    eprintln!(
        "glass: largest |GPU − export| / max(1, export) = {worst:.2e}, {changed} object pixels \
         changed"
    );
    assert!(changed > 500, "the glass changed the object ({changed} px)");
    assert!(worst <= TOLERANCE, "largest (relative) difference {worst}");
    // The patch taken away: the photo again, bit for bit.
    gpu.set_patches(&rs.queue, &image, &[], 0);
    let out = render(&mut gpu, ShaderMode::Original);
    for (a, b) in out.iter().zip(&image.pixels) {
        assert!((0..3).all(|c| (a[c] - b[c]).abs() <= 1e-6));
    }
}
