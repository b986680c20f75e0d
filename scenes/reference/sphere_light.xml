<?xml version="1.0" encoding="utf-8"?>
<!-- A sphere area light over a floor before a back wall, direct light only (max_depth 2): the
     scene of issue 14, section 1, written for Mitsuba 3. The light's radius r, radiance L and
     centre (cx, cy, cz) are defaults, so the Mitsuba-reference tests render it at several sizes
     and distances (tests/reference/sphere_light_*.json), down to a light almost touching the wall. -->
<scene version="3.0.0">
    <default name="res" value="64"/>
    <default name="spp" value="64"/>
    <default name="r" value="0.03"/>
    <default name="L" value="1500"/>
    <default name="cx" value="-0.6"/>
    <default name="cy" value="2.0"/>
    <default name="cz" value="-1.2"/>
    <integrator type="path"><integer name="max_depth" value="2"/></integrator>
    <sensor type="perspective">
        <string name="fov_axis" value="x"/>
        <float name="fov" value="42"/>
        <transform name="to_world"><lookat origin="0.3, 2.2, 4.2" target="-0.2, 0.25, -0.3" up="0, 1, 0"/></transform>
        <sampler type="independent"><integer name="sample_count" value="$spp"/></sampler>
        <film type="hdrfilm">
            <integer name="width" value="$res"/>
            <integer name="height" value="$res"/>
            <rfilter type="box"/>
        </film>
    </sensor>
    <shape type="rectangle">
        <transform name="to_world"><scale value="4"/><rotate x="1" angle="-90"/></transform>
        <bsdf type="diffuse"><rgb name="reflectance" value="0.7, 0.68, 0.62"/></bsdf>
    </shape>
    <shape type="rectangle">
        <transform name="to_world"><scale value="4"/><translate z="-2" y="0"/></transform>
        <bsdf type="diffuse"><rgb name="reflectance" value="0.5, 0.55, 0.6"/></bsdf>
    </shape>
    <shape type="sphere">
        <point name="center" x="$cx" y="$cy" z="$cz"/>
        <float name="radius" value="$r"/>
        <emitter type="area"><rgb name="radiance" value="$L"/></emitter>
    </shape>
</scene>
