//! `caustic._caustic`: the native half of the Python package (`crates/caustic-py/python/caustic`
//! is the other half). Scenes, renders into numpy arrays, image I/O and passes as units of
//! work ([`caustic::passes`]).
//!
//! Threading: every render runs on a Rust thread with the GIL released; the calling thread
//! wakes every [`POLL`] to run Python's signal handlers (Ctrl-C sets the render's stop flag:
//! the render ends after the current tile or pass and returns what it completed) and the
//! progress callback. A scene is the world only (immutable once loaded) and each render
//! builds its own job (integrator settings, samples, seed: `caustic::job::RenderJob`), so
//! renders of one scene run at the same time on any threads, also from a progress callback.

use caustic::integrator::IntegratorSettings;
use caustic::job::{self, render::render_scene, Overrides, RenderJob};
use caustic::math::Color;
use caustic::passes::PassBuffer;
use caustic::render::{Progress, RenderOptions};
use caustic::scene::params::{Origin, Param, ParamValue, PluginSpec};
use caustic::scene::xml::LoadOptions;
use caustic::scene::Scene;
use numpy::{PyArray1, PyArray3, PyArrayMethods, PyReadonlyArray3, PyUntypedArrayMethods};
use pyo3::create_exception;
use pyo3::exceptions::{PyKeyboardInterrupt, PyOSError, PyRuntimeError, PyTypeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyBool, PyBytes, PyDict, PyFloat, PyInt, PyString};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Condvar, Mutex};
use std::time::Duration;

create_exception!(
    _caustic,
    SceneError,
    PyValueError,
    "A scene file or parameter is wrong; the message names the file, line and element."
);

/// How often a waiting render looks at Python's signals and calls the progress callback.
const POLL: Duration = Duration::from_millis(50);

/// A loaded scene and the job its file asks for.
#[pyclass(name = "Scene", module = "caustic._caustic", frozen)]
struct PyScene {
    scene: Scene,
    job: RenderJob,
    /// The file's `<integrator>` as written (keyword parameters apply over it); behind a lock
    /// because a parameter set records which parameters a parser read.
    integrator_spec: Mutex<PluginSpec>,
    /// The scene file (None for `load_string`).
    path: Option<PathBuf>,
    /// Every other file the scene read (includes, meshes, bitmaps, environment maps).
    files: Vec<PathBuf>,
    warnings: Vec<String>,
    width: u32,
    height: u32,
    integrator: String,
    passes: Option<i64>,
}

fn scene_error(e: impl std::fmt::Display) -> PyErr {
    SceneError::new_err(e.to_string())
}

impl PyScene {
    fn new(loaded: job::Loaded, path: Option<PathBuf>) -> PyScene {
        let s = &loaded.scene;
        PyScene {
            width: s.camera.width,
            height: s.camera.height,
            integrator: loaded.job.integrator.name().to_string(),
            passes: match &loaded.job.integrator {
                IntegratorSettings::Progressive(p) if p.passes > 0 => Some(p.passes),
                _ => None,
            },
            path,
            files: loaded.files,
            warnings: loaded.warnings,
            scene: loaded.scene,
            job: loaded.job,
            integrator_spec: Mutex::new(loaded.integrator_spec),
        }
    }
}

#[pymethods]
impl PyScene {
    #[getter]
    fn width(&self) -> u32 {
        self.width
    }
    #[getter]
    fn height(&self) -> u32 {
        self.height
    }
    /// The sampler's sample_count.
    #[getter]
    fn spp(&self) -> u32 {
        self.job.spp
    }
    /// The sampler's seed.
    #[getter]
    fn seed(&self) -> u64 {
        self.job.seed
    }
    /// The name of the scene's integrator.
    #[getter]
    fn integrator(&self) -> &str {
        &self.integrator
    }
    /// The progressive integrators' `passes` (None: until stopped, or not progressive).
    #[getter]
    fn passes(&self) -> Option<i64> {
        self.passes
    }
    #[getter]
    fn path(&self) -> Option<String> {
        self.path.as_ref().map(|p| p.to_string_lossy().into_owned())
    }
    #[getter]
    fn files(&self) -> Vec<String> {
        self.files.iter().map(|p| p.to_string_lossy().into_owned()).collect()
    }
    #[getter]
    fn warnings(&self) -> Vec<String> {
        self.warnings.clone()
    }
    fn __repr__(&self) -> String {
        format!(
            "caustic.Scene({}x{}, integrator '{}', {})",
            self.width,
            self.height,
            self.integrator,
            self.path.as_ref().map(|p| format!("'{}'", p.display())).unwrap_or_else(|| "from a string".into())
        )
    }
}

