<?xml version="1.0" encoding="utf-8"?>
<!-- Furnace check: a diffuse sphere of albedo 0.5 under a constant environment of radiance 1.
     The sphere is convex, so every bounce leaves it and sees the environment: every pixel on the
     sphere has the value 0.5 exactly (any integrator, any max_depth >= 2); the background is 1. -->
<scene version="3.0.0">
    <default name="spp" value="64"/>
    <default name="res" value="64"/>

    <integrator type="path"/>

    <sensor type="perspective">
        <float name="fov" value="30"/>
        <transform name="to_world">
            <lookat origin="0, 0, 5" target="0, 0, 0" up="0, 1, 0"/>
        </transform>
        <sampler type="independent">
            <integer name="sample_count" value="$spp"/>
        </sampler>
        <film type="hdrfilm">
            <integer name="width" value="$res"/>
            <integer name="height" value="$res"/>
            <rfilter type="box"/>
        </film>
    </sensor>

    <shape type="sphere">
        <float name="radius" value="1"/>
        <bsdf type="diffuse">
            <rgb name="reflectance" value="0.5"/>
        </bsdf>
    </shape>

    <emitter type="constant">
        <rgb name="radiance" value="1"/>
    </emitter>
</scene>
