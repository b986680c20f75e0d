//! Named values of Mitsuba scenes: indices of refraction by material name. (Spectra are
//! reduced to RGB by `math::spectrum`, as Mitsuba's RGB variants reduce them.)

/// Mitsuba's table of named indices of refraction (`include/mitsuba/render/ior.h`).
pub const IOR_TABLE: &[(&str, f32)] = &[
    ("vacuum", 1.0),
    ("helium", 1.000036),
    ("hydrogen", 1.000132),
    ("air", 1.000277),
    ("carbon dioxide", 1.00045),
    ("water", 1.3330),
    ("acetone", 1.36),
    ("ethanol", 1.361),
    ("carbon tetrachloride", 1.461),
    ("glycerol", 1.4729),
    ("benzene", 1.501),
    ("silicone oil", 1.52045),
    ("bromine", 1.661),
    ("water ice", 1.31),
    ("fused quartz", 1.458),
    ("pyrex", 1.470),
    ("acrylic glass", 1.49),
    ("polypropylene", 1.49),
    ("bk7", 1.5046),
    ("sodium chloride", 1.544),
    ("amber", 1.55),
    ("pet", 1.5750),
    ("diamond", 2.419),
];

/// Index of refraction of a named material (case-insensitive).
pub fn ior_by_name(name: &str) -> Option<f32> {
    let lower = name.trim().to_ascii_lowercase();
    IOR_TABLE.iter().find(|(n, _)| *n == lower).map(|&(_, v)| v)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ior_names() {
        assert_eq!(ior_by_name("BK7"), Some(1.5046));
        assert_eq!(ior_by_name("acrylic glass"), Some(1.49));
        assert_eq!(ior_by_name("unobtainium"), None);
    }
}
