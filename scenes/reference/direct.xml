<?xml version="1.0" encoding="utf-8"?>
<!-- Issue 14 section 5: Mitsuba 3's `direct` integrator (emitter and BSDF samples combined by
     the power heuristic over the sample counts) on a glossy floor and a diffuse sphere lit by
     an area light and a point light. Written for Mitsuba 3 (its reference:
     crates/caustic/tests/reference/direct.json; -D es=/bs= pick the sample split). -->
<scene version="3.0.0">
    <default name="spp" value="64"/>
    <default name="res" value="32"/>
    <default name="es" value="1"/>
    <default name="bs" value="1"/>
    <integrator type="direct">
        <integer name="emitter_samples" value="$es"/>
        <integer name="bsdf_samples" value="$bs"/>
    </integrator>
    <sensor type="perspective">
        <float name="fov" value="45"/>
        <transform name="to_world"><lookat origin="0, 2, 4" target="0, 0.3, 0" up="0, 1, 0"/></transform>
        <sampler type="independent"><integer name="sample_count" value="$spp"/></sampler>
        <film type="hdrfilm">
            <integer name="width" value="$res"/>
            <integer name="height" value="$res"/>
            <rfilter type="box"/>
        </film>
    </sensor>
    <shape type="rectangle">
        <transform name="to_world"><scale value="3"/><rotate x="1" angle="-90"/></transform>
        <bsdf type="roughconductor">
            <string name="material" value="Au"/>
            <float name="alpha" value="0.2"/>
        </bsdf>
    </shape>
    <shape type="sphere">
        <point name="center" x="-0.3" y="0.5" z="0"/>
        <float name="radius" value="0.5"/>
        <bsdf type="diffuse"><rgb name="reflectance" value="0.2, 0.5, 0.7"/></bsdf>
    </shape>
    <shape type="rectangle">
        <transform name="to_world"><scale value="0.5"/><rotate x="1" angle="90"/><translate x="0.6" y="2" z="0.3"/></transform>
        <emitter type="area"><rgb name="radiance" value="6"/></emitter>
    </shape>
    <emitter type="point">
        <point name="position" x="1.2" y="1" z="1.5"/>
        <rgb name="intensity" value="1.5"/>
    </emitter>
</scene>
