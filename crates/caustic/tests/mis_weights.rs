//! The MIS weights of the bidirectional family form a partition of unity: for random paths of
//! 2–6 segments in shipped scenes, the weights that BDPT (all connections, NEE, emission hit,
//! light tracing) and VCM (the same plus merging at every interior vertex) give the
//! techniques able to sample the path sum to one. The weights are computed only from the
//! recursive quantities of `transport::mis` — dVCM, dVC, dVM carried along each
//! subpath with the same calls the random walk makes — so a wrong recursion, a wrong
//! density conversion or a missing technique shows as a sum ≠ 1.
//!
//! Paths are built by tracing: a camera ray, BSDF-sampled bounces, and a point sampled
//! uniformly on the light (visibility plays no part in MIS). Paths through delta vertices
//! (glass, the plastic coat) are kept: techniques that would join the subpaths at a delta
//! vertex cannot sample the path and are left out of the sum.
//!
//! Per-vertex merge radii (issue 18, `transport::mis`'s module documentation): with an
//! independent radius at every interior vertex, used by every technique for that vertex, the
//! weights still sum to one; when one side keeps the global η (the light subpath's
//! recursion, or a merge that changes only its kernel), they do not.

mod common;

use caustic::bsdf::{BsdfFlags, TransportMode};
use caustic::geometry::SurfaceInteraction;
use caustic::light::Light;
use caustic::math::{Sampler, INV_PI};
use caustic::scene::xml::{load_file, LoadOptions};
use caustic::scene::Scene;
use caustic::transport::emission::escaped_pdfs;
use caustic::transport::mis::{self, MisConsts, VertexMis};
use caustic::transport::nee::sample_light;
use caustic::transport::{LightStrategy, SubpathState};
use glam::{Vec2, Vec3};

/// A vertex of an explicit path: the surface hit (its `wi` is rewritten per direction).
#[derive(Clone, Copy)]
struct V {
    si: SurfaceInteraction,
    delta: bool,
}

struct Path {
    cam: Vec3,
    /// x1 .. x_{k-1}: surface vertices; the last entry of `pts` is the light point x_k.
    verts: Vec<V>,
    /// An area light: the point x_k. A light at infinity: a point far along the direction
    /// towards it (only its direction matters).
    light_p: Vec3,
    light_n: Vec3,
    light_pdf_pos: f32,
    /// The light's selection probabilities: by next-event estimation (`Scene::light_sampler`)
    /// and by emission (`Scene::emission_sampler`); they differ where lights at infinity and
    /// finite lights meet.
    nee_pmf: f32,
    emission_pmf: f32,
    /// Set for a light at infinity (constant, envmap, directional).
    infinite: Option<Infinite>,
    /// Set for a light at a point (point, spot): the densities the bidirectional family's
    /// next-event sample gives it (`LightStrategy::Area`: `pdf_dir` = d², the report's
    /// convention, and the emission density of the reverse ray), before the pmfs.
    point: Option<(f32, f32)>,
}

/// The end of a path on a light at infinity, with the densities the renderer's next-event
/// estimation and emission sampling give it (`transport::nee::sample_light`,
/// `transport::emission::escaped_pdfs`), before the light-selection pmf.
#[derive(Clone, Copy)]
struct Infinite {
    light: usize,
    /// Direction from x_{k-1} towards the light.
    dir: Vec3,
    /// Solid-angle density of next-event estimation choosing `dir` (1 for directional).
    pdf_dir: f32,
    /// Density of emitting the ray along −`dir` (disk × direction).
    pdf_emit: f32,
    delta: bool,
}

fn load(name: &str) -> Scene {
    let opts = LoadOptions { defaults: vec![("res".into(), "32".into())] };
    load_file(&common::repo().join("scenes").join(name), &opts).unwrap().scene
}

fn with_wi(si: &SurfaceInteraction, towards: Vec3) -> SurfaceInteraction {
    let mut s = *si;
    s.wi = si.to_local((towards - si.p).normalize());
    s
}

