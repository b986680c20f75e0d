//! Checkpoint files: a progressive render's full state plus what is needed to rebuild the job
//! (scene file, defines, settings), written atomically.
//!
//! Format (version 7: version 6 and the shared photon film `eye_photons`; version 6: version 5 and the camera samples' shared film `eye`; version 5: version 4 and the photon kernel: `kernel` u8 (0 constant, 1 differential), `differential_scale`, `differential_min_radius`, `differential_max_radius` (f32); version 4: version 3 and the `estimate` byte; version 3: version 2 and `footprint_scale`; version 2: version 1 and the `hide_emitters` byte), every number little-endian, floats as raw IEEE bits so that a resume
//! continues from exactly the same numbers:
//!
//! | bytes | content |
//! |---|---|
//! | 8 | magic `CAUSTCKP` |
//! | 4 | version (u32) |
//! | 8 | total file length in bytes, checksum included (u64) |
//! | … | meta: scene path (option string), scene hash (u64), defines (u32 count, string pairs), integrator override (option string), settings (method u8, photons_per_pass u64, initial_radius f32, alpha f32, max_depth i32, rr_depth i32, passes i64, ppm_samples u32, eye_samples u32, specular_threshold f32, hide_emitters u8, footprint_scale f32, estimate u8: 0 gather, 1 splat, kernel u8, differential_scale f32, differential_min_radius f32, differential_max_radius f32) |
//! | … | state: method u8, width u32, height u32, slots_per_pixel u32, seed u64, passes u32, photons_emitted u64, elapsed_secs f64, radius2 f64, then `ld`, `tau` (u64 count, count × 3 f64), `n`, `r2` (u64 count, count f64), `eye`, `eye_photons` (u64 count, count × 4 f64) |
//! | 8 | FNV-1a 64 of every byte before it |
//!
//! Strings are a u32 byte count and UTF-8 bytes; an option is a u8 (0 none, 1 some) and the
//! value. `ld` has `width · height · slots_per_pixel` entries; `tau`, `n` and `r2` as many or
//! none (pppm keeps only `ld`); `eye` `width · height` or none (checkpoints before version 6
//! have none: such a render goes on with each pixel's camera samples kept in it, as it began);
//! `eye_photons` as many as `eye` or none (version 6 has none: such a render goes on with each
//! pixel's photons kept in it, as it began).

use super::engine::ProgressiveState;
use super::{PhotonEstimate, PhotonKernel, ProgressiveMethod, ProgressiveSettings};
use std::io::Write;
use std::path::{Path, PathBuf};

pub const CHECKPOINT_VERSION: u32 = 7;

const MAGIC: &[u8; 8] = b"CAUSTCKP";
/// Magic, version and total length.
const HEADER_LEN: usize = 8 + 4 + 8;
const CHECKSUM_LEN: usize = 8;

/// How to rebuild the job a checkpoint belongs to.
#[derive(Clone, Debug, PartialEq)]
pub struct CheckpointMeta {
    /// The scene file (absolute path), or `None` for the built-in default scene.
    pub scene_path: Option<String>,
    /// FNV-1a 64 of the scene file's bytes (resume refuses a changed scene).
    pub scene_hash: u64,
    /// `-D name=value` pairs, in order.
    pub defines: Vec<(String, String)>,
    /// `--integrator` override, if any.
    pub integrator: Option<String>,
    pub settings: ProgressiveSettings,
}

const FNV_OFFSET: u64 = 0xcbf2_9ce4_8422_2325;
const FNV_PRIME: u64 = 0x0000_0100_0000_01b3;

/// FNV-1a 64 (Fowler, Noll, Vo) of `bytes`; the checkpoint checksum and the scene hash.
pub fn fnv1a64(bytes: &[u8]) -> u64 {
    fnv1a64_update(FNV_OFFSET, bytes)
}

fn fnv1a64_update(mut hash: u64, bytes: &[u8]) -> u64 {
    for &b in bytes {
        hash ^= b as u64;
        hash = hash.wrapping_mul(FNV_PRIME);
    }
    hash
}

/// Where the encoder's bytes go: a counter (to size the file), the hashing file writer, or a
/// vector (the pass checkpoints of [`crate::passes`]).
pub(crate) trait Sink {
    fn put(&mut self, bytes: &[u8]) -> std::io::Result<()>;
}

impl Sink for Vec<u8> {
    fn put(&mut self, bytes: &[u8]) -> std::io::Result<()> {
        self.extend_from_slice(bytes);
        Ok(())
    }
}

