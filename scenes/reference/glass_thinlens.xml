<?xml version="1.0" encoding="utf-8"?>
<!-- Issue 14 section 6: glass_area.xml through a thin lens focused on the glass sphere (the
     back wall and the floor's far half are out of focus), for the bidirectional family's
     lens connection. Written for Mitsuba 3 (its reference: tests/reference/glass_thinlens.json). -->
<scene version="3.0.0">
    <default name="spp" value="64"/>
    <default name="res" value="32"/>
    <integrator type="path"><integer name="max_depth" value="10"/></integrator>
    <sensor type="thinlens">
        <float name="fov" value="40"/>
        <float name="aperture_radius" value="0.12"/>
        <float name="focus_distance" value="3.45"/>
        <transform name="to_world"><lookat origin="0, 1.1, 4" target="0, 0.5, 0" up="0, 1, 0"/></transform>
        <sampler type="independent"><integer name="sample_count" value="$spp"/></sampler>
        <film type="hdrfilm">
            <integer name="width" value="$res"/>
            <integer name="height" value="$res"/>
            <rfilter type="box"/>
        </film>
    </sensor>
    <shape type="rectangle">
        <transform name="to_world"><scale value="3"/><rotate x="1" angle="-90"/></transform>
        <bsdf type="diffuse"><rgb name="reflectance" value="0.7, 0.65, 0.55"/></bsdf>
    </shape>
    <shape type="rectangle">
        <transform name="to_world"><scale value="3"/><translate y="2" z="-1.5"/></transform>
        <bsdf type="diffuse"><rgb name="reflectance" value="0.4, 0.5, 0.6"/></bsdf>
    </shape>
    <shape type="sphere">
        <point name="center" x="0" y="0.6" z="0.6"/>
        <float name="radius" value="0.6"/>
        <bsdf type="dielectric"/>
    </shape>
    <shape type="rectangle">
        <transform name="to_world"><scale value="1.2"/><rotate x="1" angle="90"/><translate y="2.8" z="-0.6"/></transform>
        <emitter type="area"><rgb name="radiance" value="4"/></emitter>
    </shape>
</scene>
