<?xml version="1.0" encoding="utf-8"?>
<!-- A Cornell box with glossy materials: a rough gold sphere (GGX, alpha 0.2), a rough glass
     sphere (GGX, alpha 0.1) and a rough-plastic floor, lit by an area light on the ceiling.
     Coordinates as in cornell_caustic.xml: y up, box [-1,1]^3, open towards the camera at +z. -->
<scene version="3.0.0">
    <default name="spp" value="64"/>
    <default name="res" value="256"/>
    <default name="max_depth" value="16"/>

    <integrator type="path">
        <integer name="max_depth" value="$max_depth"/>
    </integrator>

    <sensor type="perspective">
        <float name="fov" value="39.3"/>
        <transform name="to_world">
            <lookat origin="0, 0, 3.9" target="0, 0, 0" up="0, 1, 0"/>
        </transform>
        <sampler type="independent">
            <integer name="sample_count" value="$spp"/>
        </sampler>
        <film type="hdrfilm">
            <integer name="width" value="$res"/>
            <integer name="height" value="$res"/>
            <rfilter type="gaussian"/>
        </film>
    </sensor>

    <bsdf type="diffuse" id="white">
        <rgb name="reflectance" value="0.725, 0.71, 0.68"/>
    </bsdf>
    <bsdf type="diffuse" id="red">
        <rgb name="reflectance" value="0.63, 0.065, 0.05"/>
    </bsdf>
    <bsdf type="diffuse" id="green">
        <rgb name="reflectance" value="0.14, 0.45, 0.091"/>
    </bsdf>
    <bsdf type="roughplastic" id="glossy_floor">
        <string name="distribution" value="ggx"/>
        <float name="alpha" value="0.1"/>
        <rgb name="diffuse_reflectance" value="0.6, 0.58, 0.55"/>
    </bsdf>
    <!-- Gold: RGB complex index of refraction. -->
    <bsdf type="roughconductor" id="rough_gold">
        <string name="distribution" value="ggx"/>
        <float name="alpha" value="0.2"/>
        <rgb name="eta" value="0.143, 0.374, 1.442"/>
        <rgb name="k" value="3.983, 2.385, 1.603"/>
    </bsdf>
    <bsdf type="roughdielectric" id="rough_glass">
        <string name="distribution" value="ggx"/>
        <float name="alpha" value="0.1"/>
        <float name="int_ior" value="1.5"/>
        <float name="ext_ior" value="1.0"/>
    </bsdf>

    <shape type="rectangle" id="floor">
        <transform name="to_world">
            <rotate x="1" angle="-90"/>
            <translate y="-1"/>
        </transform>
        <ref id="glossy_floor"/>
    </shape>
    <shape type="rectangle" id="ceiling">
        <transform name="to_world">
            <rotate x="1" angle="90"/>
            <translate y="1"/>
        </transform>
        <ref id="white"/>
    </shape>
    <shape type="rectangle" id="back">
        <transform name="to_world">
            <translate z="-1"/>
        </transform>
        <ref id="white"/>
    </shape>
    <shape type="rectangle" id="left">
        <transform name="to_world">
            <rotate y="1" angle="90"/>
            <translate x="-1"/>
        </transform>
        <ref id="red"/>
    </shape>
    <shape type="rectangle" id="right">
        <transform name="to_world">
            <rotate y="1" angle="-90"/>
            <translate x="1"/>
        </transform>
        <ref id="green"/>
    </shape>

    <shape type="sphere" id="gold_sphere">
        <point name="center" x="-0.42" y="-0.62" z="-0.3"/>
        <float name="radius" value="0.38"/>
        <ref id="rough_gold"/>
    </shape>
    <shape type="sphere" id="glass_sphere">
        <point name="center" x="0.45" y="-0.68" z="0.3"/>
        <float name="radius" value="0.32"/>
        <ref id="rough_glass"/>
    </shape>

    <shape type="rectangle" id="light">
        <transform name="to_world">
            <scale value="0.25"/>
            <rotate x="1" angle="90"/>
            <translate y="0.99"/>
        </transform>
        <bsdf type="diffuse">
            <rgb name="reflectance" value="0"/>
        </bsdf>
        <emitter type="area">
            <rgb name="radiance" value="20, 17, 13"/>
        </emitter>
    </shape>
</scene>
