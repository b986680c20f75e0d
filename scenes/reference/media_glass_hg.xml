<?xml version="1.0" encoding="utf-8"?>
<!-- Issue 16: a dielectric sphere filled with an anisotropic medium (Henyey-Greenstein g = 0.7,
     chromatic sigma_t) on a diffuse floor under an environment map: refraction into and out of
     the medium, TIR inside it, phase sampling with Mitsuba 3's sign convention. Written for
     Mitsuba 3 volpath (tests/reference/media_glass_hg.json). -->
<scene version="3.0.0">
    <default name="spp" value="64"/>
    <default name="res" value="32"/>
    <integrator type="volpath"><integer name="max_depth" value="16"/></integrator>
    <sensor type="perspective">
        <float name="fov" value="35"/>
        <transform name="to_world"><lookat origin="0, 1.3, 4" target="0, 0.6, 0" up="0, 1, 0"/></transform>
        <sampler type="independent"><integer name="sample_count" value="$spp"/></sampler>
        <film type="hdrfilm"><integer name="width" value="$res"/><integer name="height" value="$res"/><rfilter type="box"/></film>
    </sensor>
    <shape type="rectangle">
        <transform name="to_world"><scale value="3"/><rotate x="1" angle="-90"/></transform>
        <bsdf type="diffuse"><rgb name="reflectance" value="0.6, 0.6, 0.6"/></bsdf>
    </shape>
    <shape type="sphere">
        <point name="center" x="0" y="0.7" z="0"/>
        <float name="radius" value="0.7"/>
        <bsdf type="dielectric"><float name="int_ior" value="1.33"/></bsdf>
        <medium type="homogeneous" name="interior">
            <rgb name="sigma_t" value="0.375, 0.625, 1"/>
            <float name="scale" value="4"/>
            <rgb name="albedo" value="0.95, 0.9, 0.8"/>
            <phase type="hg"><float name="g" value="0.7"/></phase>
        </medium>
    </shape>
    <emitter type="envmap">
        <string name="filename" value="../textures/sky.exr"/>
    </emitter>
</scene>
