use super::*;
use serde_json::{json, Value};

fn sample(dir: &Path) -> Project {
    let mut p = Project::new(dir.join("photo.jpg"));
    let params = &mut p.layers[0].params;
    params.maps[0].alpha = 0.75;
    params.maps[1].enabled = true;
    params.maps[1].d = 12;
    params.theta = Some(33.5);
    params.projection.quad = Some([[10.5, 20.0], [200.0, 22.25], [210.0, 180.0], [5.0, 170.125]]);
    params.composite.tint = [1.0, 0.9, 0.7];
    p
}

fn write(path: &Path, text: &str) {
    std::fs::create_dir_all(path.parent().unwrap()).unwrap();
    std::fs::write(path, text).unwrap();
}

/// The one-edit shape of versions 1 and 2 of a one-layer version 3 file's JSON.
fn as_version_2(mut v: Value) -> Value {
    let layer = v["layers"][0].clone();
    let o = v.as_object_mut().unwrap();
    o.remove("layers");
    o.insert("version".into(), json!(2));
    o.insert("mask".into(), layer["mask"].clone());
    o.insert("params".into(), layer["params"].clone());
    v
}

/// A valid version 2 project file (one edit) at `dir/p.caustics`, changed by `edit`: the
/// checks of the fields the three versions share.
fn variant(dir: &Path, edit: impl FnOnce(&mut Value)) -> PathBuf {
    let path = dir.join("p.caustics");
    let v3: Value = serde_json::from_str(&sample(dir).to_json(&path).unwrap()).unwrap();
    let mut v = as_version_2(v3);
    edit(&mut v);
    write(&path, &serde_json::to_string_pretty(&v).unwrap());
    path
}

fn project_reason(r: Result<Project>) -> String {
    match r {
        Err(Error::Project { reason, .. }) => reason,
        other => panic!("expected Error::Project, got {other:?}"),
    }
}

#[test]
fn save_load_save_is_byte_identical() {
    let d = tempfile::tempdir().unwrap();
    let path = d.path().join("edit.caustics");
    let mut p = sample(d.path());
    p.depth_source = Some(d.path().join("renders/depth.exr"));
    p.save(&path).unwrap();
    let first = std::fs::read_to_string(&path).unwrap();
    let back = Project::load(&path).unwrap();
    assert_eq!(back, p);
    back.save(&path).unwrap();
    assert_eq!(std::fs::read_to_string(&path).unwrap(), first);
    // Saved elsewhere in the same folder: the same bytes again.
    let other = d.path().join("copy.caustics");
    Project::load(&path).unwrap().save(&other).unwrap();
    assert_eq!(std::fs::read_to_string(&other).unwrap(), first);

    // The documented shape: field order, relative '/' paths, trailing newline.
    assert!(first.ends_with("}\n") && !first.ends_with("\n\n"));
    assert!(
        first.starts_with("{\n  \"format\": \"caustics-project\",\n  \"version\": 3,\n"),
        "{first}"
    );
    let pos = |k: &str| {
        first
            .find(&format!("\n  \"{k}\""))
            .unwrap_or_else(|| panic!("{k} missing"))
    };
    assert!(pos("format") < pos("version"));
    assert!(pos("version") < pos("image"));
    assert!(pos("image") < pos("depth_source"));
    assert!(pos("depth_source") < pos("layers"));
    let v: Value = serde_json::from_str(&first).unwrap();
    assert_eq!(v["image"], json!("photo.jpg"));
    assert_eq!(v["layers"][0]["mask"], json!("photo.mask.png"));
    assert_eq!(v["layers"][0]["name"], json!(FIRST_LAYER_NAME));
    assert_eq!(v["layers"][0]["visible"], json!(true));
    assert_eq!(v["depth_source"], json!("renders/depth.exr"));
    assert_eq!(v["layers"][0]["params"]["maps"][1]["d"], json!(12));
    // No stray temporary file.
    assert_eq!(std::fs::read_dir(d.path()).unwrap().count(), 2);
}

#[test]
fn depth_source_null_is_written_and_read() {
    let d = tempfile::tempdir().unwrap();
    let path = d.path().join("x.caustics");
    sample(d.path()).save(&path).unwrap();
    let text = std::fs::read_to_string(&path).unwrap();
    assert!(text.contains("\"depth_source\": null"), "{text}");
    assert_eq!(Project::load(&path).unwrap().depth_source, None);
}

