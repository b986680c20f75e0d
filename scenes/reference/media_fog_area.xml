<?xml version="1.0" encoding="utf-8"?>
<!-- Issue 16: homogeneous fog (rgb sigma_t, isotropic) in a null-bounded box over a diffuse
     floor and back wall, lit by a small area light above it (outside the fog); the camera is
     outside. NEE from medium vertices through the null boundary, phase sampling finding the
     light, MIS between them. Written for Mitsuba 3 volpath (tests/reference/media_fog_area.json). -->
<scene version="3.0.0">
    <default name="spp" value="64"/>
    <default name="res" value="32"/>
    <integrator type="volpath"><integer name="max_depth" value="8"/></integrator>
    <sensor type="perspective">
        <float name="fov" value="40"/>
        <transform name="to_world"><lookat origin="0, 1.2, 4.5" target="0, 0.6, 0" up="0, 1, 0"/></transform>
        <sampler type="independent"><integer name="sample_count" value="$spp"/></sampler>
        <film type="hdrfilm"><integer name="width" value="$res"/><integer name="height" value="$res"/><rfilter type="box"/></film>
    </sensor>
    <medium type="homogeneous" id="fog">
        <rgb name="sigma_t" value="0.6, 0.8, 1.0"/>
        <rgb name="albedo" value="0.9, 0.85, 0.8"/>
    </medium>
    <shape type="rectangle">
        <transform name="to_world"><scale value="3"/><rotate x="1" angle="-90"/></transform>
        <bsdf type="diffuse"><rgb name="reflectance" value="0.7, 0.65, 0.55"/></bsdf>
    </shape>
    <shape type="rectangle">
        <transform name="to_world"><scale value="3"/><translate y="2" z="-1.5"/></transform>
        <bsdf type="diffuse"><rgb name="reflectance" value="0.4, 0.5, 0.6"/></bsdf>
    </shape>
    <shape type="cube">
        <transform name="to_world"><scale x="1.2" y="0.65" z="1.0"/><translate y="0.7"/></transform>
        <bsdf type="null"/>
        <ref name="interior" id="fog"/>
    </shape>
    <shape type="rectangle">
        <transform name="to_world"><scale value="0.3"/><rotate x="1" angle="90"/><translate y="2.2"/></transform>
        <emitter type="area"><rgb name="radiance" value="30"/></emitter>
    </shape>
</scene>
