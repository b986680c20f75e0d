//! Checkpoint files: a hand-made state survives a write/read round trip bit for bit, and
//! every kind of damage (truncation, a flipped byte, wrong magic, wrong version, arrays that
//! do not fit the resolution) is refused with an error that names the file and the problem.

use caustic::progressive::checkpoint::{self, CheckpointMeta, CHECKPOINT_VERSION};
use caustic::progressive::{ProgressiveMethod, ProgressiveSettings, ProgressiveState};
use std::path::{Path, PathBuf};

fn tmpdir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("caustic-ckpt-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// Values chosen to catch any lossy encoding: NaN payloads, −0, subnormals, infinities.
const AWKWARD: [f64; 8] =
    [0.0, -0.0, f64::MIN_POSITIVE / 3.0, f64::INFINITY, f64::NEG_INFINITY, 1.0 / 3.0, -1e300, f64::EPSILON];

fn awkward(i: usize) -> f64 {
    if i % 11 == 7 {
        f64::from_bits(0x7ff8_dead_beef_0001) // a NaN with a payload
    } else {
        AWKWARD[i % AWKWARD.len()] + (i / AWKWARD.len()) as f64 * 0.1
    }
}

fn hand_made(method: ProgressiveMethod, w: u32, h: u32, slots: u32) -> (CheckpointMeta, ProgressiveState) {
    let mut settings = ProgressiveSettings::new(method);
    settings.photons_per_pass = 12_345;
    settings.initial_radius = 0.012_5;
    settings.alpha = 0.7;
    settings.max_depth = 9;
    settings.rr_depth = 3;
    settings.passes = 1_000_000_007;
    settings.ppm_samples = slots;
    settings.specular_threshold = f32::from_bits(0x3dcc_cccd);
    settings.kernel = caustic::progressive::PhotonKernel::Differential;
    settings.differential_scale = 2.5;
    settings.differential_min_radius = f32::from_bits(0x3a03_126f);
    settings.differential_max_radius = 0.03;
    let meta = CheckpointMeta {
        scene_path: Some("/scenes/ümlaut dir/cornell.xml".to_string()),
        scene_hash: 0xdead_beef_cafe_f00d,
        defines: vec![("res".into(), "16".into()), ("spp".into(), "".into()), ("x=y".into(), "a b".into())],
        integrator: Some(method.name().to_string()),
        settings,
    };
    let n = (w * h * slots) as usize;
    let pppm = method == ProgressiveMethod::Pppm;
    let state = ProgressiveState {
        method,
        width: w,
        height: h,
        slots_per_pixel: slots,
        seed: u64::MAX - 5,
        passes: 4_000_000_000,
        photons_emitted: 1 << 50,
        elapsed_secs: 12.345_678_9,
        radius2: f64::MIN_POSITIVE,
        ld: (0..n).map(|i| [awkward(3 * i), awkward(3 * i + 1), awkward(3 * i + 2)]).collect(),
        tau: if pppm { vec![] } else { (0..n).map(|i| [awkward(i + 1), awkward(i + 2), awkward(i + 3)]).collect() },
        n: if pppm { vec![] } else { (0..n).map(|i| awkward(i + 5)).collect() },
        r2: if pppm { vec![] } else { (0..n).map(|i| awkward(i + 6)).collect() },
        // One entry per pixel where the camera samples are shared (sppm).
        eye: if method != ProgressiveMethod::Sppm {
            vec![]
        } else {
            (0..(w * h) as usize).map(|i| [awkward(i + 7), awkward(i + 8), awkward(i + 9), awkward(i + 10)]).collect()
        },
        eye_photons: if method != ProgressiveMethod::Sppm {
            vec![]
        } else {
            (0..(w * h) as usize)
                .map(|i| [awkward(i + 11), awkward(i + 12), awkward(i + 13), awkward(i + 14)])
                .collect()
        },
    };
    (meta, state)
}

fn bits3(v: &[[f64; 3]]) -> Vec<u64> {
    v.iter().flat_map(|c| c.iter().map(|x| x.to_bits())).collect()
}

fn bits(v: &[f64]) -> Vec<u64> {
    v.iter().map(|x| x.to_bits()).collect()
}

/// Bit-level equality (PartialEq would fail on NaN and accept −0 for +0).
fn assert_identical(a: &ProgressiveState, b: &ProgressiveState) {
    assert_eq!((a.method, a.width, a.height, a.slots_per_pixel), (b.method, b.width, b.height, b.slots_per_pixel));
    assert_eq!((a.seed, a.passes, a.photons_emitted), (b.seed, b.passes, b.photons_emitted));
    assert_eq!(a.elapsed_secs.to_bits(), b.elapsed_secs.to_bits());
    assert_eq!(a.radius2.to_bits(), b.radius2.to_bits());
    assert_eq!(bits3(&a.ld), bits3(&b.ld));
    assert_eq!(bits3(&a.tau), bits3(&b.tau));
    assert_eq!(bits(&a.n), bits(&b.n));
    assert_eq!(bits(&a.r2), bits(&b.r2));
    let bits4 = |v: &[[f64; 4]]| v.iter().flat_map(|c| c.map(f64::to_bits)).collect::<Vec<u64>>();
    assert_eq!(bits4(&a.eye), bits4(&b.eye));
    assert_eq!(bits4(&a.eye_photons), bits4(&b.eye_photons));
}

#[test]
fn round_trip_is_bit_identical_for_every_method() {
    let dir = tmpdir("roundtrip");
    for (method, slots) in [(ProgressiveMethod::Sppm, 1), (ProgressiveMethod::Ppm, 4), (ProgressiveMethod::Pppm, 1)] {
        let (meta, state) = hand_made(method, 7, 5, slots);
        let path = dir.join(format!("{}.ckpt", method.name()));
        checkpoint::write(&path, &meta, &state).unwrap();
        let (meta2, state2) = checkpoint::read(&path).unwrap();
        assert_eq!(meta2, meta);
        assert_eq!(meta2.settings.specular_threshold.to_bits(), meta.settings.specular_threshold.to_bits());
        assert_identical(&state, &state2);
        // Writing again over an existing checkpoint replaces it and leaves no temporary file.
        checkpoint::write(&path, &meta, &state2).unwrap();
        assert_eq!(std::fs::read(&path).unwrap().len(), std::fs::metadata(&path).unwrap().len() as usize);
    }
    let mut meta = hand_made(ProgressiveMethod::Sppm, 1, 1, 1).0;
    meta.scene_path = None;
    meta.integrator = None;
    meta.defines.clear();
    let state = hand_made(ProgressiveMethod::Sppm, 1, 1, 1).1;
    let path = dir.join("builtin.ckpt");
    checkpoint::write(&path, &meta, &state).unwrap();
    assert_eq!(checkpoint::read(&path).unwrap().0, meta);
    let leftovers: Vec<_> = std::fs::read_dir(&dir)
        .unwrap()
        .filter_map(|e| e.ok())
        .filter(|e| e.file_name().to_string_lossy().contains(".tmp"))
        .collect();
    assert!(leftovers.is_empty(), "temporary files left behind: {leftovers:?}");
}

fn written(dir: &Path) -> (PathBuf, Vec<u8>) {
    let (meta, state) = hand_made(ProgressiveMethod::Sppm, 4, 3, 1);
    let path = dir.join("good.ckpt");
    checkpoint::write(&path, &meta, &state).unwrap();
    let bytes = std::fs::read(&path).unwrap();
    (path, bytes)
}

fn read_bytes(dir: &Path, name: &str, bytes: &[u8]) -> Result<(), String> {
    let p = dir.join(name);
    std::fs::write(&p, bytes).unwrap();
    let r = checkpoint::read(&p).map(|_| ());
    if let Err(e) = &r {
        assert!(e.contains(&p.display().to_string()), "error does not name the file: {e}");
    }
    r
}

#[test]
fn truncation_at_any_offset_is_reported_with_the_byte() {
    let dir = tmpdir("truncate");
    let (_, bytes) = written(&dir);
    let mut offsets: Vec<usize> = vec![0, 1, 7, 8, 11, 12, 19, 20, 21, 40, 100, bytes.len() / 2, bytes.len() - 9];
    offsets.push(bytes.len() - 8);
    offsets.push(bytes.len() - 1);
    for cut in offsets {
        let e = read_bytes(&dir, "cut.ckpt", &bytes[..cut]).unwrap_err();
        assert!(e.contains(&format!("truncated at byte {cut}")), "cut at {cut}: {e}");
    }
}

#[test]
fn a_flipped_byte_anywhere_is_refused() {
    let dir = tmpdir("flip");
    let (_, bytes) = written(&dir);
    for at in (0..bytes.len()).step_by(3).chain([bytes.len() - 1]) {
        let mut bad = bytes.clone();
        bad[at] ^= 0x10;
        let e = read_bytes(&dir, "flip.ckpt", &bad).unwrap_err();
        // The header (magic, version, length) has its own messages; past it, the checksum.
        let expected = match at {
            0..=7 => "bad magic",
            8..=11 => "unsupported checkpoint version",
            12..=19 => "header says",
            _ => "checksum mismatch",
        };
        assert!(e.contains(expected), "byte {at}: expected '{expected}', got: {e}");
    }
}

#[test]
fn wrong_magic_and_wrong_version_are_named() {
    let dir = tmpdir("magic");
    let (_, bytes) = written(&dir);
    let e = read_bytes(&dir, "image.ckpt", b"PF\n16 16\n-1.0\n").unwrap_err();
    assert!(e.contains("not a caustic checkpoint (bad magic"), "{e}");
    let mut v2 = bytes.clone();
    v2[8..12].copy_from_slice(&(CHECKPOINT_VERSION + 1).to_le_bytes());
    let e = read_bytes(&dir, "v2.ckpt", &v2).unwrap_err();
    assert!(e.contains(&format!("unsupported checkpoint version {}", CHECKPOINT_VERSION + 1)), "{e}");
    let e = checkpoint::read(&dir.join("missing.ckpt")).unwrap_err();
    assert!(e.contains("missing.ckpt") && e.contains("cannot read checkpoint"), "{e}");
}

#[test]
fn arrays_inconsistent_with_the_resolution_are_refused() {
    let dir = tmpdir("lengths");
    let (meta, good) = hand_made(ProgressiveMethod::Sppm, 4, 3, 1);
    type Damage = fn(&mut ProgressiveState);
    let cases: [(&str, Damage); 6] = [
        ("ld has 11 entries", |s| {
            s.ld.pop();
        }),
        ("eye has 11 entries", |s| {
            s.eye.pop();
        }),
        ("eye_photons has 13 entries", |s| s.eye_photons.push([0.0; 4])),
        ("tau has 13 entries", |s| s.tau.push([0.0; 3])),
        ("r2 has 6 entries", |s| s.r2.truncate(6)),
        ("ld has 12 entries, inconsistent with width · height · slots = 24", |s| s.slots_per_pixel = 2),
    ];
    for (expected, damage) in cases {
        let mut state = good.clone();
        damage(&mut state);
        let path = dir.join("bad.ckpt");
        checkpoint::write(&path, &meta, &state).unwrap();
        let e = checkpoint::read(&path).unwrap_err();
        assert!(e.contains(expected) && e.contains("bad.ckpt"), "expected '{expected}': {e}");
    }
    // pppm keeps only ld; empty tau/n/r2 are consistent.
    let (meta, state) = hand_made(ProgressiveMethod::Pppm, 4, 3, 1);
    let path = dir.join("pppm.ckpt");
    checkpoint::write(&path, &meta, &state).unwrap();
    assert!(checkpoint::read(&path).is_ok());
}
