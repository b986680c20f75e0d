<?xml version="1.0" encoding="utf-8"?>
<!-- Issue 14, section 5: Mitsuba 3 plugins and scene structure caustic reads — <path> search
     paths (the world is found through parts/), a sampler declared at the top level and
     referenced from the sensor, an area emitter declared once and referenced by two shapes,
     cylinder shapes (diffuse, rough conductor, and an emitting one) and a checkerboard
     texture with to_uv. Written for Mitsuba 3 (its reference: tests/reference/plugins.json);
     plugins_ortho.xml views the same world through an orthographic sensor. -->
<scene version="3.0.0">
    <default name="spp" value="64"/>
    <default name="res" value="32"/>
    <path value="parts"/>
    <integrator type="path"><integer name="max_depth" value="8"/></integrator>
    <sampler type="independent" id="sampler"><integer name="sample_count" value="$spp"/></sampler>
    <sensor type="perspective">
        <float name="fov" value="45"/>
        <transform name="to_world"><lookat origin="0.4, 1.6, 3.6" target="0, 0.5, 0" up="0, 1, 0"/></transform>
        <ref id="sampler"/>
        <film type="hdrfilm">
            <integer name="width" value="$res"/>
            <integer name="height" value="$res"/>
            <rfilter type="box"/>
        </film>
    </sensor>
    <include filename="plugins_world.xml"/>
</scene>
