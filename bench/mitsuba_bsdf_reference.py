#!/usr/bin/env python3
"""Writes crates/caustic/tests/bsdf_mitsuba/table.rs: Mitsuba 3's `eval` and `pdf` of BSDFs
given as XML, at fixed direction pairs, in both transport modes (scalar_rgb variant; shading
frame = identity, n = +z, uv = (1/2, 1/2), dp_du = +x, dp_dv = +y). The Rust test
`tests/bsdf_mitsuba.rs` loads the same XML through caustic's loader and compares.

    /tmp/mi/bin/python bench/mitsuba_bsdf_reference.py   # or any Python with mitsuba 3
"""
import math
import os
import sys

import mitsuba as mi
import numpy as np

mi.set_variant("scalar_rgb")

# (name, XML of one <bsdf>): every configuration the test checks.
BSDFS = [
    ("principled default", '<bsdf type="principled"/>'),
    ("principled documentation example", """<bsdf type="principled">
        <rgb name="base_color" value="0.8, 0.5, 0.3"/>
        <float name="metallic" value="0.7"/> <float name="specular" value="0.6"/>
        <float name="roughness" value="0.2"/> <float name="spec_tint" value="0.4"/>
        <float name="anisotropic" value="0.5"/> <float name="sheen" value="0.3"/>
        <float name="sheen_tint" value="0.2"/> <float name="clearcoat" value="0.6"/>
        <float name="clearcoat_gloss" value="0.3"/> <float name="spec_trans" value="0.4"/>
    </bsdf>"""),
    ("principled glass", """<bsdf type="principled">
        <rgb name="base_color" value="0.9, 0.8, 0.7"/>
        <float name="spec_trans" value="0.9"/> <float name="eta" value="1.33"/>
        <float name="roughness" value="0.3"/>
    </bsdf>"""),
    ("principled flat sheen", """<bsdf type="principled">
        <rgb name="base_color" value="0.2, 0.5, 0.8"/>
        <float name="flatness" value="0.6"/> <float name="roughness" value="0.7"/>
        <float name="sheen" value="0.5"/>
    </bsdf>"""),
    ("principled metal", """<bsdf type="principled">
        <rgb name="base_color" value="0.95, 0.64, 0.54"/>
        <float name="metallic" value="1.0"/> <float name="roughness" value="0.35"/>
        <float name="anisotropic" value="0.8"/>
    </bsdf>"""),
    ("principled clearcoat rates", """<bsdf type="principled">
        <rgb name="base_color" value="0.3, 0.6, 0.2"/>
        <float name="clearcoat" value="1.0"/> <float name="clearcoat_gloss" value="0.9"/>
        <float name="spec_tint" value="1.0"/> <float name="roughness" value="0.45"/>
        <float name="diffuse_reflectance_sampling_rate" value="0.5"/>
        <float name="main_specular_sampling_rate" value="2.0"/>
        <float name="clearcoat_sampling_rate" value="3.0"/>
    </bsdf>"""),
    ("principled lobes off", """<bsdf type="principled">
        <float name="metallic" value="0"/> <float name="spec_trans" value="0"/>
        <float name="eta" value="1.7"/> <float name="roughness" value="0.25"/>
    </bsdf>"""),
    ("principled eta one", """<bsdf type="principled">
        <float name="spec_trans" value="0.5"/> <float name="eta" value="1"/>
    </bsdf>"""),
    ("principledthin default", '<bsdf type="principledthin"/>'),
    ("principledthin all lobes", """<bsdf type="principledthin">
        <rgb name="base_color" value="0.7, 0.4, 0.2"/>
        <float name="spec_trans" value="0.6"/> <float name="diff_trans" value="0.8"/>
        <float name="eta" value="1.3"/> <float name="roughness" value="0.3"/>
        <float name="spec_tint" value="0.5"/> <float name="sheen" value="0.4"/>
        <float name="sheen_tint" value="0.5"/> <float name="flatness" value="0.3"/>
        <float name="anisotropic" value="0.4"/>
    </bsdf>"""),
    ("principledthin specular", """<bsdf type="principledthin">
        <float name="spec_trans" value="1.0"/> <float name="roughness" value="0.2"/>
        <float name="eta" value="1.6"/>
        <float name="specular_transmittance_sampling_rate" value="2.0"/>
    </bsdf>"""),
    ("blendbsdf diffuse conductor", """<bsdf type="blendbsdf">
        <float name="weight" value="0.3"/>
        <bsdf type="diffuse"><rgb name="reflectance" value="0.2, 0.5, 0.8"/></bsdf>
        <bsdf type="roughconductor"><string name="distribution" value="ggx"/>
            <float name="alpha" value="0.2"/></bsdf>
    </bsdf>"""),
    ("blendbsdf principled roughdielectric", """<bsdf type="blendbsdf">
        <float name="weight" value="0.6"/>
        <bsdf type="principled"><float name="roughness" value="0.3"/>
            <float name="spec_trans" value="0.3"/></bsdf>
        <bsdf type="roughdielectric"><float name="alpha" value="0.25"/></bsdf>
    </bsdf>"""),
    ("null", '<bsdf type="null"/>'),
    # Issue 14 saw rough plastic differ from Mitsuba by a few tenths of a percent in places:
    # more directions (grazing ones, where the transmittance table is interpolated).
    ("roughplastic beckmann", """<bsdf type="roughplastic"> <float name="alpha" value="0.2"/>
        <rgb name="diffuse_reflectance" value="0.3, 0.5, 0.7"/> <float name="int_ior" value="1.5"/> </bsdf>"""),
    ("roughplastic ggx nonlinear", """<bsdf type="roughplastic"> <string name="distribution" value="ggx"/>
        <float name="alpha" value="0.35"/> <rgb name="diffuse_reflectance" value="0.8, 0.5, 0.1"/>
        <boolean name="nonlinear" value="true"/> </bsdf>"""),
]