#[pyfunction]
#[pyo3(signature = (path, defaults))]
fn load(py: Python<'_>, path: PathBuf, defaults: Vec<(String, String)>) -> PyResult<PyScene> {
    let opts = LoadOptions { defaults };
    let loaded = py.allow_threads(|| job::load_file(&path, &opts, &Overrides::default())).map_err(scene_error)?;
    let canonical = path.canonicalize().unwrap_or(path);
    Ok(PyScene::new(loaded, Some(canonical)))
}

#[pyfunction]
#[pyo3(signature = (xml_text, name, base_dir, defaults))]
fn load_string(
    py: Python<'_>,
    xml_text: String,
    name: String,
    base_dir: PathBuf,
    defaults: Vec<(String, String)>,
) -> PyResult<PyScene> {
    let opts = LoadOptions { defaults };
    let loaded = py
        .allow_threads(|| job::load_str(&xml_text, &name, &base_dir, &opts, &Overrides::default()))
        .map_err(scene_error)?;
    Ok(PyScene::new(loaded, None))
}

/// The job of a render: the scene's, or with `integrator` (a name) and keyword parameters,
/// read by the estimator's own parser from a format-neutral parameter set (errors name the
/// keyword). Keywords set over the file's parameters; another integrator starts from its
/// defaults, with max_depth and rr_depth the scene's unless given (as the CLI's
/// --integrator and -P).
fn resolve_job(scene: &PyScene, integrator: Option<&str>, params: Option<&Bound<'_, PyDict>>) -> PyResult<RenderJob> {
    let mut ov = Overrides { integrator: integrator.map(str::to_string), params: Vec::new() };
    if let Some(d) = params {
        for (k, v) in d.iter() {
            let k: String = k.extract()?;
            // bool before int: Python's bool is an int.
            let value = if v.is_instance_of::<PyBool>() {
                ParamValue::Bool(v.extract()?)
            } else if v.is_instance_of::<PyInt>() {
                ParamValue::Int(v.extract()?)
            } else if v.is_instance_of::<PyFloat>() {
                ParamValue::Float(v.extract()?)
            } else if v.is_instance_of::<PyString>() {
                ParamValue::Str(v.extract()?)
            } else {
                return Err(PyTypeError::new_err(format!(
                    "integrator parameter '{k}' is a {}; expected bool, int, float or str",
                    v.get_type().name()?
                )));
            };
            let origin = Origin::Other(format!("keyword '{k}'"));
            ov.params.push(Param::new(k, value, origin));
        }
    }
    if ov.is_empty() {
        return Ok(scene.job.clone());
    }
    let spec = scene.integrator_spec.lock().unwrap_or_else(|e| e.into_inner());
    let integrator = job::integrator_settings(&spec, &ov).map_err(scene_error)?;
    Ok(RenderJob { integrator, ..scene.job.clone() })
}

/// Sets the flag and wakes its waiter when dropped.
struct DoneSignal<'a>(&'a (Mutex<bool>, Condvar));

impl Drop for DoneSignal<'_> {
    fn drop(&mut self) {
        *self.0 .0.lock().unwrap_or_else(|e| e.into_inner()) = true;
        self.0 .1.notify_all();
    }
}

