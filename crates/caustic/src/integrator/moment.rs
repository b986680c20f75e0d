//! `moment` — Mitsuba 3's moment integrator (src/integrators/moment.cpp): renders the image of
//! its first nested integrator and, as extra film channels, every nested integrator's
//! per-pixel mean and second moment of its samples, so that a render carries its own
//! per-sample variance (E[x²] − E[x]²), as Mitsuba's render tests use it.
//!
//! | parameter         | type       | default | meaning |
//! |-------------------|------------|---------|---------|
//! | (nested plugins)  | integrator | —       | one or more per-pixel integrators (`path`, `direct`, `photonmapper`, `aov`, `moment`), sampled in order from one sample stream |
//!
//! Channels, as Mitsuba names them: for each nested integrator called `name` (its `name`
//! attribute, else `_arg_N`), its own channels `name.<channel>`, then `name.X`, `name.Y`,
//! `name.Z` (its radiance in CIE XYZ, converted from linear sRGB as Mitsuba's RGB variants do);
//! then the same list again prefixed `m2_` holding the squares of the samples. The film
//! develops both with its reconstruction filter (Σ w·v / Σ w).

use super::{Integrator, IntegratorSettings};
use crate::geometry::Ray;
use crate::math::{Color, Sampler};
use crate::scene::params::{ParamSet, PluginSpec};
use crate::scene::{Scene, SceneError};

/// Parses a nested integrator's settings (the registry's own parser, passed down so that this
/// layer does not import the registry).
pub type NestedParser<'a> = &'a dyn Fn(&PluginSpec) -> Result<IntegratorSettings, SceneError>;

#[derive(Clone, Debug, PartialEq)]
pub struct MomentSettings {
    /// The nested integrators with their channel names' prefixes.
    pub nested: Vec<(String, IntegratorSettings)>,
}

impl MomentSettings {
    /// `moment`'s nested integrators, each built with `parse`; at least one.
    pub fn from_params(p: &ParamSet, parse: NestedParser) -> Result<MomentSettings, SceneError> {
        let nested = nested_integrators(p, parse)?;
        if nested.is_empty() {
            return Err(p.error(format!(
                "{} needs a nested <integrator> whose samples' moments it records (e.g. <integrator type=\"path\"/>)",
                p.what()
            )));
        }
        Ok(MomentSettings { nested })
    }
}

/// The nested integrators of `moment` or `aov`, parsed; each must be a per-pixel integrator
/// (Mitsuba's: child objects must be sampling integrators).
pub fn nested_integrators(p: &ParamSet, parse: NestedParser) -> Result<Vec<(String, IntegratorSettings)>, SceneError> {
    let mut nested = Vec::new();
    for (name, spec) in p.plugins() {
        let s = parse(spec)?;
        if !s.is_per_pixel() {
            return Err(spec.params.error(format!(
                "{} nests per-pixel integrators only (path, direct, photonmapper, aov, moment); '{}' renders \
                 whole passes (Mitsuba: child objects must be sampling integrators)",
                p.what(),
                s.name()
            )));
        }
        nested.push((name, s));
    }
    Ok(nested)
}

/// Linear sRGB to CIE XYZ (D65), Mitsuba's `srgb_to_xyz`.
#[inline]
pub fn srgb_to_xyz(c: Color) -> [f32; 3] {
    [
        0.412453 * c.r + 0.357580 * c.g + 0.180423 * c.b,
        0.212671 * c.r + 0.715160 * c.g + 0.072169 * c.b,
        0.019334 * c.r + 0.119193 * c.g + 0.950227 * c.b,
    ]
}

/// The moment integrator with its nested integrators built.
#[derive(Debug)]
pub struct MomentIntegrator {
    pub nested: Vec<(String, Integrator)>,
    /// Channels of each nested integrator (its own, before its X, Y, Z).
    counts: Vec<usize>,
}

impl MomentIntegrator {
    pub fn new(nested: Vec<(String, Integrator)>) -> MomentIntegrator {
        let counts = nested.iter().map(|(_, i)| i.channel_names().len()).collect();
        MomentIntegrator { nested, counts }
    }

    /// Mitsuba's channel names (the module's table).
    pub fn channel_names(&self) -> Vec<String> {
        let mut names = Vec::new();
        for (name, integrator) in &self.nested {
            names.extend(integrator.channel_names().into_iter().map(|c| format!("{name}.{c}")));
            names.extend(["X", "Y", "Z"].map(|c| format!("{name}.{c}")));
        }
        let squares: Vec<String> = names.iter().map(|n| format!("m2_{n}")).collect();
        names.extend(squares);
        names
    }

    /// Samples every nested integrator along `ray` (one sample stream, in order), writes the
    /// channels into `channels` (as many as [`Self::channel_names`]) and returns the first
    /// one's radiance.
    pub fn sample(&self, scene: &Scene, ray: &Ray, sampler: &mut Sampler, channels: &mut [f32]) -> Color {
        let half = channels.len() / 2;
        let (first, squares) = channels.split_at_mut(half);
        let mut result = Color::BLACK;
        let mut at = 0;
        for (i, ((_, integrator), &k)) in self.nested.iter().zip(&self.counts).enumerate() {
            let l = integrator.sample(scene, ray, sampler, &mut first[at..at + k]);
            let l = if l.is_valid() { l } else { Color::BLACK };
            first[at + k..at + k + 3].copy_from_slice(&srgb_to_xyz(l));
            for j in at..at + k + 3 {
                squares[j] = first[j] * first[j];
            }
            at += k + 3;
            if i == 0 {
                result = l;
            }
        }
        result
    }
}