struct Counter(u64);

impl Sink for Counter {
    fn put(&mut self, bytes: &[u8]) -> std::io::Result<()> {
        self.0 += bytes.len() as u64;
        Ok(())
    }
}

struct HashingWriter<W: Write> {
    inner: W,
    hash: u64,
}

impl<W: Write> Sink for HashingWriter<W> {
    fn put(&mut self, bytes: &[u8]) -> std::io::Result<()> {
        self.hash = fnv1a64_update(self.hash, bytes);
        self.inner.write_all(bytes)
    }
}

fn method_code(m: ProgressiveMethod) -> u8 {
    match m {
        ProgressiveMethod::Ppm => 0,
        ProgressiveMethod::Sppm => 1,
        ProgressiveMethod::Pppm => 2,
    }
}

fn method_from_code(c: u8) -> Option<ProgressiveMethod> {
    match c {
        0 => Some(ProgressiveMethod::Ppm),
        1 => Some(ProgressiveMethod::Sppm),
        2 => Some(ProgressiveMethod::Pppm),
        _ => None,
    }
}

pub(crate) fn put_str(s: &mut impl Sink, v: &str) -> std::io::Result<()> {
    let len = u32::try_from(v.len())
        .map_err(|_| std::io::Error::new(std::io::ErrorKind::InvalidInput, "string longer than 4 GiB"))?;
    s.put(&len.to_le_bytes())?;
    s.put(v.as_bytes())
}

pub(crate) fn put_opt_str(s: &mut impl Sink, v: Option<&str>) -> std::io::Result<()> {
    match v {
        None => s.put(&[0]),
        Some(v) => {
            s.put(&[1])?;
            put_str(s, v)
        }
    }
}

/// Everything but the checksum; `total_len` is the length of the whole file.
fn encode(s: &mut impl Sink, meta: &CheckpointMeta, st: &ProgressiveState, total_len: u64) -> std::io::Result<()> {
    s.put(MAGIC)?;
    s.put(&CHECKPOINT_VERSION.to_le_bytes())?;
    s.put(&total_len.to_le_bytes())?;

    put_opt_str(s, meta.scene_path.as_deref())?;
    s.put(&meta.scene_hash.to_le_bytes())?;
    let count = u32::try_from(meta.defines.len())
        .map_err(|_| std::io::Error::new(std::io::ErrorKind::InvalidInput, "too many defines"))?;
    s.put(&count.to_le_bytes())?;
    for (k, v) in &meta.defines {
        put_str(s, k)?;
        put_str(s, v)?;
    }
    put_opt_str(s, meta.integrator.as_deref())?;
    let p = &meta.settings;
    s.put(&[method_code(p.method)])?;
    s.put(&(p.photons_per_pass as u64).to_le_bytes())?;
    s.put(&p.initial_radius.to_bits().to_le_bytes())?;
    s.put(&p.alpha.to_bits().to_le_bytes())?;
    s.put(&p.max_depth.to_le_bytes())?;
    s.put(&p.rr_depth.to_le_bytes())?;
    s.put(&p.passes.to_le_bytes())?;
    s.put(&p.ppm_samples.to_le_bytes())?;
    s.put(&p.eye_samples.to_le_bytes())?;
    s.put(&p.specular_threshold.to_bits().to_le_bytes())?;
    s.put(&[p.hide_emitters as u8])?;
    s.put(&p.footprint_scale.to_bits().to_le_bytes())?;
    s.put(&[(p.estimate == PhotonEstimate::Splat) as u8])?;
    s.put(&[(p.kernel == PhotonKernel::Differential) as u8])?;
    for v in [p.differential_scale, p.differential_min_radius, p.differential_max_radius] {
        s.put(&v.to_bits().to_le_bytes())?;
    }

    s.put(&[method_code(st.method)])?;
    s.put(&st.width.to_le_bytes())?;
    s.put(&st.height.to_le_bytes())?;
    s.put(&st.slots_per_pixel.to_le_bytes())?;
    s.put(&st.seed.to_le_bytes())?;
    s.put(&st.passes.to_le_bytes())?;
    s.put(&st.photons_emitted.to_le_bytes())?;
    s.put(&st.elapsed_secs.to_bits().to_le_bytes())?;
    s.put(&st.radius2.to_bits().to_le_bytes())?;
    for arr in [&st.ld, &st.tau] {
        s.put(&(arr.len() as u64).to_le_bytes())?;
        for v in arr.iter() {
            for c in v {
                s.put(&c.to_bits().to_le_bytes())?;
            }
        }
    }
    for arr in [&st.n, &st.r2] {
        s.put(&(arr.len() as u64).to_le_bytes())?;
        for v in arr.iter() {
            s.put(&v.to_bits().to_le_bytes())?;
        }
    }
    for film in [&st.eye, &st.eye_photons] {
        s.put(&(film.len() as u64).to_le_bytes())?;
        for v in film.iter() {
            for c in v {
                s.put(&c.to_bits().to_le_bytes())?;
            }
        }
    }
    Ok(())
}

