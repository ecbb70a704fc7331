//! `caustics::project::Project::load` on arbitrary bytes: any input must give `Ok` or a
//! precise `Err`, never a panic, a hang or unbounded memory. A loaded project must also
//! survive being written back (`to_json`) and re-read with the same parameters.
#![no_main]

use libfuzzer_sys::fuzz_target;
use std::path::PathBuf;

fn scratch() -> PathBuf {
    // One file per fuzzing process (libFuzzer runs inputs one at a time per process).
    std::env::temp_dir().join(format!(
        "caustics-fuzz-project-{}.caustics",
        std::process::id()
    ))
}

fuzz_target!(|data: &[u8]| {
    let path = scratch();
    std::fs::write(&path, data).expect("temp file");
    if let Ok(p) = caustics::project::Project::load(&path) {
        let text = p.to_json(&path).expect("a loaded project serialises");
        let again = caustics::project::Project::from_json(&text, &path).expect("and reloads");
        assert_eq!(again.params, p.params);
        let _ = p.missing_files();
    }
});