#[test]
fn not_json_is_a_project_error_with_position() {
    let d = tempfile::tempdir().unwrap();
    let path = d.path().join("bad.caustics");
    write(&path, "{\n  \"format\": \"caustics-project\",\n  oops\n}\n");
    let r = project_reason(Project::load(&path));
    assert!(r.contains("invalid JSON") && r.contains("line 3"), "{r}");
    write(&path, "\u{89}PNG binary");
    let r = project_reason(Project::load(&path));
    assert!(r.contains("not a caustics project"), "{r}");
    std::fs::write(&path, [0xFFu8, 0xFE, 0x00]).unwrap();
    let r = project_reason(Project::load(&path));
    assert!(r.contains("UTF-8"), "{r}");
    write(&path, "[1, 2]");
    assert!(project_reason(Project::load(&path)).contains("not a JSON object"));
    // The error names the file.
    let e = Project::load(&path).unwrap_err().to_string();
    assert!(e.contains("bad.caustics"), "{e}");
}

#[test]
fn missing_paths_and_directories_are_io_errors() {
    let d = tempfile::tempdir().unwrap();
    assert!(matches!(
        Project::load(&d.path().join("none.caustics")),
        Err(Error::Io { .. })
    ));
    assert!(matches!(Project::load(d.path()), Err(Error::Io { .. })));
}

#[test]
fn a_version_1_file_renders_in_the_paper_mode_and_version_2_keeps_its_mode() {
    use crate::lens::Mode;
    let d = tempfile::tempdir().unwrap();
    let p = variant(d.path(), |v| {
        v["version"] = json!(1);
        let params = v["params"].as_object_mut().unwrap();
        params.remove("mode");
        params.remove("lens");
    });
    assert_eq!(
        Project::load(&p).unwrap().layers[0].params.mode,
        Mode::Paper
    );
    // Version 1 with a mode written by hand keeps it.
    let p = variant(d.path(), |v| {
        v["version"] = json!(1);
        v["params"]["mode"] = json!("focused");
    });
    assert_eq!(
        Project::load(&p).unwrap().layers[0].params.mode,
        Mode::Focused
    );
    // Version 2 without a mode takes the new default.
    let p = variant(d.path(), |v| {
        v["params"].as_object_mut().unwrap().remove("mode");
    });
    assert_eq!(
        Project::load(&p).unwrap().layers[0].params.mode,
        Mode::Focused
    );
}

#[test]
fn format_and_version_are_checked_first() {
    let d = tempfile::tempdir().unwrap();
    // A future version is refused as such, even though its fields are unknown to us.
    let p = variant(d.path(), |v| {
        v["version"] = json!(99);
        v["new_thing"] = json!({"x": 1});
        v["params"] = json!("whatever");
    });
    match Project::load(&p) {
        Err(Error::ProjectVersion {
            found: 99,
            supported: PROJECT_VERSION,
            path,
        }) => assert_eq!(path, p),
        other => panic!("{other:?}"),
    }
    let p = variant(d.path(), |v| {
        v.as_object_mut().unwrap().remove("version");
    });
    assert!(project_reason(Project::load(&p)).contains("no \"version\""));
    let p = variant(d.path(), |v| v["version"] = json!(0));
    assert!(project_reason(Project::load(&p)).contains("0"));
    let p = variant(d.path(), |v| v["version"] = json!("1"));
    assert!(project_reason(Project::load(&p)).contains("positive integer"));
    let p = variant(d.path(), |v| v["format"] = json!("something-else"));
    assert!(project_reason(Project::load(&p)).contains("something-else"));
    let p = variant(d.path(), |v| {
        v.as_object_mut().unwrap().remove("format");
    });
    assert!(project_reason(Project::load(&p)).contains("no \"format\""));
}

#[test]
fn wrong_types_name_the_field_and_position() {
    let d = tempfile::tempdir().unwrap();
    let p = variant(d.path(), |v| v["params"]["maps"][0]["d"] = json!("4"));
    let r = project_reason(Project::load(&p));
    assert!(
        r.starts_with("params.maps[0].d: invalid type: string \"4\""),
        "{r}"
    );
    assert!(r.contains("line ") && r.contains("column "), "{r}");
    let p = variant(d.path(), |v| v["image"] = json!(7));
    let r = project_reason(Project::load(&p));
    assert!(r.starts_with("image: invalid type"), "{r}");
}

