//! `caustics::io::load_image`, `load_mask` and `load_plane` on arbitrary bytes: any input must
//! give `Ok` with finite pixels of the announced size, or a precise `Err`; never a panic
//! (the decoders run under `catch_unwind`, but libFuzzer's panic hook aborts on any panic, so
//! decoder panics are reported here too), a hang or unbounded memory.
#![no_main]

use libfuzzer_sys::fuzz_target;
use std::path::PathBuf;

fn scratch() -> PathBuf {
    std::env::temp_dir().join(format!("caustics-fuzz-image-{}.bin", std::process::id()))
}

fuzz_target!(|data: &[u8]| {
    let path = scratch();
    std::fs::write(&path, data).expect("temp file");
    if let Ok((img, info)) = caustics::io::load_image(&path) {
        assert_eq!(img.pixels.len(), img.width * img.height);
        assert!(img.width > 0 && img.height > 0);
        assert!(
            img.pixels.iter().flatten().all(|v| v.is_finite()),
            "{info:?}"
        );
    }
    if let Ok(mask) = caustics::io::load_mask(&path, None) {
        assert_eq!(mask.data.len(), mask.width * mask.height);
        assert!(mask.data.iter().all(|v| (0.0..=1.0).contains(v)));
    }
    if let Ok(plane) = caustics::io::load_plane(&path) {
        assert!(plane.data.iter().all(|v| v.is_finite()));
    }
});