/// Runs `work` on a scoped thread (inside a pool of `threads` workers when given) while this
/// thread, GIL released in between, handles signals and calls `progress(done, total,
/// seconds)` with the latest progress. Ctrl-C, or a callback that returns False, sets
/// `stop`; a callback that raises stops the render and re-raises after it. Returns the
/// work's result and whether a KeyboardInterrupt arrived.
fn run_with_python<T: Send>(
    py: Python<'_>,
    threads: Option<usize>,
    progress: Option<&Bound<'_, PyAny>>,
    work: impl FnOnce(&AtomicBool, &(dyn Fn(Progress) + Sync)) -> T + Send,
) -> PyResult<(T, bool)> {
    let pool = match threads {
        Some(0) => return Err(PyValueError::new_err("threads must be at least 1")),
        Some(n) => Some(
            rayon::ThreadPoolBuilder::new()
                .num_threads(n)
                .build()
                .map_err(|e| PyRuntimeError::new_err(format!("could not start {n} threads: {e}")))?,
        ),
        None => None,
    };
    let stop = AtomicBool::new(false);
    let latest: Mutex<Option<Progress>> = Mutex::new(None);
    let done = (Mutex::new(false), Condvar::new());
    let mut keyboard = false;
    let mut callback_error: Option<PyErr> = None;
    let result = std::thread::scope(|s| {
        let stop_ref = &stop;
        let latest_ref = &latest;
        let done_ref = &done;
        let report = move |p: Progress| {
            if let Ok(mut l) = latest_ref.lock() {
                *l = Some(p);
            }
        };
        let handle = s.spawn(move || {
            // Wakes the waiting thread when the work ends, also by a panic.
            let _signal = DoneSignal(done_ref);
            match &pool {
                Some(pool) => pool.install(|| work(stop_ref, &report)),
                None => work(stop_ref, &report),
            }
        });
        loop {
            let finished = py.allow_threads(|| {
                let g = done.0.lock().unwrap_or_else(|e| e.into_inner());
                let (g, _) = done.1.wait_timeout_while(g, POLL, |d| !*d).unwrap_or_else(|e| e.into_inner());
                *g
            });
            if let Err(e) = py.check_signals() {
                stop.store(true, Ordering::SeqCst);
                if e.is_instance_of::<PyKeyboardInterrupt>(py) {
                    keyboard = true;
                } else if callback_error.is_none() {
                    callback_error = Some(e);
                }
            }
            let p = latest.lock().ok().and_then(|mut l| l.take());
            if let (Some(cb), Some(p)) = (progress, p) {
                if callback_error.is_none() {
                    let total = (p.spp_total != u32::MAX).then_some(p.spp_total);
                    match cb.call1((p.spp_done, total, p.elapsed.as_secs_f64())) {
                        Ok(v) => {
                            if v.is_instance_of::<PyBool>() && !v.extract::<bool>().unwrap_or(true) {
                                stop.store(true, Ordering::SeqCst);
                            }
                        }
                        Err(e) => {
                            stop.store(true, Ordering::SeqCst);
                            callback_error = Some(e);
                        }
                    }
                }
            }
            if finished {
                break;
            }
        }
        handle.join()
    });
    if let Some(e) = callback_error {
        return Err(e);
    }
    match result {
        Ok(r) => Ok((r, keyboard)),
        Err(_) => Err(PyRuntimeError::new_err("the render thread panicked (a bug in caustic; please report it)")),
    }
}

/// Pixels as a float32 (H, W, 3) array; the Vec's buffer becomes the array's (no copy).
fn image_array<'py>(py: Python<'py>, width: u32, height: u32, image: &[Color]) -> PyResult<Bound<'py, PyArray3<f32>>> {
    let mut flat = Vec::with_capacity(image.len() * 3);
    for c in image {
        flat.extend_from_slice(&[c.r, c.g, c.b]);
    }
    PyArray1::from_vec(py, flat).reshape([height as usize, width as usize, 3])
}

