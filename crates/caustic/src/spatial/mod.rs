//! Spatial structures over points, generic over the record they store, and the density kernels
//! of the estimates made with them: the photon maps' left-balanced kd-tree ([`kdtree`], Jensen
//! 2001), the hash grid of the progressive and bidirectional estimators ([`hashgrid`], after
//! SmallVCM), the kernels ([`density`]) and the BVH over photon footprints
//! ([`footprint_bvh`], photon differentials). Beam BVHs and the volumetric queries are in [`beams`] (the spatial layer of
//! issue 15's layering: below the photon records and the estimators, above the scene).

pub mod beams;
pub mod density;
pub mod footprint_bvh;
pub mod hashgrid;
pub mod kdtree;

pub use density::Kernel;
pub use hashgrid::HashGrid;
pub use kdtree::{KdPoint, KdTree, KnnHeap, Neighbor};
