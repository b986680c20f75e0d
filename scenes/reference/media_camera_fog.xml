<?xml version="1.0" encoding="utf-8"?>
<!-- Issue 16: the camera inside fog: the whole scene sits in a null sphere filled with a thin
     homogeneous medium that the sensor references; diffuse floor and a diffuse sphere lit by a
     rectangular area light, everything inside the fog. Written for Mitsuba 3 volpath
     (tests/reference/media_camera_fog.json). -->
<scene version="3.0.0">
    <default name="spp" value="64"/>
    <default name="res" value="32"/>
    <integrator type="volpath"><integer name="max_depth" value="8"/></integrator>
    <medium type="homogeneous" id="fog">
        <float name="sigma_t" value="0.25"/>
        <rgb name="albedo" value="0.9, 0.9, 0.95"/>
        <phase type="hg"><float name="g" value="0.5"/></phase>
    </medium>
    <sensor type="perspective">
        <float name="fov" value="45"/>
        <transform name="to_world"><lookat origin="0, 1.2, 4" target="0, 0.6, 0" up="0, 1, 0"/></transform>
        <sampler type="independent"><integer name="sample_count" value="$spp"/></sampler>
        <film type="hdrfilm"><integer name="width" value="$res"/><integer name="height" value="$res"/><rfilter type="box"/></film>
        <ref id="fog"/>
    </sensor>
    <shape type="sphere">
        <float name="radius" value="8"/>
        <bsdf type="null"/>
        <ref name="interior" id="fog"/>
    </shape>
    <shape type="rectangle">
        <transform name="to_world"><scale value="4"/><rotate x="1" angle="-90"/></transform>
        <bsdf type="diffuse"><rgb name="reflectance" value="0.7, 0.65, 0.55"/></bsdf>
        <ref name="exterior" id="fog"/>
    </shape>
    <shape type="sphere">
        <point name="center" x="-0.4" y="0.5" z="0"/>
        <float name="radius" value="0.5"/>
        <bsdf type="diffuse"><rgb name="reflectance" value="0.3, 0.5, 0.7"/></bsdf>
        <ref name="exterior" id="fog"/>
    </shape>
    <shape type="rectangle">
        <transform name="to_world"><scale value="0.4"/><rotate x="1" angle="90"/><translate x="0.5" y="2.4"/></transform>
        <emitter type="area"><rgb name="radiance" value="20"/></emitter>
        <ref name="exterior" id="fog"/>
    </shape>
</scene>
