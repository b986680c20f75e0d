<?xml version="1.0" encoding="utf-8"?>
<!-- Fog with a volumetric caustic (issue 16): a glass sphere under a small area light focuses
     a cone of light through thin homogeneous fog onto a diffuse floor. The fog fills a
     null-bounded box; the camera is outside it. Renders in caustic and Mitsuba 3 with volpath:
       caustic render scenes/fog_caustic.xml -D res=256 -D spp=1024 -o fog_caustic.png
     A path tracer finds the caustic only when phase sampling through the sphere hits the light,
     so it stays noisy: the scene the volume photon maps of the next issue are for. -->
<scene version="3.0.0">
    <default name="spp" value="256"/>
    <default name="res" value="256"/>
    <integrator type="volpath"><integer name="max_depth" value="12"/></integrator>
    <sensor type="perspective">
        <float name="fov" value="38"/>
        <transform name="to_world"><lookat origin="0, 1.4, 5.2" target="0, 1.0, 0" up="0, 1, 0"/></transform>
        <sampler type="independent"><integer name="sample_count" value="$spp"/></sampler>
        <film type="hdrfilm"><integer name="width" value="$res"/><integer name="height" value="$res"/></film>
    </sensor>
    <medium type="homogeneous" id="fog">
        <float name="sigma_t" value="0.12"/>
        <float name="albedo" value="0.95"/>
        <phase type="hg"><float name="g" value="0.3"/></phase>
    </medium>
    <!-- Floor and back wall. -->
    <shape type="rectangle">
        <transform name="to_world"><scale value="3"/><rotate x="1" angle="-90"/></transform>
        <bsdf type="diffuse"><rgb name="reflectance" value="0.6, 0.58, 0.55"/></bsdf>
    </shape>
    <shape type="rectangle">
        <transform name="to_world"><scale value="3"/><translate y="3" z="-2"/></transform>
        <bsdf type="diffuse"><rgb name="reflectance" value="0.35, 0.4, 0.5"/></bsdf>
    </shape>
    <!-- The fog: a null box above the floor. -->
    <shape type="cube">
        <transform name="to_world"><scale x="2.5" y="1.45" z="1.9"/><translate y="1.5"/></transform>
        <bsdf type="null"/>
        <ref name="interior" id="fog"/>
    </shape>
    <!-- The glass sphere, inside the fog. -->
    <shape type="sphere">
        <point name="center" x="0" y="1.5" z="0"/>
        <float name="radius" value="0.5"/>
        <bsdf type="dielectric"><float name="int_ior" value="1.5"/></bsdf>
        <ref name="exterior" id="fog"/>
    </shape>
    <!-- A small area light above the fog. -->
    <shape type="sphere">
        <point name="center" x="0" y="3.3" z="0"/>
        <float name="radius" value="0.08"/>
        <emitter type="area"><rgb name="radiance" value="400"/></emitter>
    </shape>
</scene>
