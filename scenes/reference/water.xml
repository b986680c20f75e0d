<?xml version="1.0" encoding="utf-8"?>
<!-- Issue 14, section 2: a water surface (a heightfield OBJ with vertex normals pointing up)
     over a pool floor, as crates/caustic/tests/mis_wound.rs builds it. water_miswound.obj is
     the same mesh wound against its normals (face normals down), as exported meshes often are;
     Mitsuba 3 renders both the same. `mesh` and `material` are defaults, so the Mitsuba
     references (tests/reference/water_*.json) cover dielectric, roughdielectric, conductor and
     diffuse water. -->
<scene version="3.0.0">
    <default name="spp" value="64"/>
    <default name="res" value="32"/>
    <default name="mesh" value="water_miswound.obj"/>
    <default name="material" value="dielectric"/>
    <integrator type="path"><integer name="max_depth" value="8"/></integrator>
    <sensor type="perspective">
        <float name="fov" value="45"/>
        <transform name="to_world"><lookat origin="0, -2.4, 2.8" target="0, 0.1, 0.3" up="0, 0, 1"/></transform>
        <sampler type="independent"><integer name="sample_count" value="$spp"/></sampler>
        <film type="hdrfilm">
            <integer name="width" value="$res"/>
            <integer name="height" value="$res"/>
            <rfilter type="box"/>
        </film>
    </sensor>
    <shape type="obj">
        <string name="filename" value="$mesh"/>
        <bsdf type="$material"/>
    </shape>
    <shape type="rectangle">
        <transform name="to_world"><scale value="1.3"/></transform>
        <bsdf type="diffuse"><rgb name="reflectance" value="0.7, 0.6, 0.4"/></bsdf>
    </shape>
    <shape type="rectangle">
        <transform name="to_world"><scale value="1.3"/><rotate x="1" angle="90"/><translate y="1.3" z="1.3"/></transform>
        <bsdf type="diffuse"><rgb name="reflectance" value="0.5"/></bsdf>
    </shape>
    <shape type="rectangle">
        <transform name="to_world"><scale value="0.6"/><rotate x="1" angle="180"/><translate z="2.5"/></transform>
        <emitter type="area"><rgb name="radiance" value="6"/></emitter>
    </shape>
</scene>
