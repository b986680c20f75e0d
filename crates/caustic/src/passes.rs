//! Passes as units of work: pass `i` of an estimator rendered anywhere, into an accumulation
//! buffer that merges with the buffers of other passes. Merging the buffers of passes
//! `0..N` gives the estimate of one process that rendered those N passes.
//!
//! What a pass is, per integrator (all keyed on the scene's seed and the **global** pass
//! index, never on which process renders it):
//! * `path`, `photonmapper` — one sample per pixel with sample index `i` (the sampler stream
//!   (seed, 0, pixel, i)); the photon mapper's maps are built from the seed by every process
//!   that renders its passes (identical maps). The buffer holds the film's (Σ w·L, Σ w).
//! * `pppm` — probabilistic progressive photon mapping (Knaus & Zwicker 2011): pass `i`
//!   traces its own photons and eye rays with the radius r²_i of the recurrence
//!   r²_{i+1} = r²_i (i + α)/(i + 1) computed from the initial radius
//!   ([`crate::progressive::ProgressiveRenderer::pppm_starting_at`]); the buffer holds (Σ L_i, passes).
//! * the bidirectional family (`lighttracer`, `bdpt`, `vcm`, `bpm`, `vcm:ppm`) — iteration
//!   `i` with its merge radius r_1 · i^((α−1)/2) ([`crate::integrator::vcm::BidirRenderer::start_at`]); the buffer
//!   holds (Σ iteration images, iterations).
//!
//! `ppm` and `sppm` are not pass-independent (each pass updates per-pixel statistics left by
//! the previous one) and are refused with a message that points to `pppm`.
//!
//! **Exactness.** Buffers are f64 sums (the film's tile blocks are f64 too), so merging
//! batches in any order equals the one-process render of the same passes up to f64
//! summation order: relative differences of order 1e-15 per pixel, which the f32 image
//! almost never shows (tests/passes.rs bounds them by 1e-9). [`PassBuffer::merge`] refuses
//! overlapping pass ranges, so no pass is ever counted twice.

use crate::math::Color;
use crate::progressive::checkpoint::{self, put_opt_str, put_str, Reader, Sink};

/// An accumulation buffer of some passes of one estimator.
#[derive(Clone, Debug, PartialEq)]
pub struct PassBuffer {
    /// The integrator's name ([`crate::integrator::IntegratorSettings::name`]): buffers of different estimators
    /// do not merge.
    pub integrator: String,
    pub seed: u64,
    pub width: u32,
    pub height: u32,
    /// The passes held: sorted, disjoint, non-empty half-open ranges of global pass indices.
    pub ranges: Vec<(u32, u32)>,
    /// (Σ w·r, Σ w·g, Σ w·b, Σ w) per pixel, row-major from the top-left.
    pub data: Vec<[f64; 4]>,
    /// Samples whose radiance was NaN, infinite or negative (replaced by black).
    pub invalid_samples: u64,
    /// Render seconds summed over the passes (over processes, once merged).
    pub render_secs: f64,
    /// The extra channels' names (the AOVs of `moment` and `aov`; empty for the others) and
    /// their weighted sums, `channel_names.len()` values per pixel in the order of `data`
    /// ([`crate::film::ChannelFilm`]'s layout); developed with `data`'s weights.
    pub channel_names: Vec<String>,
    pub channel_sums: Vec<f64>,
    /// A batch cut short by a time budget or a stop request: the global index of its first
    /// pass and the sums of the tiles it finished ([`crate::estimator::Estimator::partial_sums`]).
    /// The image includes it; the encoding ([`PassBuffer::to_bytes`], so checkpoints) leaves it
    /// out, since it belongs to no complete pass: a resumed render renders that pass whole.
    pub partial: Option<(u32, Vec<[f64; 4]>)>,
}

/// Per-pixel variance of a render's estimate from independent batches of its passes (the
/// method of batch means): each batch i gives a pixel estimate v_i with weight W_i (its Σ w:
/// samples, or iterations), the render's estimate is v̄ = Σ W_i v_i / W, and with
/// Var(v_i) ≈ σ²/W_i the variance of v̄ is estimated by Σ W_i (v_i − v̄)² / ((B − 1) W) over
/// the B batches that reached the pixel. Batches must be statistically independent: passes of
/// `path` and the bidirectional family are; `pppm`'s passes are too (each traces its own
/// photons); `ppm`/`sppm` passes are not (each updates the statistics the previous one left),
/// and the photon mapper's passes share its maps and irradiance cache, so for it this is the
/// variance of the camera sampling given the maps. Within a pass, samples of the photon mapper
/// share those too — which is why the unit is a batch of passes, not a sample.
#[derive(Clone, Debug, Default)]
pub struct BatchVariance {
    /// Per pixel: W, Σ W_i v_i (rgb), Σ W_i v_i² (rgb).
    sums: Vec<[f64; 7]>,
    /// Per pixel: batches with W_i > 0.
    batches: Vec<u32>,
}

