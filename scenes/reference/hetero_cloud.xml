<?xml version="1.0" encoding="utf-8"?>
<!-- Issue 16: a heterogeneous cloud (volumes/cloud.vol, 32 x 24 x 32, written by
     bench/make_vol_cloud.py) in a null-boundary box, trilinear gridvolume mapped onto the box
     by to_world, Henyey-Greenstein g = 0.6, albedo 0.9, over a diffuse ground, lit by a sun
     (directional) and a dim sky (constant). Optical depth through the core: about 10.
     Written for Mitsuba 3 volpath (its reference: tests/reference/hetero_cloud.json). -->
<scene version="3.0.0">
    <default name="spp" value="64"/>
    <default name="res" value="32"/>
    <default name="scale" value="10"/>
    <integrator type="volpath">
        <integer name="max_depth" value="64"/>
        <integer name="rr_depth" value="5"/>
    </integrator>
    <sensor type="perspective">
        <float name="fov" value="32"/>
        <transform name="to_world"><lookat origin="0.5, 0.7, 3.4" target="0, -0.05, 0" up="0, 1, 0"/></transform>
        <sampler type="independent"><integer name="sample_count" value="$spp"/></sampler>
        <film type="hdrfilm">
            <integer name="width" value="$res"/>
            <integer name="height" value="$res"/>
            <rfilter type="box"/>
        </film>
    </sensor>
    <emitter type="directional">
        <vector name="direction" value="-0.5, -1, -0.3"/>
        <rgb name="irradiance" value="3, 2.8, 2.5"/>
    </emitter>
    <emitter type="constant"><rgb name="radiance" value="0.15, 0.2, 0.3"/></emitter>
    <medium type="heterogeneous" id="cloud">
        <volume type="gridvolume" name="sigma_t">
            <string name="filename" value="volumes/cloud.vol"/>
            <transform name="to_world">
                <translate value="-0.5, -0.5, -0.5"/>
                <scale value="2, 1.5, 2"/>
            </transform>
        </volume>
        <float name="albedo" value="0.9"/>
        <float name="scale" value="$scale"/>
        <phase type="hg"><float name="g" value="0.6"/></phase>
    </medium>
    <shape type="cube">
        <transform name="to_world"><scale value="1, 0.75, 1"/></transform>
        <bsdf type="null"/>
        <ref name="interior" id="cloud"/>
    </shape>
    <shape type="rectangle">
        <transform name="to_world">
            <rotate x="1" angle="-90"/>
            <scale value="6"/>
            <translate y="-0.8"/>
        </transform>
        <bsdf type="diffuse"><rgb name="reflectance" value="0.4, 0.4, 0.35"/></bsdf>
    </shape>
</scene>
