//! Projects of versions 1 and 2 (the demo as it was shipped then, and as it is) load as one
//! caustic layer, render through the layered path bit for bit as the single-layer path
//! renders them, and save as version 3.

use caustics::control::Control;
use caustics::io;
use caustics::pipeline::{plane_key, Inputs, LayerEdit, LayeredPipeline, Pipeline};
use caustics::project::{Project, PROJECT_VERSION};
use std::path::Path;
use std::sync::Arc;

fn root() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

fn check(fixture: &str, version: u64) {
    let path = root().join(fixture);
    let text = std::fs::read_to_string(&path).unwrap();
    let v: serde_json::Value = serde_json::from_str(&text).unwrap();
    assert_eq!(v["version"], version, "{fixture} is the version under test");
    let project = Project::load(&path).unwrap();
    assert_eq!(project.layers.len(), 1);
    let layer = &project.layers[0];
    assert!(layer.visible);
    let (image, _) = io::load_image(&project.image).unwrap();
    let depth = project
        .depth_source
        .as_ref()
        .map(|p| Arc::new(io::load_image(p).unwrap().0));
    let mask = io::load_mask(&layer.mask, Some(image.size())).unwrap();
    let inputs = Inputs::new(Arc::new(image), depth, Arc::new(mask)).unwrap();
    let ctl = Control::default();
    let single = Pipeline::new()
        .render(&inputs, &layer.params, &ctl)
        .unwrap();
    let layered = LayeredPipeline::new()
        .render(
            &[LayerEdit {
                id: 1,
                visible: true,
                inputs: &inputs,
                params: &layer.params,
            }],
            None,
            true,
            &ctl,
        )
        .unwrap();
    let bits = |img: &caustics::Image| -> Vec<u32> {
        img.pixels.iter().flatten().map(|v| v.to_bits()).collect()
    };
    assert!(
        bits(&single.image) == bits(&layered.image),
        "{fixture}: the layered render differs from the single-layer render"
    );
    assert!(
        single.image != *inputs.image,
        "{fixture}: the render must add light for the comparison to mean anything"
    );
    // The caustic alone is the single path's too.
    let layer_alone =
        caustics::pipeline::caustic_layer(&inputs.image, &single.projected, &layer.params).unwrap();
    assert!(bits(&layer_alone) == bits(layered.caustic.as_ref().unwrap()));
    // Saved, it is version 3 with the same edit, and loads back to the same project.
    let d = tempfile::tempdir().unwrap();
    let out = d.path().join("again.caustics");
    project.save(&out).unwrap();
    let saved: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&out).unwrap()).unwrap();
    assert_eq!(saved["version"], PROJECT_VERSION);
    assert_eq!(PROJECT_VERSION, 3);
    assert_eq!(Project::load(&out).unwrap(), project);
    // The mask key the CLI computes is the one `Inputs::new` computes.
    assert_eq!(plane_key(&inputs.mask), inputs.mask_key);
}

#[test]
fn the_demos_version_1_file_renders_bit_identically_through_the_layers() {
    check("tests/data/demo-v1.caustics", 1);
}

#[test]
fn the_demos_version_2_file_renders_bit_identically_through_the_layers() {
    check("assets/demo/demo.caustics", 2);
}