#[pyfunction]
#[pyo3(signature = (scene, integrator=None, time=None, spp=None, seed=None, threads=None, progress=None, params=None))]
#[allow(clippy::too_many_arguments)]
fn render<'py>(
    py: Python<'py>,
    scene: &PyScene,
    integrator: Option<String>,
    time: Option<f64>,
    spp: Option<u32>,
    seed: Option<u64>,
    threads: Option<usize>,
    progress: Option<Bound<'py, PyAny>>,
    params: Option<Bound<'py, PyDict>>,
) -> PyResult<(Bound<'py, PyArray3<f32>>, Bound<'py, PyDict>)> {
    if let Some(t) = time {
        if !(t.is_finite() && t > 0.0) {
            return Err(PyValueError::new_err(format!("time must be a positive number of seconds, got {t}")));
        }
    }
    if spp == Some(0) {
        return Err(PyValueError::new_err("spp must be at least 1"));
    }
    let mut render_job = resolve_job(scene, integrator.as_deref(), params.as_ref())?;
    let seed = seed.unwrap_or(render_job.seed);
    render_job.seed = seed;
    let count = match (spp, time, &render_job.integrator) {
        (Some(n), _, _) => n,
        (None, Some(_), _) => u32::MAX,
        (None, None, IntegratorSettings::Progressive(p)) if p.passes > 0 => u32::try_from(p.passes).unwrap_or(u32::MAX),
        (None, None, IntegratorSettings::Progressive(p)) => {
            return Err(PyValueError::new_err(format!(
                "integrator '{}' renders until stopped: give spp= (passes) or time=",
                p.method.name()
            )))
        }
        (None, None, _) => render_job.spp.max(1),
    };
    let scene_ref: &Scene = &scene.scene;
    let job_ref = &render_job;
    let (result, keyboard) = run_with_python(py, threads, progress.as_ref(), |stop, report| {
        let mut opts = RenderOptions::new(count, seed);
        opts.time_limit = time.map(Duration::from_secs_f64);
        opts.stop = Some(stop);
        opts.progress = Some(report);
        render_scene(scene_ref, job_ref, &opts)
    })?;
    let r = result.map_err(SceneError::new_err)?;
    let (w, h) = (r.film.width, r.film.height);
    let img = image_array(py, w, h, &r.film.image())?;
    let info = PyDict::new(py);
    info.set_item("spp", r.spp_done)?;
    info.set_item("seconds", r.elapsed.as_secs_f64())?;
    info.set_item("interrupted", r.interrupted || keyboard)?;
    info.set_item("keyboard_interrupt", keyboard)?;
    info.set_item("invalid_samples", r.invalid_samples)?;
    info.set_item("samples_per_second", r.samples_per_second())?;
    // The extra channels of `moment` and `aov` (Mitsuba's names), each an (H, W) float32 array.
    let channels = PyDict::new(py);
    for c in &r.channels {
        channels.set_item(&c.name, PyArray1::from_vec(py, c.values.clone()).reshape([h as usize, w as usize])?)?;
    }
    info.set_item("channels", channels)?;
    Ok((img, info))
}

/// Accumulated passes of one estimator (see `caustic::passes`).
#[pyclass(name = "PassBuffer", module = "caustic._caustic")]
#[derive(Clone)]
struct PyPassBuffer {
    buf: PassBuffer,
}

