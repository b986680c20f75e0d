<?xml version="1.0" encoding="utf-8"?>
<!-- Issue 14, section 5: Mitsuba 3's principled BSDF, every lobe, with textured parameters
     (checkerboard base_color on the floor, checkerboard metallic on the middle sphere):
     a rough principled glass sphere, an anisotropic half-metal sphere and Mitsuba's
     documentation example (all lobes at once), on a clear-coated floor before a "flat"
     (fake-subsurface) wall. A large light and a rough glass keep the path tracer's caustics
     from heavy tails that a per-pixel z-test misreads. Written for Mitsuba 3 (its reference:
     tests/reference/principled.json, bench/make_references.sh). -->
<scene version="3.0.0">
    <default name="spp" value="64"/>
    <default name="res" value="32"/>
    <integrator type="path"/>
    <sensor type="perspective">
        <float name="fov" value="40"/>
        <transform name="to_world"><lookat origin="0, 1.3, 4.2" target="0, 0.4, 0" up="0, 1, 0"/></transform>
        <sampler type="independent"><integer name="sample_count" value="$spp"/></sampler>
        <film type="hdrfilm">
            <integer name="width" value="$res"/>
            <integer name="height" value="$res"/>
            <rfilter type="box"/>
        </film>
    </sensor>
    <emitter type="constant"><rgb name="radiance" value="0.25, 0.28, 0.32"/></emitter>
    <shape type="rectangle">
        <transform name="to_world"><scale value="1.3"/><rotate x="1" angle="90"/><translate y="2.6" z="0.6"/></transform>
        <emitter type="area"><rgb name="radiance" value="4.1, 3.6, 3.2"/></emitter>
    </shape>
    <shape type="rectangle">
        <transform name="to_world"><scale value="3"/><rotate x="1" angle="-90"/></transform>
        <bsdf type="principled">
            <texture type="checkerboard" name="base_color">
                <rgb name="color0" value="0.8, 0.7, 0.6"/><rgb name="color1" value="0.15, 0.25, 0.4"/>
                <transform name="to_uv"><scale x="6" y="6"/></transform>
            </texture>
            <float name="roughness" value="0.4"/>
            <float name="clearcoat" value="0.6"/>
            <float name="clearcoat_gloss" value="0.5"/>
            <float name="spec_tint" value="0.3"/>
            <float name="sheen" value="0.5"/>
            <float name="sheen_tint" value="0.5"/>
        </bsdf>
    </shape>
    <shape type="rectangle">
        <transform name="to_world"><scale value="3"/><translate z="-1.4"/></transform>
        <bsdf type="principled">
            <rgb name="base_color" value="0.55, 0.6, 0.7"/>
            <float name="roughness" value="0.8"/>
            <float name="flatness" value="0.8"/>
        </bsdf>
    </shape>
    <shape type="sphere">
        <point name="center" x="-0.95" y="0.45" z="0"/><float name="radius" value="0.45"/>
        <bsdf type="principled">
            <rgb name="base_color" value="0.95, 0.97, 1"/>
            <float name="spec_trans" value="0.9"/>
            <float name="roughness" value="0.6"/>
            <float name="eta" value="1.5"/>
        </bsdf>
    </shape>
    <shape type="sphere">
        <point name="center" x="0" y="0.45" z="0"/><float name="radius" value="0.45"/>
        <bsdf type="principled">
            <rgb name="base_color" value="0.95, 0.64, 0.54"/>
            <texture type="checkerboard" name="metallic">
                <float name="color0" value="1"/><float name="color1" value="0.2"/>
                <transform name="to_uv"><scale x="4" y="2"/></transform>
            </texture>
            <float name="roughness" value="0.35"/>
            <float name="anisotropic" value="0.6"/>
        </bsdf>
    </shape>
    <shape type="sphere">
        <point name="center" x="0.95" y="0.45" z="0"/><float name="radius" value="0.45"/>
        <bsdf type="principled">
            <rgb name="base_color" value="0.8, 0.5, 0.3"/>
            <float name="metallic" value="0.7"/>
            <float name="specular" value="0.6"/>
            <float name="roughness" value="0.45"/>
            <float name="spec_tint" value="0.4"/>
            <float name="anisotropic" value="0.5"/>
            <float name="sheen" value="0.3"/>
            <float name="sheen_tint" value="0.2"/>
            <float name="clearcoat" value="0.6"/>
            <float name="clearcoat_gloss" value="0.3"/>
            <float name="spec_trans" value="0.4"/>
        </bsdf>
    </shape>
</scene>
