//! Microfacet distributions (work in progress).

/// Which normal distribution function a rough BSDF uses.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum MicrofacetType {
    Beckmann,
    Ggx,
}
