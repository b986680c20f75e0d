<?xml version="1.0" encoding="utf-8"?>
<!-- A small spherical light focused by a glass ball: a Cornell box lit only by a sphere light
     (radius 0.03) hanging 1.2 above a glass ball (radius 0.25, IOR 1.5), which floats 0.28 above
     the floor and focuses the light into a small bright spot on the floor beneath it (a ball
     lens: focal length 1.5 r from its centre for parallel light, about 0.5 for this source).
     Nearly all of the floor's light near the spot is a caustic (L S S D), and every diffuse
     surface seen through the ball is reached through glass. Issue 14, section 3.
     Coordinates as in cornell_caustic.xml: y up, box [-1,1]^3, open towards the camera at +z. -->
<scene version="3.0.0">
    <default name="spp" value="64"/>
    <default name="res" value="256"/>
    <default name="max_depth" value="16"/>
    <!-- The ball's height: at -0.47 the floor is at its focus; lower (e.g. -0.7) the floor cuts
         the converging cone before the focus, a disc of light with a sharp rim. -->
    <default name="ball_y" value="-0.47"/>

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
    <bsdf type="dielectric" id="glass">
        <float name="int_ior" value="1.5"/>
        <float name="ext_ior" value="1.0"/>
    </bsdf>

    <shape type="rectangle" id="floor">
        <transform name="to_world">
            <rotate x="1" angle="-90"/>
            <translate y="-1"/>
        </transform>
        <ref id="white"/>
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

    <shape type="sphere" id="glass_ball">
        <point name="center" x="0" y="$ball_y" z="0"/>
        <float name="radius" value="0.25"/>
        <ref id="glass"/>
    </shape>

    <shape type="sphere" id="light">
        <point name="center" x="0" y="0.75" z="0"/>
        <float name="radius" value="0.03"/>
        <bsdf type="diffuse">
            <rgb name="reflectance" value="0"/>
        </bsdf>
        <emitter type="area">
            <rgb name="radiance" value="480, 416, 320"/>
        </emitter>
    </shape>
</scene>
