//! Scenes embedded in the binary.

/// The default scene: a Cornell box with a glass sphere lit by a small area light
/// (`scenes/cornell_caustic.xml`).
pub const DEFAULT_SCENE_XML: &str = include_str!("../../../../scenes/cornell_caustic.xml");
/// Name used in messages for the embedded default scene.
pub const DEFAULT_SCENE_NAME: &str = "<built-in cornell_caustic.xml>";