#[pymethods]
impl PyPassBuffer {
    /// A buffer holding no pass.
    #[staticmethod]
    fn empty(integrator: &str, seed: u64, width: u32, height: u32) -> PyResult<PyPassBuffer> {
        // 32 bytes a pixel: refuse what could not be allocated rather than abort.
        if width as u64 * height as u64 > 1 << 28 {
            return Err(PyValueError::new_err(format!("a {width}x{height} buffer is too large (at most 2^28 pixels)")));
        }
        Ok(PyPassBuffer { buf: PassBuffer::empty(integrator, seed, width, height) })
    }
    #[staticmethod]
    fn from_bytes(data: &[u8]) -> PyResult<PyPassBuffer> {
        PassBuffer::from_bytes(data).map(|buf| PyPassBuffer { buf }).map_err(PyValueError::new_err)
    }
    fn to_bytes<'py>(&self, py: Python<'py>) -> Bound<'py, PyBytes> {
        PyBytes::new(py, &self.buf.to_bytes())
    }
    fn __reduce__<'py>(&self, py: Python<'py>) -> PyResult<(PyObject, (Bound<'py, PyBytes>,))> {
        let f = py.import("caustic._caustic")?.getattr("_pass_buffer_from_bytes")?;
        Ok((f.unbind(), (self.to_bytes(py),)))
    }
    /// Adds `other`'s passes; ValueError when they overlap this buffer's or belong to another
    /// render (integrator, seed, size). The buffer is unchanged after an error.
    fn merge(&mut self, other: &PyPassBuffer) -> PyResult<()> {
        self.buf.merge(&other.buf).map_err(PyValueError::new_err)
    }
    /// The estimate as a float32 (H, W, 3) array.
    fn image<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray3<f32>>> {
        image_array(py, self.buf.width, self.buf.height, &self.buf.image())
    }

    /// The extra channels (the AOVs of `moment` and `aov`) developed: a dict from each
    /// channel's name to an (H, W) float32 array; empty for the other integrators.
    fn channels<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, pyo3::types::PyDict>> {
        let d = pyo3::types::PyDict::new(py);
        for c in self.buf.channels() {
            let a = PyArray1::from_vec(py, c.values).reshape([self.buf.height as usize, self.buf.width as usize])?;
            d.set_item(c.name, a)?;
        }
        Ok(d)
    }

    /// Writes the estimate to `path` (.exr, .pfm or .png by extension), with the extra
    /// channels beside RGB in an .exr (as `caustic render` writes them).
    #[pyo3(signature = (path, exposure=0.0))]
    fn write(&self, py: Python<'_>, path: PathBuf, exposure: f32) -> PyResult<()> {
        let (image, channels) = (self.buf.image(), self.buf.channels());
        let (w, h) = (self.buf.width, self.buf.height);
        py.allow_threads(|| caustic::image_io::write_image_channels(&path, w, h, &image, &channels, exposure))
            .map_err(|e| PyOSError::new_err(e.to_string()))
    }
    /// The sums (Σ w·r, Σ w·g, Σ w·b, Σ w) as a float64 (H, W, 4) array (a copy).
    #[getter]
    fn data<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray3<f64>>> {
        let flat: Vec<f64> = self.buf.data.iter().flat_map(|d| *d).collect();
        PyArray1::from_vec(py, flat).reshape([self.buf.height as usize, self.buf.width as usize, 4])
    }
    #[getter]
    fn integrator(&self) -> &str {
        &self.buf.integrator
    }
    #[getter]
    fn seed(&self) -> u64 {
        self.buf.seed
    }
    #[getter]
    fn width(&self) -> u32 {
        self.buf.width
    }
    #[getter]
    fn height(&self) -> u32 {
        self.buf.height
    }
    /// The passes held, as sorted disjoint (first, end) ranges.
    #[getter]
    fn ranges(&self) -> Vec<(u32, u32)> {
        self.buf.ranges.clone()
    }
    #[getter]
    fn passes(&self) -> u64 {
        self.buf.passes()
    }
    #[getter]
    fn invalid_samples(&self) -> u64 {
        self.buf.invalid_samples
    }
    #[getter]
    fn render_seconds(&self) -> f64 {
        self.buf.render_secs
    }
    fn __eq__(&self, other: &PyPassBuffer) -> bool {
        self.buf == other.buf
    }
    fn __repr__(&self) -> String {
        format!(
            "caustic.PassBuffer('{}', seed {}, {}x{}, passes {:?})",
            self.buf.integrator, self.buf.seed, self.buf.width, self.buf.height, self.buf.ranges
        )
    }
}

#[pyfunction]
fn _pass_buffer_from_bytes(data: &[u8]) -> PyResult<PyPassBuffer> {
    PyPassBuffer::from_bytes(data)
}

