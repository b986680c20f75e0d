//! The bidirectional family's parameter parser (the table of [`super`]).

use super::{BidirMode, BidirSettings};
use crate::scene::params::ParamSet;
use crate::scene::SceneError;

impl BidirSettings {
    /// `<integrator type="vcm">` (with `mode` vcm, bpm or ppm), `bdpt`, `lighttracer` (and
    /// the names whose type fixes the mode: `bpm`, `vcm:bpm`, `vcm:ppm`), from a parameter set
    /// (XML, `-P`, Python). `mode` is the type's mode; for `vcm` the `mode` parameter picks it.
    pub fn from_params(p: &ParamSet, mode: BidirMode, reads_mode: bool) -> Result<BidirSettings, SceneError> {
        let mode = if reads_mode {
            p.choice(
                "mode",
                BidirMode::Vcm,
                &[("vcm", BidirMode::Vcm), ("bpm", BidirMode::Bpm), ("ppm", BidirMode::Ppm)],
            )?
        } else {
            mode
        };
        let d = BidirSettings::new(mode);
        let mut s = BidirSettings {
            max_depth: p.int_in("max_depth", d.max_depth as i64, -1, i32::MAX as i64)? as i32,
            rr_depth: p.int_in("rr_depth", d.rr_depth as i64, 1, i32::MAX as i64)? as i32,
            hide_emitters: p.bool("hide_emitters", d.hide_emitters)?,
            ..d
        };
        s.mis_power = p.choice("heuristic", 2.0, &[("power", 2.0), ("balance", 1.0)])?;
        if mode == BidirMode::Vcm || mode == BidirMode::Bpm || mode == BidirMode::Ppm {
            let rf = p.float("radius_factor", d.radius_factor)?;
            if !(rf > 0.0) || !rf.is_finite() {
                return Err(p.error_at(
                    "radius_factor",
                    format!("parameter 'radius_factor' of {} is {rf}; expected a finite value > 0", p.what()),
                ));
            }
            let alpha = p.float("alpha", d.alpha)?;
            if !(alpha > 0.0 && alpha <= 1.0) {
                return Err(p.error_at(
                    "alpha",
                    format!("parameter 'alpha' of {} is {alpha}; expected a value in (0, 1]", p.what()),
                ));
            }
            let fs = p.float("footprint_scale", d.footprint_scale)?;
            if !(fs >= 0.0) || !fs.is_finite() {
                return Err(p.error_at(
                    "footprint_scale",
                    format!("parameter 'footprint_scale' of {} is {fs}; expected a finite value ≥ 0", p.what()),
                ));
            }
            s.radius_factor = rf;
            s.alpha = alpha;
            s.footprint_scale = fs;
        }
        Ok(s)
    }
}