#[test]
fn missing_fields_are_refused() {
    let d = tempfile::tempdir().unwrap();
    let p = variant(d.path(), |v| {
        v.as_object_mut().unwrap().remove("mask");
    });
    let r = project_reason(Project::load(&p));
    assert!(r.contains("missing field `mask`"), "{r}");
    let p = variant(d.path(), |v| {
        v["params"]["maps"][1]
            .as_object_mut()
            .unwrap()
            .remove("alpha");
    });
    let r = project_reason(Project::load(&p));
    assert!(
        r.contains("params.maps[1]") && r.contains("missing field `alpha`"),
        "{r}"
    );
}

#[test]
fn unknown_fields_are_refused() {
    let d = tempfile::tempdir().unwrap();
    let p = variant(d.path(), |v| v["colour"] = json!("red"));
    let r = project_reason(Project::load(&p));
    assert!(r.contains("unknown field `colour`"), "{r}");
    let p = variant(d.path(), |v| {
        v["params"]["maps"][0]["strength"] = json!(1.0)
    });
    let r = project_reason(Project::load(&p));
    assert!(
        r.contains("params.maps[0]") && r.contains("unknown field `strength`"),
        "{r}"
    );
    let p = variant(d.path(), |v| v["params"]["projektion"] = json!({}));
    let r = project_reason(Project::load(&p));
    assert!(r.contains("unknown field `projektion`"), "{r}");
}

#[test]
fn out_of_range_parameters_are_refused_naming_the_file() {
    let d = tempfile::tempdir().unwrap();
    for bad in [0, 21] {
        let p = variant(d.path(), |v| v["params"]["maps"][0]["d"] = json!(bad));
        match Project::load(&p) {
            Err(e @ Error::Project { .. }) => {
                let s = e.to_string();
                assert!(
                    s.contains("p.caustics")
                        && s.contains("maps[0].d")
                        && s.contains(&bad.to_string()),
                    "{s}"
                );
            }
            other => panic!("{other:?}"),
        }
    }
    // Saving refuses parameters that could not be loaded back.
    let mut proj = sample(d.path());
    proj.layers[0].params.maps[1].d = 0;
    let out = d.path().join("never.caustics");
    assert!(matches!(proj.save(&out), Err(Error::Parameter { .. })));
    assert!(!out.exists());
}

#[test]
fn relative_paths_resolve_against_the_project_folder() {
    let d = tempfile::tempdir().unwrap();
    let root = normalize(&absolute(d.path()));
    let path = root.join("projects/scene.caustics");
    let p = variant(&root, |v| {
        v["image"] = json!("../photos/./beach.jpg");
        v["mask"] = json!("masks/beach.png");
        v["depth_source"] = json!("../../depth.exr");
    });
    let text = std::fs::read_to_string(&p).unwrap();
    write(&path, &text);
    let proj = Project::load(&path).unwrap();
    assert_eq!(proj.image, root.join("photos/beach.jpg"));
    assert_eq!(proj.layers[0].mask, root.join("projects/masks/beach.png"));
    assert_eq!(
        proj.depth_source,
        Some(root.parent().unwrap().join("depth.exr"))
    );
    // Re-saved: up to two `..` stay relative, normalised.
    let again: Value = serde_json::from_str(&proj.to_json(&path).unwrap()).unwrap();
    assert_eq!(again["image"], json!("../photos/beach.jpg"));
    assert_eq!(again["layers"][0]["mask"], json!("masks/beach.png"));
    assert_eq!(again["depth_source"], json!("../../depth.exr"));
    // A relative project path works too (resolved from the current directory).
    let rel = Path::new("some/where/x.caustics");
    let j: Value = serde_json::from_str(
        &sample(&absolute(Path::new("some/where")))
            .to_json(rel)
            .unwrap(),
    )
    .unwrap();
    assert_eq!(j["image"], json!("photo.jpg"));
}

#[test]
fn absolute_paths_are_kept() {
    let d = tempfile::tempdir().unwrap();
    let path = d.path().join("a/b/c/deep.caustics");
    let mut proj = sample(d.path());
    proj.image = PathBuf::from("/nonexistent-caustics-root/photo.jpg");
    // Three levels up from the project: stored absolute.
    proj.layers[0].mask = normalize(&absolute(&d.path().join("mask.png")));
    std::fs::create_dir_all(path.parent().unwrap()).unwrap();
    proj.save(&path).unwrap();
    let v: Value = serde_json::from_str(&std::fs::read_to_string(&path).unwrap()).unwrap();
    assert_eq!(v["image"], json!("/nonexistent-caustics-root/photo.jpg"));
    assert_eq!(
        v["layers"][0]["mask"],
        json!(proj.layers[0].mask.to_str().unwrap())
    );
    let back = Project::load(&path).unwrap();
    assert_eq!(back.image, proj.image);
    assert_eq!(back.layers[0].mask, proj.layers[0].mask);
}

