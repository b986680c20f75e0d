//! Mitsuba 3's `bumpmap` (`bsdf::bump_map`): the bumped shading frame is orthonormal and on
//! the shading side, a height without gradient gives the nested BSDF, and the bitmap gradient
//! (Mitsuba's `eval_1_grad`) is the derivative of the bitmap lookup. Agreement of whole images
//! with Mitsuba: `scenes/reference/bumpmap.xml` in `mitsuba_reference.rs`.

use caustic::bsdf::{Bsdf, BumpMap, Diffuse, TransportMode};
use caustic::geometry::SurfaceInteraction;
use caustic::math::{Color, Frame};
use caustic::texture::{Bitmap, Texture};
use glam::{Vec2, Vec3};
use std::sync::Arc;
/// A hit on a tilted frame with non-orthogonal, unnormalised dp/du and dp/dv.
fn hit(wi_world: Vec3) -> SurfaceInteraction {
    let n = Vec3::new(0.2, -0.3, 0.9).normalize();
    let mut si = SurfaceInteraction::with_local_frame(Vec3::Z);
    si.ng = n;
    si.sh_frame = Frame::from_normal_tangent(n, Vec3::new(1.0, 0.4, 0.0));
    si.dp_du = si.sh_frame.s * 2.5;
    si.dp_dv = (si.sh_frame.t + si.sh_frame.s * 0.3) * 1.7;
    si.uv = Vec2::new(0.37, 0.61);
    si.wi = si.sh_frame.to_local(wi_world.normalize());
    si
}

fn ramp_bitmap() -> Arc<Bitmap> {
    let (w, h) = (8, 8);
    let data = (0..w * h)
        .map(|i| {
            let (x, y) = ((i % w) as f32, (i / w) as f32);
            Color::splat(0.5 + 0.3 * (x * 0.9).sin() * (y * 0.7).cos())
        })
        .collect();
    Arc::new(Bitmap::new(w, h, data))
}

fn diffuse() -> Bsdf {
    Bsdf::Diffuse(Diffuse::new(Texture::constant(0.6)))
}

#[test]
fn bumped_frame_is_orthonormal_and_faces_the_geometric_normal() {
    for scale in [0.01, 0.3, 5.0] {
        let b = BumpMap::new(Texture::Bitmap(ramp_bitmap()), scale, diffuse());
        for wi in [Vec3::new(0.1, 0.2, 1.0), Vec3::new(-0.8, 0.3, 0.2), Vec3::new(0.5, -0.5, 0.7)] {
            let si = hit(wi);
            let (psi, f) = b.perturb(&si);
            for (a, bb) in [(f.s, f.t), (f.t, f.n), (f.n, f.s)] {
                assert!(a.dot(bb).abs() < 1e-5, "scale {scale}: not orthogonal");
            }
            for v in [f.s, f.t, f.n] {
                assert!((v.length() - 1.0).abs() < 1e-5, "scale {scale}: not unit");
            }
            assert!((f.s.cross(f.t) - f.n).length() < 1e-5, "scale {scale}: left-handed");
            let ws = psi.sh_frame;
            assert!((ws.s.cross(ws.t) - ws.n).length() < 1e-5);
            assert!(f.n.z > 0.0, "scale {scale}: the bumped normal left the shading side");
        }
    }
    // A visible slope bends the normal.
    let b = BumpMap::new(Texture::Bitmap(ramp_bitmap()), 0.3, diffuse());
    assert!(b.perturb(&hit(Vec3::Z)).1.n.z < 0.999);
}

#[test]
fn zero_height_gives_the_nested_bsdf() {
    let nested = diffuse();
    for height in [Texture::constant(0.0), Texture::constant(0.7)] {
        let b = BumpMap::new(height, 2.0, nested.clone());
        let si = hit(Vec3::new(0.3, 0.1, 1.0));
        let (_, f) = b.perturb(&si);
        let bumped = Bsdf::BumpMap(b);
        assert!((f.n - Vec3::Z).length() < 1e-6, "{:?}", f.n);
        for wo in [Vec3::new(0.2, -0.4, 0.9), Vec3::new(-0.7, 0.1, 0.3)] {
            let wo = si.to_world(wo.normalize());
            let (a, e) = (bumped.eval(TransportMode::Radiance, &si, wo), nested.eval(TransportMode::Radiance, &si, wo));
            assert!(e.max_component() > 0.0);
            assert!((a - e).max_component().abs() < 1e-6 && (e - a).max_component().abs() < 1e-6, "{a:?} vs {e:?}");
            let (pa, pe) = (bumped.pdf(TransportMode::Radiance, &si, wo), nested.pdf(TransportMode::Radiance, &si, wo));
            assert!((pa - pe).abs() < 1e-6 * pe.max(1.0));
        }
    }
}

