//! Photon maps (Jensen 2001; Jensen & Christensen, SIGGRAPH 2000 course 8): the compact stored
//! [`Photon`], a left-balanced [`KdTree`] with k-nearest and fixed-radius queries, and the
//! density-estimation [`Kernel`]s with the [`radiance_estimate`] over a query's photons.
//!
//! Typical use by an integrator:
//! ```
//! use caustic::photon::{radiance_estimate, EstimateSettings, KdTree, KnnHeap, Photon};
//! use caustic::{math::INV_PI, Color};
//! use glam::Vec3;
//!
//! // Photon tracing stores photons (here: 1000 photons on the unit square, total flux 1).
//! let photons: Vec<Photon> = (0..1000)
//!     .map(|i| {
//!         let (x, y) = ((i % 40) as f32 / 40.0, (i / 40) as f32 / 25.0);
//!         Photon::new(Vec3::new(x, y, 0.0), Vec3::Z, Vec3::Z, Color::splat(1e-3), 1)
//!     })
//!     .collect();
//! let map = KdTree::build(photons);
//!
//! // One KnnHeap per thread, reused for every lookup: no allocation per query.
//! let mut found = KnnHeap::new(50);
//! map.k_nearest(Vec3::new(0.5, 0.5, 0.0), 0.1 * 0.1, &mut found);
//! let albedo = Color::splat(0.8);
//! let l = radiance_estimate(&map, &found, Vec3::Z, &EstimateSettings::default(), |p| albedo * INV_PI * p.flux());
//! assert!(l.r > 0.0);
//! ```

pub mod differential;
pub mod estimate;
pub mod precomputed;
pub mod projection;
pub mod record;
pub mod tracer;

pub use crate::spatial::density::Kernel;
pub use crate::spatial::kdtree::{KdPoint, KdTree, KnnHeap, Neighbor};
pub use estimate::{radiance_estimate, EstimateSettings};
pub use record::Photon;
pub use tracer::{trace_photons, PhotonMaps, PhotonTraceSettings, TraceProgress, TraceStats};