#[test]
fn missing_files_are_listed() {
    let d = tempfile::tempdir().unwrap();
    let mut proj = sample(d.path());
    proj.depth_source = Some(d.path().join("depth.exr"));
    assert_eq!(
        proj.missing_files(),
        vec![
            d.path().join("photo.jpg"),
            d.path().join("depth.exr"),
            d.path().join("photo.mask.png")
        ]
        .into_iter()
        .map(|p| normalize(&absolute(&p)))
        .collect::<Vec<_>>()
    );
    std::fs::write(d.path().join("photo.jpg"), b"x").unwrap();
    std::fs::write(d.path().join("depth.exr"), b"x").unwrap();
    assert_eq!(
        proj.missing_files(),
        vec![normalize(&absolute(&d.path().join("photo.mask.png")))]
    );
    std::fs::write(d.path().join("photo.mask.png"), b"x").unwrap();
    assert!(proj.missing_files().is_empty());
    // A folder where a file should be is "missing" too.
    std::fs::remove_file(d.path().join("photo.jpg")).unwrap();
    std::fs::create_dir(d.path().join("photo.jpg")).unwrap();
    assert_eq!(proj.missing_files().len(), 1);
    // Loading does not need the files.
    let path = d.path().join("q.caustics");
    proj.image = d.path().join("gone.jpg");
    proj.save(&path).unwrap();
    assert_eq!(
        Project::load(&path).unwrap().missing_files()[0],
        normalize(&absolute(&d.path().join("gone.jpg")))
    );
}

#[test]
fn path_helpers() {
    assert_eq!(
        normalize(Path::new("/a/b/../c/./d")),
        PathBuf::from("/a/c/d")
    );
    assert_eq!(normalize(Path::new("/../a")), PathBuf::from("/a"));
    assert_eq!(
        normalize(Path::new("../a/../../b")),
        PathBuf::from("../../b")
    );
    assert_eq!(normalize(Path::new("./")), PathBuf::from("."));
    assert_eq!(
        default_mask_path(Path::new("/x/photo.jpg")),
        PathBuf::from("/x/photo.mask.png")
    );
    assert_eq!(
        default_mask_path(Path::new("/x/a.b.tif")),
        PathBuf::from("/x/a.b.mask.png")
    );
    assert_eq!(
        default_mask_path(&Path::new("/x/edit").with_extension(PROJECT_EXTENSION)),
        PathBuf::from("/x/edit.mask.png")
    );
    let f = Path::new("/home/u/shoot/edits");
    assert_eq!(
        stored_path(f, Path::new("/home/u/shoot/edits/p.jpg")),
        PathBuf::from("p.jpg")
    );
    assert_eq!(
        stored_path(f, Path::new("/home/u/shoot/p.jpg")),
        PathBuf::from("../p.jpg")
    );
    assert_eq!(
        stored_path(f, Path::new("/home/u/other/p.jpg")),
        PathBuf::from("../../other/p.jpg")
    );
    assert_eq!(
        stored_path(f, Path::new("/home/v/p.jpg")),
        PathBuf::from("/home/v/p.jpg")
    );
    assert_eq!(
        stored_path(f, Path::new("/srv/p.jpg")),
        PathBuf::from("/srv/p.jpg")
    );
}

#[test]
fn default_params_round_trip() {
    let d = tempfile::tempdir().unwrap();
    let path = d.path().join("default.caustics");
    let proj = Project::new(d.path().join("img.png"));
    assert_eq!(proj.layers[0].params, EditParams::default());
    proj.save(&path).unwrap();
    assert_eq!(Project::load(&path).unwrap(), proj);
}

/// Two layers with their own masks and parameters.
fn two_layers(dir: &Path) -> Project {
    let mut p = sample(dir);
    let mut second = ProjectLayer::new("Bottle", layer_mask_path(&dir.join("photo.jpg"), 1));
    second.visible = false;
    second.params.maps[0].d = 20;
    second.params.projection.quad = Some([[1.0, 2.0], [30.0, 2.0], [30.0, 40.0], [1.0, 40.0]]);
    p.layers.push(second);
    p
}

