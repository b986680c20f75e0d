<?xml version="1.0" encoding="utf-8"?>
<!-- Issue 14 section 6: glass_directional.xml rendered by Mitsuba 3's light tracer, which,
     unlike its path tracer, renders the caustic the glass sphere focuses from the directional
     emitter (L S S D E paths: neither BSDF sampling nor a shadow ray finds a delta light through
     a delta surface). The bidirectional family is judged against this reference
     (tests/reference/bidir/glass_directional_ptracer.json); nothing emits where the camera
     looks, so the light tracer's image is complete. -->
<scene version="3.0.0">
    <default name="spp" value="64"/>
    <default name="res" value="32"/>
    <integrator type="ptracer"><integer name="max_depth" value="10"/></integrator>
    <sensor type="perspective">
        <float name="fov" value="40"/>
        <transform name="to_world"><lookat origin="0, 1.1, 4" target="0, 0.5, 0" up="0, 1, 0"/></transform>
        <sampler type="independent"><integer name="sample_count" value="$spp"/></sampler>
        <film type="hdrfilm">
            <integer name="width" value="$res"/>
            <integer name="height" value="$res"/>
            <rfilter type="box"/>
        </film>
    </sensor>
    <shape type="rectangle">
        <transform name="to_world"><scale value="3"/><rotate x="1" angle="-90"/></transform>
        <bsdf type="diffuse"><rgb name="reflectance" value="0.7, 0.65, 0.55"/></bsdf>
    </shape>
    <shape type="rectangle">
        <transform name="to_world"><scale value="3"/><translate y="2" z="-1.5"/></transform>
        <bsdf type="diffuse"><rgb name="reflectance" value="0.4, 0.5, 0.6"/></bsdf>
    </shape>
    <shape type="sphere">
        <point name="center" x="0" y="0.6" z="0.6"/>
        <float name="radius" value="0.6"/>
        <bsdf type="dielectric"/>
    </shape>
    <emitter type="directional">
        <vector name="direction" x="-0.3" y="-1" z="-0.5"/>
        <rgb name="irradiance" value="2.5"/>
    </emitter>
</scene>
