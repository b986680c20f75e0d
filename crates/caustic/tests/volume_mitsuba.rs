//! `gridvolume` lookups against Mitsuba 3 itself: the expected values in
//! `tests/volume_mitsuba/expected.txt` are Mitsuba 3.9.1's `eval` (scalar_rgb) of the two
//! grids beside it, for every filter_type × wrap_mode, with and without use_grid_bbox and a
//! to_world, at points inside and outside the unit cube (regenerate with
//! `bench/.venv/bin/python bench/volume_mitsuba_reference.py`).

use caustic::math::{Color, Transform};
use caustic::medium::volume::{FilterType, Volume, VolumeGrid, WrapMode};
use glam::Vec3;
use std::path::Path;

#[test]
fn gridvolume_lookups_match_mitsuba() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/volume_mitsuba");
    let text = std::fs::read_to_string(dir.join("expected.txt")).unwrap();
    let mut checked = 0;
    for line in text.lines().filter(|l| !l.starts_with('#') && !l.trim().is_empty()) {
        let (lhs, rhs) = line.split_once(" -> ").unwrap();
        let f: Vec<&str> = lhs.split_whitespace().collect();
        let num = |s: &str| s.parse::<f32>().unwrap();
        let filter = match f[1] {
            "trilinear" => FilterType::Trilinear,
            _ => FilterType::Nearest,
        };
        let wrap = match f[2] {
            "clamp" => WrapMode::Clamp,
            "repeat" => WrapMode::Repeat,
            _ => WrapMode::Mirror,
        };
        let to_world = if f[4] == "none" {
            Transform::IDENTITY
        } else {
            let v: Vec<f32> = f[4].split(',').map(num).collect();
            Transform::translate(Vec3::new(v[3], v[4], v[5]))
                .after(&Transform::scale(Vec3::new(v[0], v[1], v[2])).unwrap())
        };
        let grid = VolumeGrid::read(&dir.join(f[0])).unwrap();
        let vol = Volume::grid(grid, filter, wrap, &to_world, f[3] == "1", None).unwrap();
        let p = Vec3::new(num(f[5]), num(f[6]), num(f[7]));
        let e: Vec<f32> = rhs.split_whitespace().map(num).collect();
        let expected = Color::new(e[0], e[1], e[2]);
        let got = vol.eval(p);
        let err = (got - expected).map(f32::abs).max_component();
        assert!(err <= 2e-5 * (1.0 + expected.max_component()), "{line}: caustic gives {got:?}");
        checked += 1;
    }
    assert!(checked >= 200, "only {checked} lookups in the fixture");
}
