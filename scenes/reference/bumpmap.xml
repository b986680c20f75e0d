<?xml version="1.0" encoding="utf-8"?>
<!-- Issue 14 section 5: Mitsuba 3's `bumpmap`. A bump-mapped diffuse sphere (rotated, so its
     dp/du and dp/dv turn with its to_world, with Mitsuba's radius factors), a bump-mapped rough
     conductor rectangle (a mesh: dp/du, dp/dv from its uv), a bump-mapped plastic disk with a
     transformed texture, and a floor bumped by a nearest-filtered bitmap (zero gradient: the plain
     diffuse BSDF), lit by an area light and a constant sky. Written for Mitsuba 3 (its reference:
     tests/reference/bumpmap.json). -->
<scene version="3.0.0">
    <default name="spp" value="64"/>
    <default name="res" value="32"/>
    <integrator type="path"><integer name="max_depth" value="4"/></integrator>
    <sensor type="perspective">
        <float name="fov" value="42"/>
        <transform name="to_world"><lookat origin="0, 1.4, 4.6" target="0, 0.45, 0" up="0, 1, 0"/></transform>
        <sampler type="independent"><integer name="sample_count" value="$spp"/></sampler>
        <film type="hdrfilm"><integer name="width" value="$res"/><integer name="height" value="$res"/><rfilter type="box"/></film>
    </sensor>
    <texture type="bitmap" id="bumps">
        <string name="filename" value="textures/bumps.png"/>
        <boolean name="raw" value="true"/>
    </texture>
    <shape type="rectangle">
        <transform name="to_world"><scale value="4"/><rotate x="1" angle="-90"/><translate y="-0.4"/></transform>
        <bsdf type="bumpmap">
            <texture type="bitmap">
                <string name="filename" value="textures/bumps.png"/>
                <boolean name="raw" value="true"/>
                <string name="filter_type" value="nearest"/>
            </texture>
            <float name="scale" value="3"/>
            <bsdf type="diffuse"><rgb name="reflectance" value="0.5, 0.45, 0.4"/></bsdf>
        </bsdf>
    </shape>
    <shape type="rectangle">
        <transform name="to_world"><scale value="1.5"/><rotate x="1" angle="90"/><translate y="3.5" z="1"/></transform>
        <emitter type="area"><rgb name="radiance" value="3"/></emitter>
    </shape>
    <emitter type="constant"><rgb name="radiance" value="0.15, 0.17, 0.2"/></emitter>
    <shape type="sphere">
        <transform name="to_world"><rotate x="1" angle="-70"/><rotate y="1" angle="30"/><translate x="-1.1" y="0.3"/></transform>
        <float name="radius" value="0.7"/>
        <bsdf type="bumpmap">
            <ref id="bumps"/>
            <float name="scale" value="0.04"/>
            <bsdf type="diffuse"><rgb name="reflectance" value="0.7, 0.6, 0.5"/></bsdf>
        </bsdf>
    </shape>
    <shape type="rectangle">
        <transform name="to_world"><scale x="0.6" y="0.8"/><rotate y="1" angle="-25"/><translate x="0.9" y="0.45" z="-0.2"/></transform>
        <bsdf type="bumpmap">
            <ref id="bumps"/>
            <float name="scale" value="0.02"/>
            <bsdf type="roughconductor"><string name="material" value="Au"/><float name="alpha" value="0.25"/></bsdf>
        </bsdf>
    </shape>
    <shape type="disk">
        <transform name="to_world"><scale value="0.45"/><rotate x="1" angle="-60"/><translate x="0.2" y="-0.1" z="1.1"/></transform>
        <bsdf type="bumpmap">
            <texture type="bitmap">
                <string name="filename" value="textures/bumps.png"/>
                <boolean name="raw" value="true"/>
                <transform name="to_uv"><scale x="2" y="2"/></transform>
            </texture>
            <float name="scale" value="0.01"/>
            <bsdf type="plastic"><rgb name="diffuse_reflectance" value="0.2, 0.4, 0.6"/></bsdf>
        </bsdf>
    </shape>
</scene>