def unit(v):
    n = math.sqrt(sum(x * x for x in v))
    return [x / n for x in v]


# (wi, wo) pairs, local frame: both above, through (both ways), both below, near-mirror,
# beyond the critical angle from inside.
PAIRS = [
    ([0.3, 0.2, 0.9], [-0.4, -0.1, 0.8]),
    ([0.7, 0.0, 0.3], [-0.6, 0.2, 0.5]),
    ([0.1, -0.5, 0.6], [0.2, 0.6, 0.4]),
    ([0.5, 0.1, 0.86], [-0.48, -0.12, 0.87]),
    ([0.3, 0.2, 0.9], [-0.2, -0.1, -0.9]),
    ([0.6, 0.0, 0.8], [-0.35, 0.05, -0.93]),
    ([0.5, 0.1, -0.7], [-0.3, 0.0, 0.9]),
    ([0.5, 0.1, -0.7], [-0.45, -0.1, -0.8]),
    ([0.2, 0.1, -0.9], [0.3, 0.2, 0.9]),
    ([0.9, 0.0, -0.3], [-0.9, 0.05, -0.35]),
    ([0.99, 0.0, 0.03], [-0.2, 0.3, 0.9]),
    ([0.3, 0.1, 0.9], [0.98, -0.1, 0.012]),
]


def f32(x):
    s = repr(float(np.float32(x))) if abs(float(x)) < 1e-30 else str(np.float32(x))
    return s if ("." in s or "e" in s) else s + ".0"


def main():
    out = os.path.join(os.path.dirname(__file__), "..", "crates", "caustic", "tests", "bsdf_mitsuba", "table.rs")
    lines = [
        "// Generated by bench/mitsuba_bsdf_reference.py with Mitsuba %s (scalar_rgb); do not edit." % mi.__version__,
        "",
        "/// (index into BSDFS, importance mode, wi, wo, Mitsuba's eval, Mitsuba's pdf).",
        "pub type Reference = (usize, bool, [f32; 3], [f32; 3], [f32; 3], f32);",
        "",
        "/// (name, XML of the BSDF).",
        "pub const BSDFS: &[(&str, &str)] = &[",
    ]
    for name, xml in BSDFS:
        lines.append('    ("%s", r#"%s"#),' % (name, " ".join(xml.split())))
    lines += ["];", "", "#[rustfmt::skip]", "pub const REFERENCE: &[Reference] = &["]
    for k, (name, xml) in enumerate(BSDFS):
        bsdf = mi.load_string(xml.replace("<bsdf ", '<bsdf version="3.0.0" ', 1))
        for importance in (False, True):
            ctx = mi.BSDFContext(mi.TransportMode.Importance if importance else mi.TransportMode.Radiance)
            for wi, wo in PAIRS:
                wi, wo = unit(wi), unit(wo)
                si = mi.SurfaceInteraction3f()
                si.p = [0, 0, 0]
                si.n = [0, 0, 1]
                si.sh_frame = mi.Frame3f([1, 0, 0], [0, 1, 0], [0, 0, 1])
                si.uv = [0.5, 0.5]
                si.dp_du = [1, 0, 0]
                si.dp_dv = [0, 1, 0]
                si.wi = wi
                value = bsdf.eval(ctx, si, mi.Vector3f(wo))
                pdf = bsdf.pdf(ctx, si, mi.Vector3f(wo))
                lines.append(
                    "    (%d, %s, [%s], [%s], [%s], %s),"
                    % (
                        k,
                        "true" if importance else "false",
                        ", ".join(f32(x) for x in wi),
                        ", ".join(f32(x) for x in wo),
                        ", ".join(f32(value[i]) for i in range(3)),
                        f32(pdf),
                    )
                )
    lines += ["];", ""]
    os.makedirs(os.path.dirname(out), exist_ok=True)
    with open(out, "w") as f:
        f.write("\n".join(lines))
    print("wrote", os.path.normpath(out), file=sys.stderr)


if __name__ == "__main__":
    main()