#[test]
fn layers_round_trip_in_order_with_their_names_switches_and_masks() {
    let d = tempfile::tempdir().unwrap();
    let path = d.path().join("two.caustics");
    let p = two_layers(d.path());
    p.save(&path).unwrap();
    let first = std::fs::read_to_string(&path).unwrap();
    let back = Project::load(&path).unwrap();
    assert_eq!(back, p);
    back.save(&path).unwrap();
    assert_eq!(std::fs::read_to_string(&path).unwrap(), first);
    let v: Value = serde_json::from_str(&first).unwrap();
    assert_eq!(v["layers"][1]["name"], json!("Bottle"));
    assert_eq!(v["layers"][1]["visible"], json!(false));
    assert_eq!(v["layers"][1]["mask"], json!("photo.layer2.mask.png"));
    assert_eq!(back.missing_files().len(), 3);
}

#[test]
fn version_1_and_2_files_load_as_one_layer_and_save_as_version_3() {
    let d = tempfile::tempdir().unwrap();
    let p = variant(d.path(), |_| {});
    let loaded = Project::load(&p).unwrap();
    assert_eq!(loaded, sample(d.path()));
    let v: Value = serde_json::from_str(&loaded.to_json(&p).unwrap()).unwrap();
    assert_eq!(v["version"], json!(3));
    assert_eq!(v["layers"].as_array().unwrap().len(), 1);
    let p = variant(d.path(), |v| v["version"] = json!(1));
    assert_eq!(Project::load(&p).unwrap().layers.len(), 1);
    // A version 2 file with layers is not a version 2 file.
    let p = variant(d.path(), |v| v["layers"] = json!([]));
    assert!(project_reason(Project::load(&p)).contains("unknown field `layers`"));
}

#[test]
fn version_3_errors_name_the_layer() {
    let d = tempfile::tempdir().unwrap();
    let path = d.path().join("v3.caustics");
    let text = two_layers(d.path()).to_json(&path).unwrap();
    let edited = |edit: &dyn Fn(&mut Value)| {
        let mut v: Value = serde_json::from_str(&text).unwrap();
        edit(&mut v);
        write(&path, &serde_json::to_string_pretty(&v).unwrap());
        project_reason(Project::load(&path))
    };
    let r = edited(&|v| v["layers"][1]["params"]["maps"][0]["d"] = json!(0));
    assert!(
        r.starts_with("layers[1].params: ") && r.contains("maps[0].d"),
        "{r}"
    );
    let r = edited(&|v| v["layers"][1]["params"]["maps"][0]["d"] = json!("4"));
    assert!(
        r.starts_with("layers[1].params.maps[0].d: invalid type"),
        "{r}"
    );
    let r = edited(&|v| v["layers"][0]["opacity"] = json!(1));
    assert!(
        r.contains("layers[0]") && r.contains("unknown field `opacity`"),
        "{r}"
    );
    let r = edited(&|v| {
        v["layers"][0].as_object_mut().unwrap().remove("visible");
    });
    assert!(r.contains("missing field `visible`"), "{r}");
    let r = edited(&|v| v["layers"] = json!([]));
    assert!(r.contains("1 to 64"), "{r}");
    let r = edited(&|v| v["mask"] = json!("m.png"));
    assert!(r.contains("unknown field `mask`"), "{r}");
    let r = edited(&|v| v["layers"][0]["name"] = json!("x".repeat(MAX_LAYER_NAME + 1)));
    assert!(r.contains("layers[0].name"), "{r}");
    let r = edited(&|v| v["layers"][1]["mask"] = json!(""));
    assert!(r.contains("layers[1].mask: empty path"), "{r}");
    // Too many layers are refused, on save too.
    let mut many = two_layers(d.path());
    while many.layers.len() <= MAX_LAYERS {
        many.layers.push(many.layers[0].clone());
    }
    assert!(many.save(&path).is_err());
    many.layers.clear();
    assert!(many.save(&path).is_err());
}

#[test]
fn layer_mask_paths_follow_the_first_layers_rule() {
    let img = Path::new("/x/photo.jpg");
    assert_eq!(layer_mask_path(img, 0), default_mask_path(img));
    assert_eq!(
        layer_mask_path(img, 1),
        PathBuf::from("/x/photo.layer2.mask.png")
    );
    assert_eq!(
        layer_mask_path(img, 9),
        PathBuf::from("/x/photo.layer10.mask.png")
    );
}