impl BatchVariance {
    pub fn new(pixels: usize) -> BatchVariance {
        BatchVariance { sums: vec![[0.0; 7]; pixels], batches: vec![0; pixels] }
    }

    /// Adds one batch: (Σ w·r, Σ w·g, Σ w·b, Σ w) per pixel, as [`PassBuffer::data`] holds it.
    pub fn add_batch(&mut self, data: &[[f64; 4]]) {
        for ((s, b), d) in self.sums.iter_mut().zip(&mut self.batches).zip(data) {
            let w = d[3];
            if !(w > 0.0) || !w.is_finite() {
                continue;
            }
            let v = [d[0] / w, d[1] / w, d[2] / w];
            if !v.iter().all(|x| x.is_finite()) {
                continue;
            }
            s[0] += w;
            for c in 0..3 {
                s[1 + c] += w * v[c];
                s[4 + c] += w * v[c] * v[c];
            }
            *b += 1;
        }
    }

    /// Adds one batch given as an image of equal weight in every pixel.
    pub fn add_image(&mut self, image: &[Color], weight: f64) {
        let data: Vec<[f64; 4]> =
            image.iter().map(|c| [c.r as f64 * weight, c.g as f64 * weight, c.b as f64 * weight, weight]).collect();
        self.add_batch(&data);
    }

    /// The fewest batches any pixel received.
    pub fn min_batches(&self) -> u32 {
        self.batches.iter().copied().min().unwrap_or(0)
    }

    /// Variance of the estimate per pixel and channel (0 where fewer than two batches).
    pub fn variance_of_mean(&self) -> Vec<Color> {
        self.sums
            .iter()
            .zip(&self.batches)
            .map(|(s, &b)| {
                if b < 2 || !(s[0] > 0.0) {
                    return Color::BLACK;
                }
                let w = s[0];
                let v = |c: usize| {
                    let mean = s[1 + c] / w;
                    (((s[4 + c] - w * mean * mean) / ((b - 1) as f64 * w)).max(0.0)) as f32
                };
                Color::new(v(0), v(1), v(2)).sanitized()
            })
            .collect()
    }
}

/// Magic and version of [`PassBuffer::to_bytes`].
const MAGIC: &[u8; 8] = b"CPASSBF1";

impl PassBuffer {
    /// A buffer holding no pass.
    pub fn empty(integrator: &str, seed: u64, width: u32, height: u32) -> PassBuffer {
        PassBuffer {
            integrator: integrator.to_string(),
            seed,
            width,
            height,
            ranges: Vec::new(),
            data: vec![[0.0; 4]; width as usize * height as usize],
            invalid_samples: 0,
            render_secs: 0.0,
            channel_names: Vec::new(),
            channel_sums: Vec::new(),
            partial: None,
        }
    }

    /// The buffer of the passes `first ..` that the estimator `e` rendered in `render_secs`:
    /// its sums, extra channels and invalid-sample count (empty when it rendered none).
    pub fn of_estimator(
        integrator: &str,
        seed: u64,
        (width, height): (u32, u32),
        first: u32,
        e: &dyn crate::estimator::Estimator,
        render_secs: f64,
    ) -> PassBuffer {
        let mut b = PassBuffer::empty(integrator, seed, width, height);
        if e.passes_done() > 0 {
            b.ranges.push((first, first + e.passes_done()));
            b.data = e.sums();
            b.channel_names = e.channel_names();
            b.channel_sums = e.channel_sums();
        }
        b.partial = e.partial_sums().map(|p| (first + e.passes_done(), p));
        b.invalid_samples = e.invalid_samples();
        b.render_secs = render_secs;
        b
    }

    /// The extra channels developed (each sum over the pixel's weight), empty without.
    pub fn channels(&self) -> Vec<crate::film::Channel> {
        if self.channel_names.is_empty() {
            return Vec::new();
        }
        let film = crate::film::ChannelFilm {
            width: self.width,
            height: self.height,
            names: self.channel_names.clone(),
            data: self.channel_sums.clone(),
        };
        crate::film::develop_channels(&film, &self.data)
    }

    /// Number of passes held.
    pub fn passes(&self) -> u64 {
        self.ranges.iter().map(|&(a, b)| (b - a) as u64).sum()
    }

