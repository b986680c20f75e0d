<?xml version="1.0" encoding="utf-8"?>
<!-- Five finite lights of four kinds around a rough-plastic sphere, a rough conductor and a
     glass sphere on a floor before a wall, with a dim constant sky: next-event estimation
     chooses among the finite lights by their importance at each receiver (distance, the
     emitter's orientation, the spot's cone, the receiver's cosine), Mitsuba 3 uniformly. The
     reference test shows that this selection and the emission MIS that must use the same
     probabilities stay unbiased. Written for Mitsuba 3. -->
<scene version="3.0.0">
    <default name="res" value="64"/>
    <default name="spp" value="64"/>
    <integrator type="path"><integer name="max_depth" value="4"/></integrator>
    <sensor type="perspective">
        <float name="fov" value="45"/>
        <transform name="to_world"><lookat origin="0, 1.6, 5" target="0, 0.6, 0" up="0, 1, 0"/></transform>
        <sampler type="independent"><integer name="sample_count" value="$spp"/></sampler>
        <film type="hdrfilm">
            <integer name="width" value="$res"/>
            <integer name="height" value="$res"/>
            <rfilter type="box"/>
        </film>
    </sensor>
    <emitter type="constant"><rgb name="radiance" value="0.05, 0.06, 0.08"/></emitter>
    <!-- floor and back wall -->
    <shape type="rectangle">
        <transform name="to_world"><scale value="4"/><rotate x="1" angle="-90"/></transform>
        <bsdf type="diffuse"><rgb name="reflectance" value="0.6, 0.6, 0.55"/></bsdf>
    </shape>
    <shape type="rectangle">
        <transform name="to_world"><scale value="4"/><translate z="-2"/></transform>
        <bsdf type="diffuse"><rgb name="reflectance" value="0.45, 0.5, 0.6"/></bsdf>
    </shape>
    <!-- a ceiling panel facing down -->
    <shape type="rectangle">
        <transform name="to_world"><scale x="0.6" y="0.4"/><rotate x="1" angle="90"/><translate x="-0.8" y="2.6" z="-0.5"/></transform>
        <emitter type="area"><rgb name="radiance" value="9, 8, 7"/></emitter>
    </shape>
    <!-- a small sphere light low on the right -->
    <shape type="sphere">
        <point name="center" x="1.4" y="0.25" z="0.6"/>
        <float name="radius" value="0.08"/>
        <emitter type="area"><rgb name="radiance" value="40, 30, 12"/></emitter>
    </shape>
    <!-- a disk on the wall facing the scene -->
    <shape type="disk">
        <transform name="to_world"><scale value="0.25"/><translate x="1.2" y="1.5" z="-1.98"/></transform>
        <emitter type="area"><rgb name="radiance" value="4, 6, 10"/></emitter>
    </shape>
    <emitter type="point">
        <point name="position" x="-1.6" y="0.4" z="1.2"/>
        <rgb name="intensity" value="2, 1.6, 1.2"/>
    </emitter>
    <emitter type="spot">
        <transform name="to_world"><lookat origin="0.5, 3, 1.5" target="0.2, 0, -0.2" up="0, 1, 0"/></transform>
        <rgb name="intensity" value="30, 30, 30"/>
        <float name="cutoff_angle" value="12"/>
        <float name="beam_width" value="8"/>
    </emitter>
    <shape type="sphere">
        <point name="center" x="-0.6" y="0.5" z="0"/>
        <float name="radius" value="0.5"/>
        <bsdf type="roughplastic">
            <float name="alpha" value="0.15"/>
            <rgb name="diffuse_reflectance" value="0.1, 0.3, 0.6"/>
        </bsdf>
    </shape>
    <shape type="sphere">
        <point name="center" x="0.5" y="0.35" z="0.3"/>
        <float name="radius" value="0.35"/>
        <bsdf type="roughconductor">
            <string name="material" value="Au"/>
            <float name="alpha" value="0.2"/>
        </bsdf>
    </shape>
    <shape type="sphere">
        <point name="center" x="0.1" y="0.25" z="1.1"/>
        <float name="radius" value="0.25"/>
        <bsdf type="dielectric"/>
    </shape>
</scene>