/// The temporary sibling a checkpoint is written to before the rename.
fn temp_path(path: &Path) -> PathBuf {
    let name = path.file_name().and_then(|n| n.to_str()).unwrap_or("checkpoint");
    path.with_file_name(format!(".{name}.tmp{}", std::process::id()))
}

fn named(path: &Path, e: std::io::Error) -> std::io::Error {
    std::io::Error::new(e.kind(), format!("{}: {e}", path.display()))
}

/// Writes `meta` and `state` to `path` atomically (temporary file in the same directory,
/// fsync, rename): a crash leaves either the previous checkpoint or the new one.
pub fn write(path: &Path, meta: &CheckpointMeta, state: &ProgressiveState) -> std::io::Result<()> {
    let mut counter = Counter(0);
    encode(&mut counter, meta, state, 0)?;
    let total_len = counter.0 + CHECKSUM_LEN as u64;

    let tmp = temp_path(path);
    let result = (|| -> std::io::Result<()> {
        let file = std::fs::File::create(&tmp)?;
        let mut w = HashingWriter { inner: std::io::BufWriter::with_capacity(1 << 16, file), hash: FNV_OFFSET };
        encode(&mut w, meta, state, total_len)?;
        let checksum = w.hash;
        let mut buf = w.inner;
        buf.write_all(&checksum.to_le_bytes())?;
        let file = buf.into_inner().map_err(|e| e.into_error())?;
        file.sync_all()?;
        drop(file);
        std::fs::rename(&tmp, path)
    })();
    finish_atomic(path, &tmp, result)
}

/// Writes `bytes` to `path` atomically (temporary sibling, fsync, rename), as [`write`].
pub fn write_bytes_atomic(path: &Path, bytes: &[u8]) -> std::io::Result<()> {
    let tmp = temp_path(path);
    let result = (|| -> std::io::Result<()> {
        let mut file = std::fs::File::create(&tmp)?;
        file.write_all(bytes)?;
        file.sync_all()?;
        drop(file);
        std::fs::rename(&tmp, path)
    })();
    finish_atomic(path, &tmp, result)
}

/// After the rename (or its failure): removes the temporary file on error, and makes the
/// rename itself durable (best effort: not every platform can open a directory).
fn finish_atomic(path: &Path, tmp: &Path, result: std::io::Result<()>) -> std::io::Result<()> {
    if let Err(e) = result {
        let _ = std::fs::remove_file(tmp);
        return Err(named(path, e));
    }
    #[cfg(unix)]
    if let Some(dir) = path.parent() {
        let dir = if dir.as_os_str().is_empty() { Path::new(".") } else { dir };
        if let Ok(d) = std::fs::File::open(dir) {
            let _ = d.sync_all();
        }
    }
    Ok(())
}

/// A cursor over verified bytes; running out names the byte and the field. `source` names
/// the file (or buffer) in messages. Shared with the pass buffers of [`crate::passes`].
pub(crate) struct Reader<'a> {
    bytes: &'a [u8],
    pos: usize,
    source: String,
}

impl<'a> Reader<'a> {
    pub(crate) fn new(bytes: &'a [u8], pos: usize, source: impl std::fmt::Display) -> Reader<'a> {
        Reader { bytes, pos, source: source.to_string() }
    }

    /// Bytes not read yet.
    pub(crate) fn remaining(&self) -> usize {
        self.bytes.len() - self.pos
    }

    pub(crate) fn take(&mut self, n: usize, what: &str) -> Result<&'a [u8], String> {
        if self.bytes.len() - self.pos < n {
            return Err(format!(
                "{}: truncated at byte {} (reading {what}: {n} bytes needed)",
                self.source,
                self.bytes.len()
            ));
        }
        let s = &self.bytes[self.pos..self.pos + n];
        self.pos += n;
        Ok(s)
    }

