<?xml version="1.0" encoding="utf-8"?>
<!-- A sphere's (u, v) turns with its to_world, as Mitsuba 3 computes them in object space:
     checkerboard spheres rotated (and one mirrored and scaled) about different axes, lit by an
     area light. Written for Mitsuba 3 (its reference: tests/reference/sphere_uv.json). -->
<scene version="3.0.0">
    <default name="spp" value="64"/>
    <default name="res" value="32"/>
    <integrator type="path"><integer name="max_depth" value="3"/></integrator>
    <sensor type="perspective">
        <float name="fov" value="40"/>
        <transform name="to_world"><lookat origin="0, 1.2, 5" target="0, 0.4, 0" up="0, 1, 0"/></transform>
        <sampler type="independent"><integer name="sample_count" value="$spp"/></sampler>
        <film type="hdrfilm"><integer name="width" value="$res"/><integer name="height" value="$res"/><rfilter type="box"/></film>
    </sensor>
    <texture type="checkerboard" id="checks">
        <rgb name="color0" value="0.8, 0.75, 0.6"/>
        <rgb name="color1" value="0.1, 0.2, 0.5"/>
        <transform name="to_uv"><scale x="8" y="4"/></transform>
    </texture>
    <bsdf type="diffuse" id="checked"><ref name="reflectance" id="checks"/></bsdf>
    <shape type="rectangle">
        <transform name="to_world"><scale value="4"/><rotate x="1" angle="-90"/><translate y="-0.4"/></transform>
        <bsdf type="diffuse"><rgb name="reflectance" value="0.5"/></bsdf>
    </shape>
    <shape type="rectangle">
        <transform name="to_world"><scale value="1.5"/><rotate x="1" angle="90"/><translate y="3.5" z="1"/></transform>
        <emitter type="area"><rgb name="radiance" value="3"/></emitter>
    </shape>
    <shape type="sphere">
        <transform name="to_world"><rotate x="1" angle="-90"/><translate x="-1.3" y="0.4"/></transform>
        <float name="radius" value="0.6"/><ref id="checked"/>
    </shape>
    <shape type="sphere">
        <transform name="to_world"><rotate x="1" angle="35"/><rotate z="1" angle="50"/><translate y="0.4"/></transform>
        <float name="radius" value="0.6"/><ref id="checked"/>
    </shape>
    <shape type="sphere">
        <transform name="to_world"><scale x="-0.6" y="0.6" z="0.6"/><rotate y="1" angle="70"/><translate x="1.3" y="0.4"/></transform>
        <ref id="checked"/>
    </shape>
</scene>