/// Mitsuba's bitmap `eval_1_grad` is the derivative of its bilinear lookup: central
/// differences of `eval_1` agree inside a texel cell (with a uv transform).
#[test]
fn bitmap_gradient_is_the_derivative_of_the_lookup() {
    use caustic::texture::bitmap::Sampling;
    let bm = (*ramp_bitmap()).clone();
    let sampling = Sampling { to_uv: [2.0, 0.0, 0.1, 0.0, 3.0, -0.2], ..Sampling::default() };
    let tex = Texture::Bitmap(Arc::new(bm.with_sampling(sampling)));
    let h = 1e-4;
    for uv in [Vec2::new(0.31, 0.42), Vec2::new(0.77, 0.13), Vec2::new(0.05, 0.93)] {
        let g = tex.eval_1_grad(uv);
        let fd = Vec2::new(
            (tex.eval_1(uv + Vec2::new(h, 0.0)) - tex.eval_1(uv - Vec2::new(h, 0.0))) / (2.0 * h),
            (tex.eval_1(uv + Vec2::new(0.0, h)) - tex.eval_1(uv - Vec2::new(0.0, h))) / (2.0 * h),
        );
        assert!((g - fd).length() < 2e-2 * fd.length().max(1.0), "{uv:?}: {g:?} vs {fd:?}");
    }
}

