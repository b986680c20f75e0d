<?xml version='1.0' encoding='utf-8'?>
<scene version="3.0.0">
    <default name="spp" value="64" />
    <default name="res" value="32" />

    <integrator type="path">
        <integer name="max_depth" value="8" />
    </integrator>

    <sensor type="perspective">
        <float name="fov" value="40" />
        <transform name="to_world">
            <lookat origin="0, 1.2, 5" target="0, 0.1, 0" up="0, 1, 0" />
        </transform>
        <sampler type="independent">
            <integer name="sample_count" value="1024" />
        </sampler>
        <film type="hdrfilm">
            <integer name="width" value="$res" />
            <integer name="height" value="$res" />
        <rfilter type="box" /></film>
    </sensor>

    <emitter type="envmap">
        <string name="filename" value="textures/sky.exr" />
        <float name="scale" value="1" />
    </emitter>

    <shape type="sphere">
        <point name="center" x="-1.3" y="0" z="0" />
        <float name="radius" value="0.6" />
        <bsdf type="diffuse">
            <rgb name="reflectance" value="0.7, 0.7, 0.7" />
        </bsdf>
    </shape>
    <shape type="sphere">
        <point name="center" x="0" y="0" z="0" />
        <float name="radius" value="0.6" />
        <bsdf type="plastic">
            <rgb name="diffuse_reflectance" value="0.1, 0.25, 0.6" />
        </bsdf>
    </shape>
    <shape type="sphere">
        <point name="center" x="1.3" y="0" z="0" />
        <float name="radius" value="0.6" />
        <bsdf type="conductor" />
    </shape>

    <shape type="rectangle">
        <transform name="to_world">
            <scale value="4" />
            <rotate x="1" angle="-90" />
            <translate y="-0.6" />
        </transform>
        <bsdf type="diffuse">
            <rgb name="reflectance" value="0.4" />
        </bsdf>
    </shape>
</scene>