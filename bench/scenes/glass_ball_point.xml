<?xml version="1.0" encoding="utf-8"?>
<!-- A point light focused by a glass ball: the classic case for photon differentials (issue 18;
     bench/photon_differentials.py, bench/RESULTS.md "A point light focused by a glass ball").
     scenes/glass_ball_focus.xml with its sphere light (radius 0.03) shrunk to a point of the same
     power (intensity = pi L r^2) and the ball lowered to y = -0.7: the floor, 0.05 below the
     ball, cuts the converging cone before its focus, a small disc of refracted light whose edges
     are sharp because the light has no extent. Every path from that light through the ball is
     L S S D from a delta light through delta BSDFs: camera paths cannot reach it (the path
     tracer renders the floor under the ball dark; light tracing and BDPT reach the caustic seen
     directly, and only merging, photon mapping or VCM, the caustic seen through the ball).
     A benchmark scene, not a shipped one.
     Coordinates as in cornell_caustic.xml: y up, box [-1,1]^3, open towards the camera at +z. -->
<scene version="3.0.0">
    <default name="spp" value="64"/>
    <default name="res" value="256"/>
    <default name="max_depth" value="16"/>
    <!-- The ball's height (glass_ball_focus.xml: -0.47 puts the floor at the focus). -->
    <default name="ball_y" value="-0.7"/>
    <!-- The light's position along x (0: above the ball's centre). -->
    <default name="light_x" value="0"/>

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

    <emitter type="point">
        <point name="position" x="$light_x" y="0.75" z="0"/>
        <rgb name="intensity" value="1.357, 1.176, 0.905"/>
    </emitter>
</scene>
