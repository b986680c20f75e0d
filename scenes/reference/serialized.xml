<?xml version="1.0" encoding="utf-8"?>
<!-- Issue 14, section 5: Mitsuba's .serialized meshes (meshes/make_serialized.py writes them from
     the documented layout): shape_index 0 (a smooth sphere with vertex normals, format version
     4), the same sphere from a version 3 file with face_normals, and shape_index 1 (a quad with
     texture coordinates in double precision) as the floor, turned upside down and put right
     with flip_normals. Written for Mitsuba 3 (its reference: tests/reference/serialized.json). -->
<scene version="3.0.0">
    <default name="spp" value="64"/>
    <default name="res" value="32"/>
    <integrator type="path"><integer name="max_depth" value="3"/></integrator>
    <sensor type="perspective">
        <float name="fov" value="45"/>
        <transform name="to_world"><lookat origin="0, 2, 5" target="0, 0.2, 0" up="0, 1, 0"/></transform>
        <sampler type="independent"><integer name="sample_count" value="$spp"/></sampler>
        <film type="hdrfilm">
            <integer name="width" value="$res"/>
            <integer name="height" value="$res"/>
            <rfilter type="box"/>
        </film>
    </sensor>
    <emitter type="constant"><rgb name="radiance" value="0.3"/></emitter>
    <shape type="sphere">
        <point name="center" value="1, 3, 2"/>
        <float name="radius" value="0.3"/>
        <emitter type="area"><rgb name="radiance" value="30"/></emitter>
    </shape>
    <shape type="serialized">
        <string name="filename" value="meshes/shapes.serialized"/>
        <transform name="to_world"><scale value="0.7"/><translate x="-0.9" y="0.2"/></transform>
        <bsdf type="diffuse"><rgb name="reflectance" value="0.8, 0.3, 0.2"/></bsdf>
    </shape>
    <shape type="serialized">
        <string name="filename" value="meshes/shapes_v3.serialized"/>
        <boolean name="face_normals" value="true"/>
        <transform name="to_world"><scale value="0.7"/><translate x="0.9" y="0.2"/></transform>
        <bsdf type="diffuse"><rgb name="reflectance" value="0.3, 0.7, 0.4"/></bsdf>
    </shape>
    <shape type="serialized">
        <string name="filename" value="meshes/shapes.serialized"/>
        <integer name="shape_index" value="1"/>
        <boolean name="flip_normals" value="true"/>
        <transform name="to_world"><scale value="3"/><rotate x="1" angle="90"/><translate y="-0.5"/></transform>
        <bsdf type="diffuse">
            <texture type="bitmap" name="reflectance">
                <string name="filename" value="textures/ramp.png"/>
                <string name="filter_type" value="nearest"/>
            </texture>
        </bsdf>
    </shape>
</scene>