fn geo_cos(si: &SurfaceInteraction, d: Vec3) -> f32 {
    si.ng.dot(d).abs()
}

/// Traces a random path of `k` segments (camera → k−1 surface vertices → light point).
fn random_path(scene: &Scene, k: usize, sampler: &mut Sampler) -> Option<Path> {
    let cam = &scene.camera;
    let film = Vec2::new(sampler.next_1d() * cam.width as f32, sampler.next_1d() * cam.height as f32);
    let mut ray = cam.generate_ray(film, Vec2::ZERO);
    let mut verts = Vec::new();
    for i in 0..k - 1 {
        let si = scene.intersect(&ray)?;
        let shape = &scene.shapes[si.shape as usize];
        if shape.light.is_some() {
            return None;
        }
        let bsdf = &scene.bsdfs[shape.bsdf as usize];
        let flags = bsdf.flags();
        verts.push(V { si, delta: !flags.has_smooth() });
        if i + 1 == k - 1 {
            break;
        }
        let bs = bsdf.sample(TransportMode::Radiance, &si, sampler.next_1d(), sampler.next_2d())?;
        let delta = bs.flags.intersects(BsdfFlags::DELTA);
        // A vertex is delta for MIS when the lobe that continued the path was.
        verts.last_mut().unwrap().delta = delta;
        ray = Scene::spawn_ray(&si, bs.wo);
    }
    // The last surface vertex connects to the light: it must have a smooth lobe.
    let last = verts.last()?;
    if last.delta {
        return None;
    }
    let (li, pmf, _) = scene.light_sampler.sample(sampler.next_1d())?;
    if scene.lights[li].is_infinite() {
        // The bidirectional family's own next-event sample (strategy `Area`).
        let ls = sample_light(scene, li, pmf, last.si.p, LightStrategy::Area, sampler.next_2d())?;
        // Directions the last vertex's BSDF cannot scatter into (below the floor) carry no
        // light: no technique samples them.
        let bsdf = &scene.bsdfs[scene.shapes[last.si.shape as usize].bsdf as usize];
        let pdf = bsdf.pdf(TransportMode::Radiance, &last.si, ls.wi);
        if ls.is_finite || pdf.is_nan() || pdf <= 0.0 {
            return None;
        }
        let infinite =
            Infinite { light: li, dir: ls.wi, pdf_dir: ls.pdf_dir, pdf_emit: ls.pdf_emit, delta: ls.is_delta };
        // Far away: the direction is what matters, and the first light segment's length must
        // not enter the MIS quantities (so a wrong use of it shows).
        let light_p = last.si.p + ls.wi * 10.0;
        return Some(Path {
            cam: cam.position(),
            verts,
            light_p,
            light_n: -ls.wi,
            light_pdf_pos: 0.0,
            nee_pmf: pmf,
            emission_pmf: scene.emission_sampler.pmf(li),
            infinite: Some(infinite),
            point: None,
        });
    }
    if matches!(scene.lights[li], Light::Point(_) | Light::Spot(_)) {
        let ls = sample_light(scene, li, pmf, last.si.p, LightStrategy::Area, sampler.next_2d())?;
        let bsdf = &scene.bsdfs[scene.shapes[last.si.shape as usize].bsdf as usize];
        let pdf = bsdf.pdf(TransportMode::Radiance, &last.si, ls.wi);
        if !ls.is_delta || pdf.is_nan() || pdf <= 0.0 {
            return None;
        }
        return Some(Path {
            cam: cam.position(),
            verts,
            light_p: ls.p,
            light_n: Vec3::ZERO,
            light_pdf_pos: 1.0,
            nee_pmf: pmf,
            emission_pmf: scene.emission_sampler.pmf(li),
            infinite: None,
            point: Some((ls.pdf_dir, ls.pdf_emit)),
        });
    }
    let Light::Area(a) = &scene.lights[li] else { return None };
    let shape = &scene.shapes[a.shape as usize];
    let ps = shape.sample_position(sampler.next_2d());
    let to_light = ps.p - last.si.p;
    if ps.n.dot(-to_light) <= 0.0 {
        return None; // the light's back
    }
    Some(Path {
        cam: cam.position(),
        verts,
        light_p: ps.p,
        light_n: ps.n,
        light_pdf_pos: ps.pdf,
        nee_pmf: pmf,
        emission_pmf: scene.emission_sampler.pmf(li),
        infinite: None,
        point: None,
    })
}

