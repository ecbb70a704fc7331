//! Replays the fuzz seeds and every input the fuzzers (tests/fuzz/) ever found crashing,
//! kept in tests/data/fuzz/<target>/, through the same loaders and checks as the fuzz
//! targets: each must give `Ok` with sane contents or an `Err` naming the file, never a
//! panic that escapes, and quickly.

use caustics::io;
use caustics::project::Project;
use std::alloc::{GlobalAlloc, Layout, System};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::time::{Duration, Instant};

/// The system allocator, recording the largest single request, so a test can see what a
/// loader asks for (libFuzzer reports a request above its limit as an out-of-memory crash).
struct Recording;

static LARGEST: AtomicUsize = AtomicUsize::new(0);

unsafe impl GlobalAlloc for Recording {
    unsafe fn alloc(&self, l: Layout) -> *mut u8 {
        LARGEST.fetch_max(l.size(), Ordering::Relaxed);
        System.alloc(l)
    }
    unsafe fn alloc_zeroed(&self, l: Layout) -> *mut u8 {
        LARGEST.fetch_max(l.size(), Ordering::Relaxed);
        System.alloc_zeroed(l)
    }
    unsafe fn dealloc(&self, p: *mut u8, l: Layout) {
        System.dealloc(p, l)
    }
    unsafe fn realloc(&self, p: *mut u8, l: Layout, new: usize) -> *mut u8 {
        LARGEST.fetch_max(new, Ordering::Relaxed);
        System.realloc(p, l, new)
    }
}

#[global_allocator]
static ALLOCATOR: Recording = Recording;

/// The tests of this file run one at a time, so one's allocations are not another's.
static SERIAL: std::sync::Mutex<()> = std::sync::Mutex::new(());

fn serial() -> std::sync::MutexGuard<'static, ()> {
    SERIAL.lock().unwrap_or_else(|e| e.into_inner())
}

fn inputs(target: &str) -> Vec<PathBuf> {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/data/fuzz")
        .join(target);
    let mut v: Vec<PathBuf> = std::fs::read_dir(&dir)
        .unwrap_or_else(|e| panic!("{}: {e}", dir.display()))
        .map(|e| e.unwrap().path())
        .filter(|p| p.is_file())
        .collect();
    v.sort();
    v
}

/// Generous: the largest of these inputs decodes in milliseconds; a hang or an attempt to
/// process a gigantic announced size would take far longer.
const PER_INPUT: Duration = Duration::from_secs(10);

fn image_checks(path: &Path) {
    // The decoders run under catch_unwind inside the engine; a panic escaping here is a bug.
    let name = path.file_name().unwrap().to_string_lossy().into_owned();
    match io::load_image(path) {
        Ok((img, _)) => {
            assert!(img.width > 0 && img.height > 0, "{name}");
            assert_eq!(img.pixels.len(), img.width * img.height, "{name}");
            assert!(
                img.pixels.iter().flatten().all(|v| v.is_finite()),
                "{name}: non-finite pixels"
            );
        }
        Err(e) => assert!(
            e.to_string().contains(&name),
            "{name}: error does not name the file: {e}"
        ),
    }
    match io::load_mask(path, None) {
        Ok(m) => assert!(
            m.data.iter().all(|v| (0.0..=1.0).contains(v)),
            "{name}: mask outside [0, 1]"
        ),
        Err(e) => assert!(e.to_string().contains(&name), "{name}: {e}"),
    }
    if let Ok(p) = io::load_plane(path) {
        assert!(
            p.data.iter().all(|v| v.is_finite()),
            "{name}: non-finite plane"
        );
    }
}