    pub(crate) fn array<const N: usize>(&mut self, what: &str) -> Result<[u8; N], String> {
        let s = self.take(N, what)?;
        let mut a = [0u8; N];
        a.copy_from_slice(s);
        Ok(a)
    }

    pub(crate) fn u8(&mut self, what: &str) -> Result<u8, String> {
        Ok(self.array::<1>(what)?[0])
    }
    pub(crate) fn u32(&mut self, what: &str) -> Result<u32, String> {
        Ok(u32::from_le_bytes(self.array(what)?))
    }
    pub(crate) fn i32(&mut self, what: &str) -> Result<i32, String> {
        Ok(i32::from_le_bytes(self.array(what)?))
    }
    pub(crate) fn u64(&mut self, what: &str) -> Result<u64, String> {
        Ok(u64::from_le_bytes(self.array(what)?))
    }
    pub(crate) fn i64(&mut self, what: &str) -> Result<i64, String> {
        Ok(i64::from_le_bytes(self.array(what)?))
    }
    pub(crate) fn f32(&mut self, what: &str) -> Result<f32, String> {
        Ok(f32::from_bits(self.u32(what)?))
    }
    pub(crate) fn f64(&mut self, what: &str) -> Result<f64, String> {
        Ok(f64::from_bits(self.u64(what)?))
    }

    pub(crate) fn string(&mut self, what: &str) -> Result<String, String> {
        let len = self.u32(what)? as usize;
        let s = self.take(len, what)?;
        String::from_utf8(s.to_vec()).map_err(|_| format!("{}: {what} is not valid UTF-8", self.source))
    }

    pub(crate) fn opt_string(&mut self, what: &str) -> Result<Option<String>, String> {
        match self.u8(what)? {
            0 => Ok(None),
            1 => Ok(Some(self.string(what)?)),
            t => Err(format!("{}: {what}: invalid option tag {t}", self.source)),
        }
    }

    fn method(&mut self, what: &str) -> Result<ProgressiveMethod, String> {
        let c = self.u8(what)?;
        method_from_code(c).ok_or_else(|| format!("{}: {what}: unknown method code {c}", self.source))
    }

    /// An array's entry count, checked against the expected count and the bytes left.
    fn count(&mut self, what: &str, expected: u64, may_be_empty: bool, entry_bytes: usize) -> Result<usize, String> {
        let n = self.u64(what)?;
        if n != expected && !(may_be_empty && n == 0) {
            return Err(format!(
                "{}: {what} has {n} entries, inconsistent with width · height · slots = {expected}",
                self.source
            ));
        }
        let bytes = (n as u128) * entry_bytes as u128;
        if bytes > (self.bytes.len() - self.pos) as u128 {
            return Err(format!(
                "{}: checkpoint truncated at byte {} ({what}: {n} entries need {bytes} bytes)",
                self.source,
                self.bytes.len()
            ));
        }
        Ok(n as usize)
    }

    fn colors(&mut self, what: &str, expected: u64, may_be_empty: bool) -> Result<Vec<[f64; 3]>, String> {
        let n = self.count(what, expected, may_be_empty, 24)?;
        let mut v = Vec::with_capacity(n);
        for _ in 0..n {
            v.push([self.f64(what)?, self.f64(what)?, self.f64(what)?]);
        }
        Ok(v)
    }

    fn quads(&mut self, what: &str, expected: u64) -> Result<Vec<[f64; 4]>, String> {
        let n = self.count(what, expected, true, 32)?;
        let mut v = Vec::with_capacity(n);
        for _ in 0..n {
            v.push([self.f64(what)?, self.f64(what)?, self.f64(what)?, self.f64(what)?]);
        }
        Ok(v)
    }

    fn scalars(&mut self, what: &str, expected: u64) -> Result<Vec<f64>, String> {
        let n = self.count(what, expected, true, 8)?;
        let mut v = Vec::with_capacity(n);
        for _ in 0..n {
            v.push(self.f64(what)?);
        }
        Ok(v)
    }
}

/// Reads a checkpoint; errors name the file and what is wrong (bad magic, unsupported version,
/// truncation at byte N, checksum mismatch, array lengths inconsistent with the resolution).
pub fn read(path: &Path) -> Result<(CheckpointMeta, ProgressiveState), String> {
    let bytes = std::fs::read(path).map_err(|e| format!("{}: cannot read checkpoint: {e}", path.display()))?;
    decode(&bytes, path)
}

