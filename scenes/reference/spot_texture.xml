<?xml version="1.0" encoding="utf-8"?>
<!-- Issue 14 section 5: Mitsuba 3's spot emitter with a texture. The 8 x 6 slide
     (textures/slide.png) spans the cone (cutoff 35 degrees, beam 25) of a spot aimed obliquely
     at a floor and a back wall, the spot rolled by its up vector; one diffuse bounce lights the
     rest. Written for Mitsuba 3 (its reference: tests/reference/spot_texture.json). -->
<scene version="3.0.0">
    <default name="spp" value="64"/>
    <default name="res" value="32"/>
    <integrator type="path"><integer name="max_depth" value="3"/></integrator>
    <sensor type="perspective">
        <float name="fov" value="50"/>
        <transform name="to_world"><lookat origin="0, 1.6, 3.4" target="0, 0.5, 0" up="0, 1, 0"/></transform>
        <sampler type="independent"><integer name="sample_count" value="$spp"/></sampler>
        <film type="hdrfilm">
            <integer name="width" value="$res"/>
            <integer name="height" value="$res"/>
            <rfilter type="box"/>
        </film>
    </sensor>
    <shape type="rectangle">
        <transform name="to_world"><scale value="3"/><rotate x="1" angle="-90"/></transform>
        <bsdf type="diffuse"><rgb name="reflectance" value="0.7, 0.7, 0.7"/></bsdf>
    </shape>
    <shape type="rectangle">
        <transform name="to_world"><scale value="3"/><translate y="2" z="-1.2"/></transform>
        <bsdf type="diffuse"><rgb name="reflectance" value="0.5, 0.55, 0.6"/></bsdf>
    </shape>
    <emitter type="spot">
        <rgb name="intensity" value="60"/>
        <float name="cutoff_angle" value="35"/>
        <float name="beam_width" value="25"/>
        <transform name="to_world"><lookat origin="-0.8, 2.4, 2.0" target="0.2, 0.3, -1.0" up="0.3, 1, 0"/></transform>
        <texture type="bitmap" name="texture">
            <string name="filename" value="textures/slide.png"/>
        </texture>
    </emitter>
</scene>
