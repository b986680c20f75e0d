<?xml version="1.0" encoding="utf-8"?>
<!-- Issue 16: an area emitter (a small sphere) inside a scattering medium bounded by a null
     sphere, over a diffuse floor: emission attenuated on its way out, NEE from medium vertices
     to an emitter in the same medium, phase-sampled hits on it weighted by MIS. Written for
     Mitsuba 3 volpath (tests/reference/media_emitter_inside.json). -->
<scene version="3.0.0">
    <default name="spp" value="64"/>
    <default name="res" value="32"/>
    <integrator type="volpath"><integer name="max_depth" value="10"/></integrator>
    <sensor type="perspective">
        <float name="fov" value="40"/>
        <transform name="to_world"><lookat origin="0, 1.2, 4" target="0, 0.7, 0" up="0, 1, 0"/></transform>
        <sampler type="independent"><integer name="sample_count" value="$spp"/></sampler>
        <film type="hdrfilm"><integer name="width" value="$res"/><integer name="height" value="$res"/><rfilter type="box"/></film>
    </sensor>
    <medium type="homogeneous" id="smoke">
        <rgb name="sigma_t" value="0.5, 0.65, 0.9"/>
        <float name="scale" value="2"/>
        <float name="albedo" value="0.8"/>
        <phase type="hg"><float name="g" value="-0.3"/></phase>
    </medium>
    <shape type="rectangle">
        <transform name="to_world"><scale value="3"/><rotate x="1" angle="-90"/></transform>
        <bsdf type="diffuse"><rgb name="reflectance" value="0.6, 0.6, 0.6"/></bsdf>
    </shape>
    <shape type="sphere">
        <point name="center" x="0" y="0.8" z="0"/>
        <float name="radius" value="0.8"/>
        <bsdf type="null"/>
        <ref name="interior" id="smoke"/>
    </shape>
    <shape type="sphere">
        <point name="center" x="0.15" y="0.9" z="0.1"/>
        <float name="radius" value="0.15"/>
        <ref name="exterior" id="smoke"/>
        <emitter type="area"><rgb name="radiance" value="10, 8, 6"/></emitter>
    </shape>
</scene>
