<?xml version="1.0" encoding="utf-8"?>
<!-- Issue 16: a spot light shining through a rough dielectric sphere filled with a scattering
     medium onto a diffuse floor. Next-event estimation at the rough boundary from inside the
     medium must start the shadow ray in the medium on the light's side (Mitsuba 3 issue #538),
     and from medium vertices the shadow ray is blocked by the non-null boundary. Written for
     Mitsuba 3 volpath (tests/reference/media_spot_rough.json). -->
<scene version="3.0.0">
    <default name="spp" value="64"/>
    <default name="res" value="32"/>
    <integrator type="volpath"><integer name="max_depth" value="12"/></integrator>
    <sensor type="perspective">
        <float name="fov" value="40"/>
        <transform name="to_world"><lookat origin="0, 1.1, 4" target="0, 0.5, 0" up="0, 1, 0"/></transform>
        <sampler type="independent"><integer name="sample_count" value="$spp"/></sampler>
        <film type="hdrfilm"><integer name="width" value="$res"/><integer name="height" value="$res"/><rfilter type="box"/></film>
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
        <point name="center" x="0" y="0.6" z="0.3"/>
        <float name="radius" value="0.6"/>
        <bsdf type="roughdielectric"><float name="alpha" value="0.5"/><float name="int_ior" value="1.5"/></bsdf>
        <medium type="homogeneous" name="interior">
            <rgb name="sigma_t" value="0.5, 0.75, 1"/>
            <float name="scale" value="1.6"/>
            <float name="albedo" value="0.9"/>
            <phase type="hg"><float name="g" value="0.3"/></phase>
        </medium>
    </shape>
    <emitter type="spot">
        <transform name="to_world"><lookat origin="-0.6, 2.6, 0.8" target="0, 0, -0.2" up="0, 1, 0"/></transform>
        <rgb name="intensity" value="25"/>
        <float name="cutoff_angle" value="35"/>
        <float name="beam_width" value="25"/>
    </emitter>
</scene>
