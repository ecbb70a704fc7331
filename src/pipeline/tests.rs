use super::*;

fn scene() -> Inputs {
    let (w, h) = (160, 120);
    let image = Image::from_fn(w, h, |x, y| {
        let dx = x as f32 - 60.0;
        let dy = y as f32 - 50.0;
        let r = (dx * dx + dy * dy).sqrt() / 25.0;
        let v = if r < 1.0 {
            0.2 + 0.7 * (1.0 - r * r).sqrt()
        } else {
            0.3
        };
        [v, v * 0.9, v * 0.8, 1.0]
    });
    let mask = Plane::from_fn(w, h, |x, y| {
        let dx = x as f32 - 60.0;
        let dy = y as f32 - 50.0;
        ((dx * dx + dy * dy).sqrt() < 25.0) as u8 as f32
    });
    Inputs::new(Arc::new(image), None, Arc::new(mask)).unwrap()
}

fn params() -> EditParams {
    let mut p = EditParams::default();
    p.projection.quad = Some([[90.0, 70.0], [150.0, 72.0], [158.0, 115.0], [85.0, 112.0]]);
    p.maps[1].enabled = true;
    p.maps[1].d = 8;
    p.theta = Some(30.0);
    p
}

/// How many spectra a run computed (one forward transform each).
pub(crate) fn spectra_run(stats: &RunStats) -> usize {
    stats
        .computed
        .iter()
        .filter(|(s, _)| s.starts_with("spectrum"))
        .count()
}

#[test]
fn alpha_and_quad_changes_run_no_fft_d_change_runs_one_map() {
    let inputs = scene();
    let mut pipe = Pipeline::new();
    let mut p = params();
    let first = pipe.render(&inputs, &p, &Control::default()).unwrap();
    assert!(first.maps.stats.fft_count > 0);
    p.maps[0].alpha = 1.5;
    let r = pipe.render(&inputs, &p, &Control::default()).unwrap();
    assert_eq!(r.maps.stats.fft_count, 0, "{:?}", r.maps.stats);
    p.projection.quad.as_mut().unwrap()[2] = [155.0, 118.0];
    let r = pipe.render(&inputs, &p, &Control::default()).unwrap();
    assert_eq!(r.maps.stats.fft_count, 0);
    assert!(r.maps.stats.ran("projection1"));
    p.maps[1].d = 12;
    let r = pipe.render(&inputs, &p, &Control::default()).unwrap();
    assert!(!r.maps.stats.ran("depth"));
    assert!(!r.maps.stats.ran("map1") && r.maps.stats.ran("map2"));
    // The export pads each map for its own d (`export_padding`): the new d may need a
    // padding of its own, one forward transform per new spectrum, then the map's own
    // inverse transforms; map 1's spectra and map stay cached.
    let spectra = spectra_run(&r.maps.stats);
    assert!(spectra <= p.filter.nscale as usize, "{:?}", r.maps.stats);
    assert_eq!(
        r.maps.stats.fft_count,
        (12 * p.filter.nscale) as usize + spectra
    );
}

#[test]
fn glass_controls_reuse_the_background_and_d_or_alpha_reuse_the_glass() {
    let inputs = scene();
    let mut pipe = Pipeline::new();
    let mut p = params();
    p.glass.enabled = true;
    let runs = |pipe: &mut Pipeline, p: &EditParams| {
        let r = pipe.render(&inputs, p, &Control::default()).unwrap();
        assert!(r.glass.is_some());
        (r.maps.stats.ran("background"), r.maps.stats.ran("glass"))
    };
    assert_eq!(runs(&mut pipe, &p), (true, true));
    p.maps[0].alpha = 1.2;
    assert_eq!(runs(&mut pipe, &p), (false, false), "α");
    p.maps[1].d = 5;
    assert_eq!(runs(&mut pipe, &p), (false, false), "d");
    p.lens.ior = 1.3;
    assert_eq!(runs(&mut pipe, &p), (false, true), "ior");
    p.glass.tint = Some([1.0, 0.5, 0.5]);
    assert_eq!(runs(&mut pipe, &p), (false, true), "tint");
    p.glass.frost = 0.5;
    assert_eq!(runs(&mut pipe, &p), (false, true), "frost");
    p.glass.highlights = 0.2;
    assert_eq!(runs(&mut pipe, &p), (false, true), "highlights");
    // The object is one glass: the view goes through the body the focused light goes
    // through, so a new shape is a new body and a new glass on the same background.
    let before = pipe.render(&inputs, &p, &Control::default()).unwrap();
    p.lens.shape = crate::lens::BodyShape::Block;
    let r = pipe.render(&inputs, &p, &Control::default()).unwrap();
    assert!(!r.maps.stats.ran("background") && r.maps.stats.ran("glass body"));
    let rgb = |r: &RenderOutput| r.glass.as_ref().unwrap().glass.rgb.clone();
    assert_ne!(
        rgb(&before),
        rgb(&r),
        "a block and a body of revolution look alike"
    );
    assert_eq!(runs(&mut pipe, &p), (false, false), "the same shape");
    // A new mask reruns the background.
    let mut mask = (*inputs.mask).clone();
    mask.set(60, 75, 1.0);
    let moved = Inputs::new(inputs.image.clone(), None, Arc::new(mask)).unwrap();
    let r = pipe.render(&moved, &p, &Control::default()).unwrap();
    assert!(r.maps.stats.ran("background") && r.maps.stats.ran("glass"));
    // Switched off: neither stage, and the composite is on the photo as before.
    p.glass.enabled = false;
    let r = pipe.render(&inputs, &p, &Control::default()).unwrap();
    assert!(r.glass.is_none() && !r.maps.stats.ran("background"));
}