    /// Adds another buffer's passes. Refused (and `self` left unchanged) when the buffers
    /// belong to different renders (integrator, seed, size) or share a pass.
    pub fn merge(&mut self, other: &PassBuffer) -> Result<(), String> {
        if other.integrator != self.integrator || other.seed != self.seed {
            return Err(format!(
                "cannot merge passes of '{}' (seed {}) into a '{}' render (seed {})",
                other.integrator, other.seed, self.integrator, self.seed
            ));
        }
        if (other.width, other.height) != (self.width, self.height) {
            return Err(format!(
                "cannot merge a {}x{} buffer into a {}x{} one",
                other.width, other.height, self.width, self.height
            ));
        }
        // A buffer without passes takes the other's channels; two with passes must agree.
        let adopt_channels = self.ranges.is_empty() && self.channel_names.is_empty();
        if !adopt_channels && !other.ranges.is_empty() && other.channel_names != self.channel_names {
            return Err(format!(
                "cannot merge passes with extra channels {:?} into a render with {:?}",
                other.channel_names, self.channel_names
            ));
        }
        let mut ranges: Vec<(u32, u32)> = self.ranges.iter().chain(&other.ranges).copied().collect();
        ranges.sort_unstable();
        for w in ranges.windows(2) {
            if w[1].0 < w[0].1 {
                return Err(format!(
                    "passes {}..{} and {}..{} overlap: a pass would be counted twice",
                    w[0].0, w[0].1, w[1].0, w[1].1
                ));
            }
        }
        // Coalesce adjacent ranges.
        let mut merged: Vec<(u32, u32)> = Vec::with_capacity(ranges.len());
        for r in ranges {
            match merged.last_mut() {
                Some(last) if last.1 == r.0 => last.1 = r.1,
                _ => merged.push(r),
            }
        }
        self.ranges = merged;
        // A partial batch stays only while no complete pass holds its samples (and two of the
        // same pass would be the same samples twice: the other's is dropped).
        let held = |pass: u32, ranges: &[(u32, u32)]| ranges.iter().any(|&(a, b)| (a..b).contains(&pass));
        if self.partial.as_ref().is_some_and(|(p, _)| held(*p, &self.ranges)) {
            self.partial = None;
        }
        if let Some((p, sums)) = &other.partial {
            if !held(*p, &self.ranges) {
                match &mut self.partial {
                    None => self.partial = Some((*p, sums.clone())),
                    Some((q, mine)) if q != p => crate::render::add_sums(mine, sums),
                    Some(_) => {}
                }
            }
        }
        for (d, s) in self.data.iter_mut().zip(&other.data) {
            for k in 0..4 {
                d[k] += s[k];
            }
        }
        if adopt_channels {
            self.channel_names = other.channel_names.clone();
            self.channel_sums = other.channel_sums.clone();
        } else {
            for (d, s) in self.channel_sums.iter_mut().zip(&other.channel_sums) {
                *d += s;
            }
        }
        self.invalid_samples += other.invalid_samples;
        self.render_secs += other.render_secs;
        Ok(())
    }

    /// The estimate: Σ w·L / Σ w per pixel (black where no weight), never NaN or Inf.
    pub fn image(&self) -> Vec<Color> {
        match &self.partial {
            None => crate::film::develop(&self.data),
            Some((_, partial)) => {
                let mut all = self.data.clone();
                crate::render::add_sums(&mut all, partial);
                crate::film::develop(&all)
            }
        }
    }

    /// A self-describing little-endian encoding (for shipping between processes).
    pub fn to_bytes(&self) -> Vec<u8> {
        let name = self.integrator.as_bytes();
        let mut out = Vec::with_capacity(64 + name.len() + self.ranges.len() * 8 + self.data.len() * 32);
        out.extend_from_slice(MAGIC);
        out.extend_from_slice(&(name.len() as u32).to_le_bytes());
        out.extend_from_slice(name);
        out.extend_from_slice(&self.seed.to_le_bytes());
        out.extend_from_slice(&self.width.to_le_bytes());
        out.extend_from_slice(&self.height.to_le_bytes());
        out.extend_from_slice(&self.invalid_samples.to_le_bytes());
        out.extend_from_slice(&self.render_secs.to_le_bytes());
        out.extend_from_slice(&(self.ranges.len() as u32).to_le_bytes());
        for &(a, b) in &self.ranges {
            out.extend_from_slice(&a.to_le_bytes());
            out.extend_from_slice(&b.to_le_bytes());
        }
        for d in &self.data {
            for v in d {
                out.extend_from_slice(&v.to_le_bytes());
            }
        }
        // Extra channels, only when there are some (buffers without read as before).
        if !self.channel_names.is_empty() {
            out.extend_from_slice(&(self.channel_names.len() as u32).to_le_bytes());
            for n in &self.channel_names {
                out.extend_from_slice(&(n.len() as u32).to_le_bytes());
                out.extend_from_slice(n.as_bytes());
            }
            for v in &self.channel_sums {
                out.extend_from_slice(&v.to_le_bytes());
            }
        }
        out
    }