#[pyfunction]
#[pyo3(signature = (scene, first, count, integrator=None, seed=None, threads=None, params=None))]
#[allow(clippy::too_many_arguments)]
fn render_passes(
    py: Python<'_>,
    scene: &PyScene,
    first: u32,
    count: u32,
    integrator: Option<String>,
    seed: Option<u64>,
    threads: Option<usize>,
    params: Option<Bound<'_, PyDict>>,
) -> PyResult<PyPassBuffer> {
    let mut render_job = resolve_job(scene, integrator.as_deref(), params.as_ref())?;
    job::render::check_pass_independent(&render_job.integrator).map_err(SceneError::new_err)?;
    render_job.seed = seed.unwrap_or(render_job.seed);
    let scene_ref: &Scene = &scene.scene;
    let job_ref = &render_job;
    let (result, keyboard) = run_with_python(py, threads, None, |stop, report| {
        job::render::render_passes(scene_ref, job_ref, first, count, Some(stop), Some(report))
    })?;
    if keyboard {
        return Err(PyKeyboardInterrupt::new_err("render_passes interrupted; the partial batch is discarded"));
    }
    result.map(|buf| PyPassBuffer { buf }).map_err(SceneError::new_err)
}

#[pyfunction]
#[pyo3(signature = (path, image, exposure=0.0))]
fn write(py: Python<'_>, path: PathBuf, image: PyReadonlyArray3<'_, f32>, exposure: f32) -> PyResult<()> {
    let shape = image.shape();
    if shape[2] != 3 {
        return Err(PyValueError::new_err(format!("expected an (H, W, 3) image, got shape {shape:?}")));
    }
    let (h, w) = (shape[0], shape[1]);
    let view = image.as_array();
    let mut data = Vec::with_capacity(w * h);
    for y in 0..h {
        for x in 0..w {
            data.push(Color::new(view[[y, x, 0]], view[[y, x, 1]], view[[y, x, 2]]));
        }
    }
    let (wu, hu) = (
        u32::try_from(w).map_err(|_| PyValueError::new_err("image too wide"))?,
        u32::try_from(h).map_err(|_| PyValueError::new_err("image too tall"))?,
    );
    py.allow_threads(|| caustic::image_io::write_image(&path, wu, hu, &data, exposure))
        .map_err(|e| PyOSError::new_err(e.to_string()))
}

#[pyfunction]
fn read<'py>(py: Python<'py>, path: PathBuf) -> PyResult<Bound<'py, PyArray3<f32>>> {
    let bmp = py
        .allow_threads(|| caustic::image_io::read_image(Path::new(&path), true))
        .map_err(|e| PyOSError::new_err(e.to_string()))?;
    image_array(py, bmp.width as u32, bmp.height as u32, &bmp.data)
}

#[pymodule]
fn _caustic(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("SceneError", m.py().get_type::<SceneError>())?;
    m.add("INTEGRATORS", job::registry::name_list())?;
    m.add("VERSION", env!("CARGO_PKG_VERSION"))?;
    m.add("DEFAULT_SCENE_XML", caustic::scene::builtin::DEFAULT_SCENE_XML)?;
    m.add("DEFAULT_SCENE_NAME", caustic::scene::builtin::DEFAULT_SCENE_NAME)?;
    m.add_class::<PyScene>()?;
    m.add_class::<PyPassBuffer>()?;
    m.add_function(wrap_pyfunction!(load, m)?)?;
    m.add_function(wrap_pyfunction!(load_string, m)?)?;
    m.add_function(wrap_pyfunction!(render, m)?)?;
    m.add_function(wrap_pyfunction!(render_passes, m)?)?;
    m.add_function(wrap_pyfunction!(_pass_buffer_from_bytes, m)?)?;
    m.add_function(wrap_pyfunction!(write, m)?)?;
    m.add_function(wrap_pyfunction!(read, m)?)?;
    Ok(())
}
