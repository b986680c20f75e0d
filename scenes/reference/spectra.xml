<?xml version="1.0" encoding="utf-8"?>
<!-- Issue 14 section 5: spectra, reduced to RGB as Mitsuba 3's RGB variants reduce them. An
     area light whose radiance is a sampled spectrum (no D65 weight), a point light with a
     uniform spectrum (which is not grey in sRGB), a floor with a sampled reflectance (D65
     weighted, clipped to [0, 1]) and a copper sphere whose eta and k are read from .spd files
     found through <path>. Written for Mitsuba 3 (its reference: tests/reference/spectra.json). -->
<scene version="3.0.0">
    <path value="spectra"/>
    <default name="spp" value="64"/>
    <default name="res" value="32"/>
    <integrator type="path"><integer name="max_depth" value="6"/></integrator>
    <sensor type="perspective">
        <float name="fov" value="45"/>
        <transform name="to_world"><lookat origin="0, 1.4, 3.6" target="0, 0.45, 0" up="0, 1, 0"/></transform>
        <sampler type="independent"><integer name="sample_count" value="$spp"/></sampler>
        <film type="hdrfilm">
            <integer name="width" value="$res"/>
            <integer name="height" value="$res"/>
            <rfilter type="box"/>
        </film>
    </sensor>
    <shape type="rectangle">
        <transform name="to_world"><scale value="3"/><rotate x="1" angle="-90"/></transform>
        <bsdf type="diffuse"><spectrum name="reflectance" value="400:0.1, 500:0.5, 600:0.7, 700:0.2"/></bsdf>
    </shape>
    <shape type="rectangle">
        <transform name="to_world"><scale value="3"/><translate y="2" z="-1.5"/></transform>
        <bsdf type="diffuse"><spectrum name="reflectance" value="400:0.78, 500:0.78, 600:0.78, 700:0.78"/></bsdf>
    </shape>
    <shape type="sphere">
        <point name="center" x="0" y="0.55" z="0"/>
        <float name="radius" value="0.55"/>
        <bsdf type="conductor">
            <spectrum name="eta" filename="Cu.eta.spd"/>
            <spectrum name="k" filename="Cu.k.spd"/>
        </bsdf>
    </shape>
    <shape type="rectangle">
        <transform name="to_world"><scale value="0.8"/><rotate x="1" angle="90"/><translate x="-0.6" y="2.6" z="0.2"/></transform>
        <emitter type="area"><spectrum name="radiance" value="400:0, 500:0.8, 600:1.56, 700:1.84"/></emitter>
    </shape>
    <emitter type="point">
        <point name="position" x="1.4" y="1.6" z="1.2"/>
        <spectrum name="intensity" value="2"/>
    </emitter>
</scene>