    /// Decodes [`PassBuffer::to_bytes`]; the error says what is wrong with the bytes.
    pub fn from_bytes(bytes: &[u8]) -> Result<PassBuffer, String> {
        PassBuffer::read_from(&mut Reader::new(bytes, 0, "pass buffer"))
    }

    /// Reads one encoded buffer that ends where `r`'s bytes end.
    fn read_from(r: &mut Reader) -> Result<PassBuffer, String> {
        if r.take(8, "magic")? != MAGIC {
            return Err("not a caustic pass buffer (bad magic)".into());
        }
        let integrator = r.string("integrator name")?;
        let seed = r.u64("seed")?;
        let width = r.u32("width")?;
        let height = r.u32("height")?;
        let invalid_samples = r.u64("invalid sample count")?;
        let render_secs = r.f64("render seconds")?;
        let nr = r.u32("pass range count")? as usize;
        if nr > r.remaining() / 8 {
            return Err(format!("pass buffer claims {nr} pass ranges"));
        }
        let mut ranges = Vec::with_capacity(nr);
        for _ in 0..nr {
            let (a, b) = (r.u32("pass range")?, r.u32("pass range")?);
            if a >= b || ranges.last().is_some_and(|&(_, e)| a < e) {
                return Err(format!("pass buffer has an invalid pass range {a}..{b}"));
            }
            ranges.push((a, b));
        }
        let pixels = width as usize * height as usize;
        let need = pixels.checked_mul(32).ok_or_else(|| format!("pass buffer claims {width}x{height} pixels"))?;
        if r.remaining() < need {
            return Err(format!(
                "pass buffer of {width}x{height} pixels needs {need} data bytes, has {}",
                r.remaining()
            ));
        }
        let mut data = Vec::with_capacity(pixels);
        for _ in 0..pixels {
            let mut d = [0.0; 4];
            for v in &mut d {
                *v = r.f64("pixel sums")?;
                if !v.is_finite() {
                    return Err("pass buffer holds a non-finite value".into());
                }
            }
            data.push(d);
        }
        let (mut channel_names, mut channel_sums) = (Vec::new(), Vec::new());
        if r.remaining() > 0 {
            let n = r.u32("extra channel count")? as usize;
            if n == 0 || n > r.remaining() / 4 {
                return Err(format!("pass buffer claims {n} extra channels"));
            }
            for _ in 0..n {
                channel_names.push(r.string("extra channel name")?);
            }
            let values = pixels.checked_mul(n).ok_or("pass buffer's extra channels overflow")?;
            if r.remaining() != values * 8 {
                return Err(format!(
                    "pass buffer's {n} extra channels of {width}x{height} pixels need {} bytes, have {}",
                    values * 8,
                    r.remaining()
                ));
            }
            channel_sums.reserve(values);
            for _ in 0..values {
                let v = r.f64("extra channel sums")?;
                if !v.is_finite() {
                    return Err("pass buffer holds a non-finite value".into());
                }
                channel_sums.push(v);
            }
        }
        Ok(PassBuffer {
            integrator,
            seed,
            width,
            height,
            ranges,
            data,
            invalid_samples,
            render_secs,
            channel_names,
            channel_sums,
            partial: None,
        })
    }
}

/// A checkpoint of a pass-independent render (path, photonmapper, pppm, the bidirectional
/// family): how to rebuild the job, and the passes done. Resuming renders the passes after
/// them and merges (the result equals an uninterrupted render up to f64 summation order).
///
/// Format (version 2, little-endian): magic `CAUSTPCK`, version u32, scene path (option
/// string), scene hash u64 (FNV-1a 64 of the scene file), defines (u32 count, string pairs),
/// integrator override (option string), integrator parameters (`-P`: u32 count, strings;
/// absent in version 1), the [`PassBuffer::to_bytes`] encoding (u64 length + bytes), and
/// FNV-1a 64 of every byte before it. Strings are a u32 byte count and UTF-8; an
/// option is a u8 (0 none, 1 some) and the value.
#[derive(Clone, Debug, PartialEq)]
pub struct PassCheckpoint {
    /// The scene file (absolute path), or `None` for the built-in default scene.
    pub scene_path: Option<String>,
    pub scene_hash: u64,
    pub defines: Vec<(String, String)>,
    /// `--integrator` override, if any.
    pub integrator: Option<String>,
    /// `-P NAME=VALUE` integrator parameters, as given.
    pub params: Vec<String>,
    pub buffer: PassBuffer,
}