#[test]
fn glass_changes_the_object_only() {
    let inputs = scene();
    let mut p = params();
    p.maps[0].alpha = 0.0;
    p.maps[1].alpha = 0.0;
    let plain = Pipeline::new()
        .render(&inputs, &p, &Control::default())
        .unwrap();
    p.glass.enabled = true;
    let glass = Pipeline::new()
        .render(&inputs, &p, &Control::default())
        .unwrap();
    let (mut inside, mut n) = (0.0, 0);
    for (i, (a, b)) in plain
        .image
        .pixels
        .iter()
        .zip(&glass.image.pixels)
        .enumerate()
    {
        if inputs.mask.data[i] == 0.0 {
            assert_eq!(a.map(f32::to_bits), b.map(f32::to_bits), "pixel {i}");
        } else {
            inside += (a[0] - b[0]).abs() as f64;
            n += 1;
        }
    }
    // The bright disc (0.2–0.9) became the floor (0.3) seen through glass.
    assert!(inside / n as f64 > 0.2, "{}", inside / n as f64);
}

#[test]
fn clear_drops_every_stage_and_the_shared_plans_and_banks() {
    let inputs = scene();
    let p = params();
    let mut pipe = Pipeline::new();
    let first = pipe.render(&inputs, &p, &Control::default()).unwrap();
    let g = first.maps.geometry;
    let filter = filter_in_pixels(&p, g.object_size);
    let pad = pad_pixels(&p.frame, &filter);
    let (w, h) = (
        symmetry::padded_side(g.frame.width, pad),
        symmetry::padded_side(g.frame.height, pad),
    );
    // Held here, so a rebuilt plan or bank cannot land at the same address.
    let plan = crate::fft::plan(w, h);
    let bank = symmetry::radial_bank(w, h, &filter);
    pipe.clear();
    let again = pipe.render(&inputs, &p, &Control::default()).unwrap();
    assert!(again.maps.stats.reused.is_empty(), "{:?}", again.maps.stats);
    assert_eq!(again.maps.stats.fft_count, first.maps.stats.fft_count);
    assert!(
        !Arc::ptr_eq(&plan, &crate::fft::plan(w, h)),
        "FFT plan kept"
    );
    assert!(
        !Arc::ptr_eq(&bank, &symmetry::radial_bank(w, h, &filter)),
        "filter bank kept"
    );
}

#[test]
fn cancelled_run_reports_cancelled() {
    let inputs = scene();
    let flag = Arc::new(std::sync::atomic::AtomicBool::new(true));
    let err = Pipeline::new()
        .maps(&inputs, &params(), 1, &Control::with_cancel(flag))
        .unwrap_err();
    assert!(err.is_cancelled());
}

#[test]
fn a_wavelength_below_the_floor_is_raised_with_a_warning_naming_the_object() {
    let inputs = scene();
    let mut p = params();
    p.maps[1].enabled = false;
    // The disc is 49 px across: 0.02 of it is 0.98 px, under half the floor.
    p.filter.min_wavelength = 0.02;
    let out = Pipeline::new()
        .maps(&inputs, &p, 1, &Control::default())
        .unwrap();
    let w = out
        .warnings
        .iter()
        .find(|w| w.contains("smallest wavelength"))
        .unwrap_or_else(|| panic!("{:?}", out.warnings));
    assert!(
        w.contains("49 px") && w.contains("0.98 px") && w.contains("3 px"),
        "{w}"
    );
    assert_eq!(filter_in_pixels(&p, 49.0).min_wavelength, MIN_WAVELENGTH_PX);
    let m = out.maps[0].as_ref().unwrap();
    assert!(m.map.data.iter().all(|v| v.is_finite()) && m.empty.is_none());
    // Any wavelength under the floor gives the floor's map: the raise is all that
    // happened.
    p.filter.min_wavelength = 0.005;
    let lower = Pipeline::new()
        .maps(&inputs, &p, 1, &Control::default())
        .unwrap();
    assert_eq!(lower.maps[0].as_ref().unwrap().map, m.map);
    // A large enough object has no such warning.
    p.filter.min_wavelength = 0.2;
    let fine = Pipeline::new()
        .maps(&inputs, &p, 1, &Control::default())
        .unwrap();
    assert!(!fine
        .warnings
        .iter()
        .any(|w| w.contains("smallest wavelength")));
}

#[test]
fn a_theta_search_with_nothing_to_measure_says_so() {
    let inputs = scene();
    let mut p = params();
    p.theta = None;
    p.filter.noise_threshold = Some(1e6);
    let out = Pipeline::new()
        .maps(&inputs, &p, 1, &Control::default())
        .unwrap();
    assert_eq!(out.theta_search.as_ref().unwrap().score, 0.0);
    assert!(
        out.warnings
            .iter()
            .any(|w| w.contains("θ* had nothing to measure") && w.contains("empty")),
        "{:?}",
        out.warnings
    );
    // With something to measure, no such warning.
    p.filter.noise_threshold = None;
    let out = Pipeline::new()
        .maps(&inputs, &p, 1, &Control::default())
        .unwrap();
    assert!(out.theta_search.as_ref().unwrap().score > 0.0);
    assert!(
        !out.warnings.iter().any(|w| w.contains("θ*")),
        "{:?}",
        out.warnings
    );
}

#[test]
fn preview_factor_is_limited_by_the_finest_wavelength() {
    let p = EditParams::default();
    // 0.06 × 60 px = 3.6 px at full resolution: only a factor of 1 keeps ≥ 3 px.
    assert_eq!(effective_factor(8, 60.0, &p), 1);
    assert_eq!(effective_factor(8, 1000.0, &p), 8);
    assert_eq!(effective_factor(4, 1000.0, &p), 4);
}