fn state0() -> SubpathState {
    SubpathState::new(Vec3::ZERO, Vec3::Z, caustic::math::Color::WHITE)
}

/// Per-vertex merge radii for [`weight_sum_radii`], and the mistakes the tests show to break
/// the partition.
#[derive(Clone, Copy, PartialEq)]
enum Radii<'a> {
    /// One radius per iteration (the functions the renderer uses then).
    Global,
    /// radii[i] at vertex x_i (i = 1 … k−1), used by every technique.
    Own(&'a [f32]),
    /// As `Own`, but the light subpath's recursion keeps the global η.
    LightSideGlobal(&'a [f32]),
    /// As `Own`, but a merge changes only its kernel: its weight keeps the global η.
    MergeWeightGlobal(&'a [f32]),
}

/// Sum of the weights of every technique able to sample `path`.
fn weight_sum(scene: &Scene, path: &Path, c: &MisConsts, use_vc: bool, use_vm: bool) -> f64 {
    weight_sum_radii(scene, path, c, use_vc, use_vm, Radii::Global)
}

/// [`weight_sum`] with the merge radii of `radii`.
fn weight_sum_radii(scene: &Scene, path: &Path, c: &MisConsts, use_vc: bool, use_vm: bool, radii: Radii) -> f64 {
    let k = path.verts.len() + 1; // segments
                                  // The constants of a merge at x_i, as the camera side and as the light side see them.
    let own = |r: &[f32], i: usize| if i >= 1 && i < k { c.with_merge_radius(r[i]) } else { *c };
    let cam_c = |i: usize| match radii {
        Radii::Global => *c,
        Radii::Own(r) | Radii::LightSideGlobal(r) | Radii::MergeWeightGlobal(r) => own(r, i),
    };
    let light_c = |i: usize| match radii {
        Radii::Global | Radii::LightSideGlobal(_) => *c,
        Radii::Own(r) | Radii::MergeWeightGlobal(r) => own(r, i),
    };
    let per_vertex = radii != Radii::Global;
    // Positions x0 .. xk.
    let mut x = vec![path.cam];
    x.extend(path.verts.iter().map(|v| v.si.p));
    x.push(path.light_p);
    let bsdf_of = |i: usize| &scene.bsdfs[scene.shapes[path.verts[i - 1].si.shape as usize].bsdf as usize];
    let si_of = |i: usize| path.verts[i - 1].si;
    let delta_of = |i: usize| path.verts[i - 1].delta;
    let dir = |a: usize, b: usize| (x[b] - x[a]).normalize();
    let d2 = |a: usize, b: usize| (x[b] - x[a]).length_squared();

    // Camera subpath states at x1 .. x_k (after the hit update), as the walk computes them.
    let cam = &scene.camera;
    let cos_cam0 = cam.forward().dot(dir(0, 1));
    let ipd = cam.image_plane_dist() / cos_cam0;
    let camera_pdf_w = ipd * ipd / cos_cam0;
    let mut cs = vec![state0(); k + 1];
    let mut st = state0();
    (st.d_vcm, st.d_vc, st.d_vm) = mis::camera_start(camera_pdf_w, c);
    for i in 1..=k {
        if i == k && path.infinite.is_some() {
            // The camera walk leaves the scene: the quantities stay as the last scattering
            // left them (no distance, no cosine at a light at infinity).
            cs[k] = st;
            break;
        }
        let cos_in = if i < k {
            geo_cos(&si_of(i), dir(i - 1, i))
        } else if path.point.is_some() {
            1.0 // never used: a camera path cannot hit a point
        } else {
            path.light_n.dot(dir(i - 1, i)).abs()
        };
        mis::on_hit(&mut st, d2(i - 1, i), cos_in, mis::DistanceDensity::VACUUM, c);
        cs[i] = st;
        if i == k {
            break;
        }
        let si = with_wi(&si_of(i), x[i - 1]);
        let wo = dir(i, i + 1);
        let (f, r) = if delta_of(i) { (0.0, 0.0) } else { bsdf_of(i).pdfs(TransportMode::Radiance, &si, wo) };
        if per_vertex {
            mis::on_scatter_at(&mut st, geo_cos(&si, wo), f, r, delta_of(i), &cam_c(i), c);
        } else {
            mis::on_scatter(&mut st, geo_cos(&si, wo), f, r, delta_of(i), c);
        }
        st.path_length += 1;
    }

    // Light subpath states at x_{k-1} .. x_1 (ls[i] = state at x_i after the hit update).
    let (pmf, emit_pmf) = (path.nee_pmf, path.emission_pmf);
    // Lights at infinity as `EmissionRecord::direct_pdf_a` and SmallVCM's background light:
    // p_direct is the direction's solid-angle density, cos_light = 1.
    let (cos_light, emission_pdf_w, direct_pdf_a, delta_light) = match path.infinite {
        // A light at a point: position density 1 (delta), emission over directions.
        None if path.point.is_some() => {
            let (_, pdf_emit) = path.point.unwrap();
            (1.0, pdf_emit * emit_pmf, pmf, true)
        }
        None => {
            let cos_light = path.light_n.dot(dir(k, k - 1)).abs();
            (cos_light, path.light_pdf_pos * cos_light * INV_PI * emit_pmf, path.light_pdf_pos * pmf, false)
        }
        Some(inf) => (1.0, inf.pdf_emit * emit_pmf, inf.pdf_dir * pmf, inf.delta),
    };
    let mut ls = vec![state0(); k + 1];
    let mut st = state0();
    st.is_finite_light = path.infinite.is_none();
    (st.d_vcm, st.d_vc, st.d_vm) = mis::light_start(emission_pdf_w, direct_pdf_a, cos_light, delta_light, c);
    for i in (1..k).rev() {
        mis::on_hit(&mut st, d2(i + 1, i), geo_cos(&si_of(i), dir(i + 1, i)), mis::DistanceDensity::VACUUM, c);
        ls[i] = st;
        if i == 1 {
            break;
        }
        let si = with_wi(&si_of(i), x[i + 1]);
        let wo = dir(i, i - 1);
        let (f, r) = if delta_of(i) { (0.0, 0.0) } else { bsdf_of(i).pdfs(TransportMode::Importance, &si, wo) };
        if per_vertex {
            mis::on_scatter_at(&mut st, geo_cos(&si, wo), f, r, delta_of(i), &light_c(i), c);
        } else {
            mis::on_scatter(&mut st, geo_cos(&si, wo), f, r, delta_of(i), c);
        }
        st.path_length += 1;
    }

    let mut sum = 0.0f64;
    // s = 0: the camera subpath hits the light (merging-only modes give it to merges unless
    // the path is specular; this test covers the modes with connections).
    if use_vc {
        match path.infinite {
            // Nothing hits a point.
            None if path.point.is_some() => {}
            None => {
                let emission_at_hit = path.light_pdf_pos * path.light_n.dot(dir(k - 1, k)).abs() * INV_PI * emit_pmf;
                sum += mis::weight_hit_light(&cs[k], direct_pdf_a, emission_at_hit, c) as f64;
            }
            // A camera path cannot find a directional light.
            Some(inf) if !inf.delta => {
                let (direct, emission) = escaped_pdfs(scene, inf.light, inf.dir);
                sum += mis::weight_hit_light(&cs[k], direct, emission, c) as f64;
            }
            Some(_) => {}
        }
    }
    // s = 1: NEE from x_{k-1}.
    if use_vc && !delta_of(k - 1) {
        let si = with_wi(&si_of(k - 1), x[k - 2]);
        let wi = dir(k - 1, k);
        let (f, r) = bsdf_of(k - 1).pdfs(TransportMode::Radiance, &si, wi);
        let (direct_pdf_w, e) = match path.infinite {
            None if path.point.is_some() => path.point.unwrap(),
            None => (path.light_pdf_pos * d2(k - 1, k) / cos_light, path.light_pdf_pos * cos_light * INV_PI),
            Some(inf) => (inf.pdf_dir, inf.pdf_emit),
        };
        sum += mis::weight_nee(
            &cs[k - 1],
            f,
            r,
            direct_pdf_w * pmf,
            e * emit_pmf,
            geo_cos(&si, wi),
            cos_light,
            delta_light,
            &cam_c(k - 1),
        ) as f64;
    }
    // s ≥ 2, t ≥ 2: camera vertex x_{t-1} joined to light vertex x_t.
    if use_vc {
        for t in 2..k {
            let (ci, li) = (t - 1, t);
            if delta_of(ci) || delta_of(li) {
                continue;
            }
            let csi = with_wi(&si_of(ci), x[ci - 1]);
            let lsi = with_wi(&si_of(li), x[li + 1]);
            let dcl = dir(ci, li);
            let (cf, cr) = bsdf_of(ci).pdfs(TransportMode::Radiance, &csi, dcl);
            let (lf, lr) = bsdf_of(li).pdfs(TransportMode::Importance, &lsi, -dcl);
            let dist2 = d2(ci, li);
            let cam_a = mis::pdf_w_to_a(cf, dist2, geo_cos(&lsi, dcl));
            let light_a = mis::pdf_w_to_a(lf, dist2, geo_cos(&csi, dcl));
            let lm = VertexMis::from(&ls[li]);
            sum += if per_vertex {
                mis::weight_connect_at(&cs[ci], &lm, cam_a, cr, light_a, lr, &cam_c(ci), &light_c(li))
            } else {
                mis::weight_connect(&cs[ci], &lm, cam_a, cr, light_a, lr, c)
            } as f64;
        }
    }
    // t = 1: light vertex x1 to the camera.
    if use_vc && !delta_of(1) {
        let lsi = with_wi(&si_of(1), x[2]);
        let dc = dir(1, 0);
        let (_, r) = bsdf_of(1).pdfs(TransportMode::Importance, &lsi, dc);
        let camera_pdf_a = camera_pdf_w * geo_cos(&lsi, dc) / d2(0, 1);
        sum += mis::weight_camera_connect(&VertexMis::from(&ls[1]), camera_pdf_a, r, &light_c(1)) as f64;
    }
    // Merging at each interior non-delta vertex x_i (camera subpath up to x_i, light subpath
    // up to x_i).
    if use_vm {
        for i in 1..k {
            if delta_of(i) {
                continue;
            }
            let csi = with_wi(&si_of(i), x[i - 1]);
            let w_light = dir(i, i + 1);
            let (f, r) = bsdf_of(i).pdfs(TransportMode::Radiance, &csi, w_light);
            let lm = VertexMis::from(&ls[i]);
            sum += match radii {
                Radii::Global => mis::weight_merge(&cs[i], &lm, f, r, c),
                Radii::MergeWeightGlobal(_) => mis::weight_merge(&cs[i], &lm, f, r, c),
                _ => mis::weight_merge_at(&cs[i], &lm, f, r, &cam_c(i), c),
            } as f64;
        }
    }
    sum
}

fn check(scene_name: &str, use_vc: bool, use_vm: bool, power: f32) {
    check_radii(scene_name, use_vc, use_vm, power, false);
}

/// Random merge radii, independent per vertex: 0.01 × scene radius × e^u, u uniform in
/// [−1.5, 1.5] (a factor of 20 between the extremes), `k + 1` of them (index = vertex).
fn random_radii(scene: &Scene, k: usize, sampler: &mut Sampler) -> Vec<f32> {
    (0..=k).map(|_| 0.01 * scene.radius * (3.0 * sampler.next_1d() - 1.5).exp()).collect()
}

fn check_radii(scene_name: &str, use_vc: bool, use_vm: bool, power: f32, per_vertex: bool) {
    let scene = load(scene_name);
    let n_light = (scene.camera.width * scene.camera.height) as f32;
    let radius = 0.01 * scene.radius;
    let c = MisConsts::new(power, use_vc, use_vm, radius, n_light);
    let mut sampler = Sampler::new(7, 0, 0, 0);
    let mut checked = [0usize; 7];
    let mut attempts = 0;
    while checked[2..=6].iter().any(|&n| n < 200) && attempts < 400_000 {
        attempts += 1;
        let k = 2 + (attempts % 5);
        if checked[k] >= 200 {
            continue;
        }
        let Some(path) = random_path(&scene, k, &mut sampler) else { continue };
        let radii = random_radii(&scene, k, &mut sampler);
        let sum = if per_vertex {
            weight_sum_radii(&scene, &path, &c, use_vc, use_vm, Radii::Own(&radii))
        } else {
            weight_sum(&scene, &path, &c, use_vc, use_vm)
        };
        if !sum.is_finite() {
            panic!("{scene_name}: weights are not finite for a path of {k} segments");
        }
        assert!(
            (sum - 1.0).abs() < 2e-3,
            "{scene_name} (vc {use_vc}, vm {use_vm}, β {power}, per-vertex radii {per_vertex}): weights of a \
             {k}-segment path sum to {sum}"
        );
        checked[k] += 1;
    }
    for (k, &n) in checked.iter().enumerate().skip(2) {
        assert!(n >= 200, "{scene_name}: only {n} paths of {k} segments could be built");
    }
}

/// Scenes with area lights, and the lights at infinity of issue 14 §6 (constant, envmap,
/// directional: SmallVCM's background and directional lights, no area measure at the light),
/// an area light beside a constant sky (next-event and emission selection differ), and the
/// delta lights at a point (point, spot: no emission hit, position density 1).
const SCENES: [&str; 8] = [
    "reference/glass_point.xml",
    "reference/glass_spot.xml",
    "reference/principled.xml",
    "cornell_glossy.xml",
    "cornell_caustic.xml",
    "reference/glass_constant.xml",
    "reference/glass_envmap.xml",
    "reference/glass_directional.xml",
];

#[test]
fn bdpt_weights_sum_to_one() {
    for scene in SCENES {
        check(scene, true, false, 2.0);
        check(scene, true, false, 1.0);
    }
}

#[test]
fn vcm_weights_sum_to_one() {
    for scene in SCENES {
        check(scene, true, true, 2.0);
        check(scene, true, true, 1.0);
    }
}

/// The test can fail: dropping the vertex-merging factor from the camera side of NEE (one
/// term of one technique) breaks the partition.
#[test]
fn a_missing_term_breaks_the_partition() {
    let scene = load("cornell_glossy.xml");
    let n_light = (scene.camera.width * scene.camera.height) as f32;
    let full = MisConsts::new(2.0, true, true, 0.01 * scene.radius, n_light);
    // Merging weights computed as if merging were off, merges still counted.
    let broken = MisConsts { vm_weight: 0.0, ..full };
    let mut sampler = Sampler::new(11, 0, 0, 0);
    let mut worst = 0.0f64;
    let mut n = 0;
    while n < 300 {
        let Some(path) = random_path(&scene, 4, &mut sampler) else { continue };
        worst = worst.max((weight_sum(&scene, &path, &broken, true, true) - 1.0).abs());
        n += 1;
    }
    // 5× the tolerance of the checks above (the run is seeded, so the margin is fixed).
    assert!(worst > 1e-2, "an inconsistent weight went unnoticed (max |sum − 1| = {worst})");
}

/// Whether the light subpath can sample every vertex of `path` towards the camera (a one-sided
/// BSDF can give a camera-sampled direction zero density the other way). Merging-only
/// weights have no connection term to absorb such a path (0 · ∞ in dVCM · vc_weight), so
/// the BPM check leaves them out; the renderer's walk never makes them (it stops there).
fn light_can_sample(scene: &Scene, path: &Path) -> bool {
    let k = path.verts.len() + 1;
    let mut x = vec![path.cam];
    x.extend(path.verts.iter().map(|v| v.si.p));
    x.push(path.light_p);
    (2..k).all(|i| {
        let v = &path.verts[i - 1];
        if v.delta {
            return true;
        }
        let bsdf = &scene.bsdfs[scene.shapes[v.si.shape as usize].bsdf as usize];
        let si = with_wi(&v.si, x[i + 1]);
        let (f, _) = bsdf.pdfs(TransportMode::Importance, &si, (x[i - 1] - x[i]).normalize());
        f > 0.0
    })
}

/// Issue 18: every interior vertex with a merge radius of its own (`transport::mis`'s module
/// documentation), used by every technique for that vertex: VCM (connections and merging)
/// and BPM (merging only, whose dVM runs without the connection terms) still form a
/// partition of unity.
#[test]
fn vcm_weights_sum_to_one_with_per_vertex_radii() {
    for scene in SCENES {
        check_radii(scene, true, true, 2.0, true);
        check_radii(scene, true, true, 1.0, true);
    }
}

/// Merging only: the techniques are the merges (weights of paths that connections alone can
/// sample are not checked here; the sum is over the merges of paths with ≥ 1 non-delta
/// interior vertex), so the sum must be one on its own.
#[test]
fn bpm_weights_sum_to_one_with_per_vertex_radii() {
    for scene in ["cornell_glossy.xml", "cornell_caustic.xml", "reference/glass_envmap.xml"] {
        let scene = load(scene);
        let n_light = (scene.camera.width * scene.camera.height) as f32;
        let c = MisConsts::new(2.0, false, true, 0.01 * scene.radius, n_light);
        let mut sampler = Sampler::new(13, 0, 0, 0);
        let mut n = 0;
        while n < 400 {
            let k = 3 + n % 4;
            let Some(path) = random_path(&scene, k, &mut sampler) else { continue };
            if path.verts.iter().all(|v| v.delta) || !light_can_sample(&scene, &path) {
                continue;
            }
            let radii = random_radii(&scene, k, &mut sampler);
            let sum = weight_sum_radii(&scene, &path, &c, false, true, Radii::Own(&radii));
            assert!((sum - 1.0).abs() < 2e-3, "bpm: merge weights of a {k}-segment path sum to {sum}");
            n += 1;
        }
    }
}

/// The per-vertex test can fail: with the same radii, a light subpath whose recursion keeps
/// the global η, or a merge that changes only its kernel radius and weighs with the global
/// η (the first thing one would write), breaks the partition.
#[test]
fn a_global_eta_on_one_side_breaks_the_partition() {
    let scene = load("cornell_glossy.xml");
    let n_light = (scene.camera.width * scene.camera.height) as f32;
    let c = MisConsts::new(2.0, true, true, 0.01 * scene.radius, n_light);
    let mut sampler = Sampler::new(17, 0, 0, 0);
    let (mut worst_light, mut worst_merge, mut worst_own) = (0.0f64, 0.0f64, 0.0f64);
    let mut n = 0;
    while n < 300 {
        let Some(path) = random_path(&scene, 4, &mut sampler) else { continue };
        let radii = random_radii(&scene, 4, &mut sampler);
        let dev = |r: Radii| (weight_sum_radii(&scene, &path, &c, true, true, r) - 1.0).abs();
        worst_light = worst_light.max(dev(Radii::LightSideGlobal(&radii)));
        worst_merge = worst_merge.max(dev(Radii::MergeWeightGlobal(&radii)));
        worst_own = worst_own.max(dev(Radii::Own(&radii)));
        n += 1;
    }
    eprintln!("max |sum − 1|: own radii {worst_own:.2e}, light side global {worst_light:.2e}, merge weight global {worst_merge:.2e}");
    assert!(worst_own < 2e-3, "the consistent weights do not sum to one ({worst_own})");
    assert!(worst_light > 1e-2, "a light side with the global η went unnoticed ({worst_light})");
    assert!(worst_merge > 1e-2, "a merge weighed with the global η went unnoticed ({worst_merge})");
}