/// Magic of [`PassCheckpoint`] files.
pub const CHECKPOINT_MAGIC: &[u8; 8] = b"CAUSTPCK";

impl PassCheckpoint {
    pub fn to_bytes(&self) -> std::io::Result<Vec<u8>> {
        let mut out = Vec::new();
        out.put(CHECKPOINT_MAGIC)?;
        out.put(&2u32.to_le_bytes())?;
        put_opt_str(&mut out, self.scene_path.as_deref())?;
        out.put(&self.scene_hash.to_le_bytes())?;
        out.put(&(self.defines.len() as u32).to_le_bytes())?;
        for (k, v) in &self.defines {
            put_str(&mut out, k)?;
            put_str(&mut out, v)?;
        }
        put_opt_str(&mut out, self.integrator.as_deref())?;
        out.put(&(self.params.len() as u32).to_le_bytes())?;
        for p in &self.params {
            put_str(&mut out, p)?;
        }
        let buf = self.buffer.to_bytes();
        out.put(&(buf.len() as u64).to_le_bytes())?;
        out.put(&buf)?;
        let sum = checkpoint::fnv1a64(&out);
        out.put(&sum.to_le_bytes())?;
        Ok(out)
    }

    /// Decodes [`PassCheckpoint::to_bytes`]; `source` names the bytes in errors.
    pub fn from_bytes(bytes: &[u8], source: &str) -> Result<PassCheckpoint, String> {
        if bytes.len() < 20 || &bytes[..8] != CHECKPOINT_MAGIC {
            return Err(format!("{source}: not a caustic pass checkpoint (bad magic)"));
        }
        let (body, sum) = bytes.split_at(bytes.len() - 8);
        let mut s = [0u8; 8];
        s.copy_from_slice(sum);
        if checkpoint::fnv1a64(body) != u64::from_le_bytes(s) {
            return Err(format!("{source}: the checkpoint is damaged (checksum mismatch)"));
        }
        let mut r = Reader::new(body, 8, source);
        let version = r.u32("version")?;
        if version != 1 && version != 2 {
            return Err(format!("{source}: pass checkpoint version {version}; this caustic reads versions 1 and 2"));
        }
        let scene_path = r.opt_string("scene path")?;
        let scene_hash = r.u64("scene hash")?;
        let n = r.u32("define count")? as usize;
        if n > r.remaining() {
            return Err(format!("{source}: the checkpoint claims {n} defines"));
        }
        let mut defines = Vec::with_capacity(n);
        for _ in 0..n {
            defines.push((r.string("define name")?, r.string("define value")?));
        }
        let integrator = r.opt_string("integrator override")?;
        let mut params = Vec::new();
        if version >= 2 {
            let n = r.u32("integrator parameter count")? as usize;
            if n > r.remaining() {
                return Err(format!("{source}: the checkpoint claims {n} integrator parameters"));
            }
            for _ in 0..n {
                params.push(r.string("integrator parameter")?);
            }
        }
        let len = r.u64("pass buffer length")?;
        if len != r.remaining() as u64 {
            return Err(format!("{source}: the pass buffer is {len} bytes, the checkpoint holds {}", r.remaining()));
        }
        let buffer = PassBuffer::read_from(&mut r).map_err(|e| format!("{source}: {e}"))?;
        Ok(PassCheckpoint { scene_path, scene_hash, defines, integrator, params, buffer })
    }

    /// Writes the checkpoint atomically (temporary file, fsync, rename).
    pub fn write(&self, path: &std::path::Path) -> std::io::Result<()> {
        checkpoint::write_bytes_atomic(path, &self.to_bytes()?)
    }

    /// Reads a checkpoint; errors name the file.
    pub fn read(path: &std::path::Path) -> Result<PassCheckpoint, String> {
        let bytes = std::fs::read(path).map_err(|e| format!("{}: cannot read checkpoint: {e}", path.display()))?;
        PassCheckpoint::from_bytes(&bytes, &path.display().to_string())
    }

    /// True when `bytes` start like a pass checkpoint (rather than a progressive one).
    pub fn is_pass_checkpoint(bytes: &[u8]) -> bool {
        bytes.starts_with(CHECKPOINT_MAGIC)
    }
}