/// Parses checkpoint bytes (`path` only names the file in errors).
pub fn decode(bytes: &[u8], path: &Path) -> Result<(CheckpointMeta, ProgressiveState), String> {
    let file = path.display();
    let magic_len = bytes.len().min(MAGIC.len());
    if bytes[..magic_len] != MAGIC[..magic_len] {
        return Err(format!("{file}: not a caustic checkpoint (bad magic; expected \"CAUSTCKP\")"));
    }
    if bytes.len() < HEADER_LEN {
        return Err(format!(
            "{file}: checkpoint truncated at byte {} (the header has {HEADER_LEN} bytes)",
            bytes.len()
        ));
    }
    let mut r = Reader::new(bytes, MAGIC.len(), path.display());
    let version = r.u32("version")?;
    // Version 1 is version 2 without the hide_emitters byte (it was always off then), version
    // 2 is version 3 without footprint_scale (always 0 then), version 3 is version 4 without
    // the estimate byte (always gather then), version 4 is version 5 without the kernel
    // (always constant then), version 5 is version 6 without the shared film `eye` (none
    // then: each pixel's camera samples stayed in it), version 6 is version 7 without
    // `eye_photons` (none then: each pixel's photons stayed in it).
    if !(1..=CHECKPOINT_VERSION).contains(&version) {
        return Err(format!(
            "{file}: unsupported checkpoint version {version} (this caustic reads versions 1 to {CHECKPOINT_VERSION})"
        ));
    }
    let total_len = r.u64("file length")?;
    if (bytes.len() as u64) < total_len {
        return Err(format!(
            "{file}: checkpoint truncated at byte {} (the header says {total_len} bytes)",
            bytes.len()
        ));
    }
    if (bytes.len() as u64) > total_len || total_len < (HEADER_LEN + CHECKSUM_LEN) as u64 {
        return Err(format!(
            "{file}: checkpoint is {} bytes but its header says {total_len}: corrupted or not written by caustic",
            bytes.len()
        ));
    }
    let body_end = bytes.len() - CHECKSUM_LEN;
    let mut stored = [0u8; 8];
    stored.copy_from_slice(&bytes[body_end..]);
    let stored = u64::from_le_bytes(stored);
    let computed = fnv1a64(&bytes[..body_end]);
    if stored != computed {
        return Err(format!(
            "{file}: checkpoint checksum mismatch (stored {stored:016x}, computed {computed:016x}): the file is corrupted"
        ));
    }

    let mut r = Reader::new(&bytes[..body_end], HEADER_LEN, path.display());
    let scene_path = r.opt_string("scene path")?;
    let scene_hash = r.u64("scene hash")?;
    let count = r.u32("define count")?;
    let mut defines = Vec::new();
    for _ in 0..count {
        let k = r.string("define name")?;
        let v = r.string("define value")?;
        defines.push((k, v));
    }
    let integrator = r.opt_string("integrator override")?;
    let settings_method = r.method("settings method")?;
    let d = ProgressiveSettings::new(settings_method);
    let settings = ProgressiveSettings {
        method: settings_method,
        photons_per_pass: usize::try_from(r.u64("photons_per_pass")?)
            .map_err(|_| format!("{file}: photons_per_pass does not fit this machine's usize"))?,
        initial_radius: r.f32("initial_radius")?,
        alpha: r.f32("alpha")?,
        max_depth: r.i32("max_depth")?,
        rr_depth: r.i32("rr_depth")?,
        passes: r.i64("passes")?,
        ppm_samples: r.u32("ppm_samples")?,
        eye_samples: r.u32("eye_samples")?,
        specular_threshold: r.f32("specular_threshold")?,
        hide_emitters: version >= 2 && r.u8("hide_emitters")? != 0,
        footprint_scale: if version >= 3 { r.f32("footprint_scale")? } else { 0.0 },
        estimate: match if version >= 4 { r.u8("estimate")? } else { 0 } {
            0 => PhotonEstimate::Gather,
            1 => PhotonEstimate::Splat,
            v => return Err(format!("{file}: unknown estimate code {v} (expected 0 gather or 1 splat)")),
        },
        kernel: match if version >= 5 { r.u8("kernel")? } else { 0 } {
            0 => PhotonKernel::Constant,
            1 => PhotonKernel::Differential,
            v => return Err(format!("{file}: unknown kernel code {v} (expected 0 constant or 1 differential)")),
        },
        differential_scale: if version >= 5 { r.f32("differential_scale")? } else { d.differential_scale },
        differential_min_radius: if version >= 5 {
            r.f32("differential_min_radius")?
        } else {
            d.differential_min_radius
        },
        differential_max_radius: if version >= 5 {
            r.f32("differential_max_radius")?
        } else {
            d.differential_max_radius
        },
    };

    let method = r.method("state method")?;
    if method != settings.method {
        return Err(format!(
            "{file}: the state is for '{}' but the settings are for '{}'",
            method.name(),
            settings.method.name()
        ));
    }
    let width = r.u32("width")?;
    let height = r.u32("height")?;
    let slots_per_pixel = r.u32("slots_per_pixel")?;
    if width == 0 || height == 0 || slots_per_pixel == 0 {
        return Err(format!(
            "{file}: width {width}, height {height}, slots per pixel {slots_per_pixel}: each must be at least 1"
        ));
    }
    let expected = width as u64 * height as u64 * slots_per_pixel as u64;
    let seed = r.u64("seed")?;
    let passes = r.u32("passes")?;
    let photons_emitted = r.u64("photons_emitted")?;
    let elapsed_secs = r.f64("elapsed_secs")?;
    let radius2 = r.f64("radius2")?;
    let ld = r.colors("ld", expected, false)?;
    let tau = r.colors("tau", expected, true)?;
    let n = r.scalars("n", expected)?;
    let r2 = r.scalars("r2", expected)?;
    let eye = if version >= 6 { r.quads("eye", width as u64 * height as u64)? } else { Vec::new() };
    let eye_photons = if version >= 7 { r.quads("eye_photons", width as u64 * height as u64)? } else { Vec::new() };
    if r.pos != body_end {
        return Err(format!("{file}: {} unexpected bytes after the state", body_end - r.pos));
    }
    let meta = CheckpointMeta { scene_path, scene_hash, defines, integrator, settings };
    let state = ProgressiveState {
        method,
        width,
        height,
        slots_per_pixel,
        seed,
        passes,
        photons_emitted,
        elapsed_secs,
        radius2,
        ld,
        tau,
        n,
        r2,
        eye,
        eye_photons,
    };
    Ok((meta, state))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fnv1a64_matches_the_published_test_vectors() {
        // From the FNV reference test suite (Noll, "FNV hash", test vectors for FNV-1a 64).
        assert_eq!(fnv1a64(b""), 0xcbf2_9ce4_8422_2325);
        assert_eq!(fnv1a64(b"a"), 0xaf63_dc4c_8601_ec8c);
        assert_eq!(fnv1a64(b"foobar"), 0x8594_4171_f739_67e8);
    }

    #[test]
    fn method_codes_round_trip() {
        for m in [ProgressiveMethod::Ppm, ProgressiveMethod::Sppm, ProgressiveMethod::Pppm] {
            assert_eq!(method_from_code(method_code(m)), Some(m));
        }
        assert_eq!(method_from_code(3), None);
    }

    #[test]
    fn the_counted_length_is_the_written_length() {
        let meta = CheckpointMeta {
            scene_path: Some("/x/é.xml".into()),
            scene_hash: 7,
            defines: vec![("res".into(), "16".into())],
            integrator: None,
            settings: ProgressiveSettings::new(ProgressiveMethod::Pppm),
        };
        let state = ProgressiveState {
            method: ProgressiveMethod::Pppm,
            width: 2,
            height: 1,
            slots_per_pixel: 1,
            seed: 1,
            passes: 3,
            photons_emitted: 10,
            elapsed_secs: 0.5,
            radius2: 0.25,
            ld: vec![[1.0, 2.0, 3.0]; 2],
            tau: vec![],
            n: vec![],
            r2: vec![],
            eye: vec![[0.5, 1.5, 2.5, 4.0]; 2],
            eye_photons: vec![[0.25, 0.5, 0.75, 2.0]; 2],
        };
        let mut c = Counter(0);
        encode(&mut c, &meta, &state, 0).unwrap();
        let mut w = HashingWriter { inner: Vec::new(), hash: FNV_OFFSET };
        encode(&mut w, &meta, &state, c.0 + 8).unwrap();
        assert_eq!(w.inner.len() as u64, c.0);
        let mut bytes = w.inner;
        bytes.extend_from_slice(&w.hash.to_le_bytes());
        let (m2, s2) = decode(&bytes, Path::new("mem")).unwrap();
        assert_eq!(m2, meta);
        assert_eq!(s2, state);
    }
}
