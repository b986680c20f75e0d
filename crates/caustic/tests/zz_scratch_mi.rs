use caustic::light::Envmap;
use caustic::math::{Color, Transform};
use caustic::texture::Bitmap;
use glam::Vec3;
use std::sync::Arc;
#[test]
fn matches_mitsuba() {
    let (w, h) = (5usize, 4usize);
    let mut data = vec![];
    for y in 0..h { for x in 0..w { data.push(Color::new(1.0 + x as f32 + 0.1 * y as f32, 0.5 + (y * y) as f32, 0.3 + 0.2 * (x * y) as f32)); } }
    let env = Envmap::new(Arc::new(Bitmap::new(w, h, data)), 1.7, Transform::rotate(Vec3::new(1.0, 2.0, 0.5), 37.0).unwrap());
    let txt = std::fs::read_to_string("/tmp/mi_env.txt").unwrap();
    let mut worst = 0.0f32;
    for line in txt.lines() {
        let v: Vec<f32> = line.split_whitespace().map(|s| s.parse().unwrap()).collect();
        let d = Vec3::new(v[0], v[1], v[2]);
        let got = env.radiance(d);
        let e = (got.r - v[3]).abs().max((got.g - v[4]).abs()).max((got.b - v[5]).abs());
        worst = worst.max(e);
    }
    println!("worst abs diff vs mitsuba: {worst}");
    assert!(worst < 1e-3);
}
