<?xml version="1.0" encoding="utf-8"?>
<!-- A 1 M-triangle bumpy sphere (r = 1 + 0.05 sin 17θ cos 13φ) in plastic on a floor, lit by an
     area light. The mesh is generated, not committed: run `python3 bench/gen_bumpy_sphere.py`
     first (it writes scenes/mesh/bumpy_sphere.ply). -->
<scene version="3.0.0">
    <default name="spp" value="16"/>
    <default name="res" value="256"/>

    <integrator type="path">
        <integer name="max_depth" value="8"/>
    </integrator>

    <sensor type="perspective">
        <float name="fov" value="35"/>
        <transform name="to_world">
            <lookat origin="0, 1.5, 5" target="0, 0, 0" up="0, 1, 0"/>
        </transform>
        <sampler type="independent">
            <integer name="sample_count" value="$spp"/>
        </sampler>
        <film type="hdrfilm">
            <integer name="width" value="$res"/>
            <integer name="height" value="$res"/>
        </film>
    </sensor>

    <shape type="ply">
        <string name="filename" value="mesh/bumpy_sphere.ply"/>
        <transform name="to_world">
            <rotate x="1" angle="-90"/>
        </transform>
        <bsdf type="plastic">
            <rgb name="diffuse_reflectance" value="0.6, 0.2, 0.1"/>
        </bsdf>
    </shape>

    <shape type="rectangle">
        <transform name="to_world">
            <scale value="5"/>
            <rotate x="1" angle="-90"/>
            <translate y="-1.06"/>
        </transform>
        <bsdf type="diffuse">
            <rgb name="reflectance" value="0.5"/>
        </bsdf>
    </shape>

    <shape type="rectangle">
        <transform name="to_world">
            <rotate x="1" angle="90"/>
            <translate x="1" y="4" z="1"/>
        </transform>
        <emitter type="area">
            <rgb name="radiance" value="6"/>
        </emitter>
    </shape>
</scene>