fn project_checks(path: &Path) {
    let name = path.file_name().unwrap().to_string_lossy().into_owned();
    match Project::load(path) {
        Ok(p) => {
            let text = p
                .to_json(path)
                .unwrap_or_else(|e| panic!("{name}: loaded but cannot be written: {e}"));
            let again = Project::from_json(&text, path).unwrap_or_else(|e| panic!("{name}: {e}"));
            assert_eq!(again.layers.len(), p.layers.len(), "{name}: layers");
            for (a, b) in again.layers.iter().zip(&p.layers) {
                assert_eq!(
                    a.params, b.params,
                    "{name}: parameters changed in a round trip"
                );
                assert!(
                    b.params.validate().is_ok(),
                    "{name}: loaded invalid parameters"
                );
            }
            let _ = p.missing_files();
        }
        Err(e) => assert!(
            e.to_string().contains(&name),
            "{name}: error does not name the file: {e}"
        ),
    }
}

/// The most a loader may ask for at once for a file of `n` bytes. A file cannot hold more
/// pixels than its compression allows: deflate (PNG, deflate TIFF, EXR ZIP/PIZ) expands at
/// most 1032×, LZW about 2700×, so ≤ 4096·n bytes of samples; the engine's f32 RGBA image is
/// at most 16× its samples (8-bit gray → 16 bytes per pixel): 65536·n, plus 64 MiB of fixed
/// overhead (lookup tables, buffers, thread pools).
fn allocation_bound(n: u64) -> usize {
    (64 << 20) + 65536 * n as usize
}

#[test]
fn small_files_do_not_make_the_loaders_allocate_gigabytes() {
    let _serial = serial();
    // A header's size within MAX_PIXELS (256 Mpx) is not enough: the decoder allocates the
    // whole buffer before it reads any pixel. The 65-byte PNG kept from fuzzing announces
    // 67108984×3 16-bit RGBA (201 Mpx), which once made the loader request 1.6 GB, and the
    // 599-byte EXR 554 MB; both fail later (truncated data), but a few such files exhaust
    // memory, and libFuzzer reports them as out-of-memory crashes. The loaders refuse, before
    // decoding, a size the file's length cannot hold at the formats' best compression
    // (io::check_plausible) as "truncated or corrupt".
    let mut worst = vec![];
    for f in inputs("image_load") {
        let n = std::fs::metadata(&f).unwrap().len();
        LARGEST.store(0, Ordering::Relaxed);
        let _ = io::load_image(&f);
        let _ = io::load_mask(&f, None);
        let _ = io::load_plane(&f);
        let largest = LARGEST.load(Ordering::Relaxed);
        eprintln!(
            "MEASURED {} ({n} bytes): largest request {largest} bytes",
            f.display()
        );
        if largest > allocation_bound(n) {
            worst.push(format!(
                "{} ({n} bytes) requested {largest} bytes at once",
                f.display()
            ));
        }
    }
    assert!(worst.is_empty(), "{}", worst.join("\n"));
}

#[test]
fn fuzz_inputs_replay_cleanly() {
    let _serial = serial();
    for (target, check) in [
        ("image_load", image_checks as fn(&Path)),
        ("project_load", project_checks),
    ] {
        let files = inputs(target);
        assert!(!files.is_empty(), "no inputs for {target}");
        for f in files {
            let t = Instant::now();
            check(&f);
            assert!(
                t.elapsed() < PER_INPUT,
                "{}: took {:?}",
                f.display(),
                t.elapsed()
            );
        }
    }
}

#[test]
fn seeds_are_valid_inputs() {
    let _serial = serial();
    // The committed seeds must exercise the decoders' success paths, not only errors.
    for f in inputs("image_load").iter().filter(|f| {
        f.file_name()
            .unwrap()
            .to_string_lossy()
            .starts_with("seed-")
    }) {
        assert!(io::load_image(f).is_ok(), "{}", f.display());
    }
    for f in inputs("project_load").iter().filter(|f| {
        f.file_name()
            .unwrap()
            .to_string_lossy()
            .starts_with("seed-")
    }) {
        assert!(Project::load(f).is_ok(), "{}", f.display());
    }
}