/// dp/du, dp/dv and uv of hits on a rotated sphere (Mitsuba's 2π·r and π·r factors), a
/// scaled, rotated disk and a rectangle mesh (from its uv), as Mitsuba 3.9.1 computes them
/// (`shape.ray_intersect(ray)`: si.t, si.dp_du, si.dp_dv, si.uv; rays from (0, 0, 3)).
#[test]
fn hit_derivatives_match_mitsuba() {
    use caustic::geometry::Ray;
    use caustic::scene::xml::{load_str, LoadOptions};
    let shapes = [
        (
            "sphere",
            r#"<shape type="sphere"><float name="radius" value="0.7"/><transform name="to_world"><rotate x="1" angle="-70"/><rotate y="1" angle="30"/><translate x="0.1" y="0.2" z="0.3"/></transform></shape>"#,
        ),
        (
            "disk",
            r#"<shape type="disk"><transform name="to_world"><scale value="0.45"/><rotate x="1" angle="-60"/><translate x="0.2" y="-0.1" z="0.1"/></transform></shape>"#,
        ),
        (
            "rectangle",
            r#"<shape type="rectangle"><transform name="to_world"><scale x="0.6" y="0.8"/><rotate y="1" angle="-25"/><translate x="0.1" y="0.05"/></transform></shape>"#,
        ),
    ];
    // (shape, direction, t, dp_du, dp_dv, uv) from Mitsuba 3.9.1.
    type Hit = (&'static str, [f32; 3], f32, [f32; 3], [f32; 3], [f32; 2]);
    #[rustfmt::skip]
    #[allow(clippy::excessive_precision)]
    let expected: [Hit; 6] = [
        ("sphere", [0.05, 0.1, -1.0], 2.0124612, [4.132984, -0.752142, 0.000000], [-0.393739, -2.163579, 0.000000], [0.662315, 0.404281]),
        ("sphere", [-0.2, 0.15, -1.0], 2.3798990, [2.037181, -1.465784, 3.474053], [-0.792920, -2.014719, -0.385089], [0.501011, 0.427858]),
        ("disk", [0.07, -0.03, -1.0], 2.9298644, [0.080577, 0.221363, -0.383413], [-0.155293, 0.014132, -0.024477], [0.055826, 0.221347]),
        ("disk", [0.1, -0.05, -1.0], 2.8458917, [0.318198, -0.159099, 0.275567], [0.520416, 0.260209, -0.450695], [0.260300, 0.875000]),
        ("rectangle", [0.05, 0.1, -1.0], 2.9957657, [1.087569, 0.000000, 0.507142], [0.000000, 1.600000, 0.000000], [0.544927, 0.654826]),
        ("rectangle", [-0.02, 0.02, -1.0], 3.0765414, [1.087569, 0.000000, 0.507142], [0.000000, 1.600000, 0.000000], [0.351498, 0.507191]),
    ];
    for (name, shape) in shapes {
        let xml = format!(r#"<scene version="3.0.0">{shape}</scene>"#);
        let scene = load_str(&xml, name, std::path::Path::new("."), &LoadOptions::default()).expect("scene").scene;
        for &(_, d, t, du, dv, uv) in expected.iter().filter(|e| e.0 == name) {
            let ray = Ray::new(Vec3::new(0.0, 0.0, 3.0), Vec3::from(d).normalize());
            let si = scene.intersect_with_uv(&ray).expect("a hit");
            // Untextured: the plain query leaves the sphere's uv out and nothing else.
            let plain = scene.intersect(&ray).expect("a hit");
            assert_eq!(
                (plain.t, plain.dp_du, plain.dp_dv, plain.sh_frame.s),
                (si.t, si.dp_du, si.dp_dv, si.sh_frame.s)
            );
            let close = |a: Vec3, b: [f32; 3]| (a - Vec3::from(b)).length() < 2e-4 * Vec3::from(b).length().max(1.0);
            assert!((si.t - t).abs() < 1e-4, "{name}: t {} vs {t}", si.t);
            assert!(close(si.dp_du, du), "{name}: dp_du {:?} vs {du:?}", si.dp_du);
            assert!(close(si.dp_dv, dv), "{name}: dp_dv {:?} vs {dv:?}", si.dp_dv);
            assert!((si.uv - Vec2::from(uv)).length() < 1e-4, "{name}: uv {:?} vs {uv:?}", si.uv);
        }
    }
}

/// Spheres skip their uv only where nothing reads it: a textured BSDF or a textured emitter
/// gets it from the plain query (and on emitter samples), an untextured sphere gets it from
/// `intersect_with_uv` only.
#[test]
fn sphere_uv_is_computed_where_a_texture_reads_it() {
    use caustic::geometry::Ray;
    use caustic::scene::xml::{load_str, LoadOptions};
    let checker = r#"<texture type="checkerboard" name="reflectance"/>"#;
    let cases = [
        (format!(r#"<bsdf type="diffuse">{checker}</bsdf>"#), true),
        (
            r#"<bsdf type="dielectric"/><emitter type="area"><texture type="checkerboard" name="radiance"/></emitter>"#
                .to_string(),
            true,
        ),
        (
            r#"<bsdf type="dielectric"/><emitter type="area"><rgb name="radiance" value="1"/></emitter>"#.to_string(),
            false,
        ),
        (r#"<bsdf type="diffuse"/>"#.to_string(), false),
    ];
    for (inner, textured) in cases {
        let xml = format!(
            r#"<scene version="3.0.0"><shape type="sphere"><float name="radius" value="0.7"/>{inner}</shape></scene>"#
        );
        let scene = load_str(&xml, "uv", std::path::Path::new("."), &LoadOptions::default()).expect("scene").scene;
        let ray = Ray::new(Vec3::new(0.1, 0.2, 3.0), -Vec3::Z);
        let full = scene.intersect_with_uv(&ray).expect("a hit");
        assert!(full.uv.length() > 0.1, "{inner}: {:?}", full.uv);
        let plain = scene.intersect(&ray).expect("a hit");
        assert_eq!(plain.uv == full.uv, textured, "{inner}: {:?} vs {:?}", plain.uv, full.uv);
        assert_eq!(scene.shapes[0].uv_needed, textured, "{inner}");
        let ds = scene.shapes[0].sample_direction(Vec3::new(0.0, 0.0, 3.0), Vec2::new(0.3, 0.6)).expect("a sample");
        assert_eq!(ds.uv != Vec2::ZERO, textured, "{inner}: sample uv {:?}", ds.uv);
    }
}
