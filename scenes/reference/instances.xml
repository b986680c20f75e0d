<?xml version="1.0" encoding="utf-8"?>
<!-- Issue 14, section 5: shapegroup + instance as a two-level BVH. One group (a heightfield
     mesh, a sphere and a cube) instanced four times: translated, rotated and scaled
     uniformly, scaled non-uniformly (the sphere becomes an ellipsoid, which a world-space
     caustic sphere cannot be) and mirrored (negative determinant: normals and the winding side
     follow Mitsuba 3's instances). Written for Mitsuba 3 (its reference:
     tests/reference/instances.json). -->
<scene version="3.0.0">
    <default name="spp" value="64"/>
    <default name="res" value="32"/>
    <integrator type="path"><integer name="max_depth" value="6"/></integrator>
    <sensor type="perspective">
        <float name="fov" value="50"/>
        <transform name="to_world"><lookat origin="0, 3.2, 4.2" target="0, 0.3, 0" up="0, 1, 0"/></transform>
        <sampler type="independent"><integer name="sample_count" value="$spp"/></sampler>
        <film type="hdrfilm">
            <integer name="width" value="$res"/>
            <integer name="height" value="$res"/>
            <rfilter type="box"/>
        </film>
    </sensor>
    <shape type="rectangle">
        <transform name="to_world"><scale value="4"/><rotate x="1" angle="-90"/></transform>
        <bsdf type="diffuse"><rgb name="reflectance" value="0.6, 0.6, 0.55"/></bsdf>
    </shape>
    <shape type="rectangle">
        <transform name="to_world"><scale value="1.2"/><rotate x="1" angle="90"/><translate y="3" z="0.5"/></transform>
        <emitter type="area"><rgb name="radiance" value="4, 3.8, 3.5"/></emitter>
    </shape>
    <shape type="shapegroup" id="group">
        <shape type="obj">
            <string name="filename" value="water.obj"/>
            <transform name="to_world"><scale value="0.35"/><rotate x="1" angle="-60"/><translate y="0.5" z="-0.2"/></transform>
            <bsdf type="diffuse"><rgb name="reflectance" value="0.2, 0.5, 0.7"/></bsdf>
        </shape>
        <shape type="sphere">
            <point name="center" x="0.3" y="0.3" z="0.2"/>
            <float name="radius" value="0.3"/>
            <bsdf type="roughconductor"><string name="material" value="Cu"/><float name="alpha" value="0.25"/></bsdf>
        </shape>
        <shape type="cube">
            <transform name="to_world"><scale value="0.2"/><rotate y="1" angle="25"/><translate x="-0.35" y="0.2" z="0.25"/></transform>
            <bsdf type="diffuse"><rgb name="reflectance" value="0.8, 0.3, 0.2"/></bsdf>
        </shape>
    </shape>
    <shape type="instance"><ref id="group"/>
        <transform name="to_world"><translate x="-1.4" z="-0.6"/></transform></shape>
    <shape type="instance"><ref id="group"/>
        <transform name="to_world"><rotate y="1" angle="70"/><scale value="1.3"/><translate x="0.9" z="-0.9"/></transform></shape>
    <shape type="instance"><ref id="group"/>
        <transform name="to_world"><scale x="1.6" y="0.6" z="1"/><translate x="-0.6" z="1.0"/></transform></shape>
    <shape type="instance"><ref id="group"/>
        <transform name="to_world"><scale x="-1" y="1" z="1"/><translate x="1.3" z="0.9"/></transform></shape>
</scene>
