<?xml version="1.0" encoding="utf-8"?>
<!-- Issue 14, section 5: the mesh_attribute texture, after Mitsuba 3's own test scenes
     (tests/scenes/mesh_attributes): a sphere whose diffuse reflectance is a PLY attribute,
     $attr = vertex_color (interpolated), face_color or face_weight (one value per triangle),
     lit by a directional emitter. meshes/sphere_attribute.ply is written by Mitsuba 3
     (meshes/make_sphere_attribute.py). Written for Mitsuba 3 (its references:
     tests/reference/mesh_attribute_*.json). -->
<scene version="3.0.0">
    <default name="spp" value="64"/>
    <default name="res" value="32"/>
    <default name="attr" value="vertex_color"/>
    <default name="scale" value="1"/>
    <integrator type="path"><integer name="max_depth" value="2"/></integrator>
    <emitter type="directional">
        <vector name="direction" value="0.3, -0.2, 1"/>
        <rgb name="irradiance" value="2"/>
    </emitter>
    <sensor type="perspective">
        <transform name="to_world"><lookat origin="0, 0, -5" target="0, 0, 0" up="0, 1, 0"/></transform>
        <sampler type="independent"><integer name="sample_count" value="$spp"/></sampler>
        <film type="hdrfilm">
            <integer name="width" value="$res"/>
            <integer name="height" value="$res"/>
            <rfilter type="box"/>
        </film>
    </sensor>
    <texture type="mesh_attribute" id="tex">
        <string name="name" value="$attr"/>
        <float name="scale" value="$scale"/>
    </texture>
    <bsdf type="diffuse" id="diffuse_bsdf">
        <ref name="reflectance" id="tex"/>
    </bsdf>
    <shape type="ply">
        <string name="filename" value="meshes/sphere_attribute.ply"/>
        <!-- The mesh is a sphere of radius 127 (Mitsuba's common/meshes/sphere.ply). -->
        <transform name="to_world"><scale value="0.011"/><translate value="0, 0, 1"/></transform>
        <ref id="diffuse_bsdf"/>
    </shape>
</scene>
