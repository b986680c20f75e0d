//! Photon map benches (placeholder while being written).
fn main() {}
