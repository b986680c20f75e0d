<?xml version="1.0" encoding="utf-8"?>
<!-- Issue 14, section 5: the world of plugins.xml through an orthographic sensor (its
     to_world scales the sensor region to 3.2 x 3.2 world units), with near and far clip
     planes. Written for Mitsuba 3 (its reference: tests/reference/plugins_ortho.json). -->
<scene version="3.0.0">
    <default name="spp" value="64"/>
    <default name="res" value="32"/>
    <path value="parts"/>
    <integrator type="path"><integer name="max_depth" value="8"/></integrator>
    <sensor type="orthographic">
        <float name="near_clip" value="0.5"/>
        <float name="far_clip" value="20"/>
        <transform name="to_world">
            <scale x="1.6" y="1.6"/>
            <lookat origin="0.6, 2.4, 3.6" target="0, 0.6, 0" up="0, 1, 0"/>
        </transform>
        <sampler type="independent"><integer name="sample_count" value="$spp"/></sampler>
        <film type="hdrfilm">
            <integer name="width" value="$res"/>
            <integer name="height" value="$res"/>
            <rfilter type="box"/>
        </film>
    </sensor>
    <include filename="plugins_world.xml"/>
</scene>
