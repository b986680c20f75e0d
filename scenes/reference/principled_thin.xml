<?xml version="1.0" encoding="utf-8"?>
<!-- Issue 14, section 5: Mitsuba 3's principledthin (two leaf-like sheets lit from behind:
     diffuse transmission with sheen and a textured roughness, and a glossy thin sheet),
     blendbsdf (a sphere blending a principled base and a rough conductor by a checkerboard
     weight) and null (a large invisible sheet in front of the camera and a sphere around
     the blended one). Written for Mitsuba 3 (its reference: tests/reference/principled_thin.json);
     unlimited depth, so that Mitsuba's path tracer, which counts a null surface as a bounce and
     lets it block shadow rays, converges to the same image as caustic, for which a null
     surface is not there at all. -->
<scene version="3.0.0">
    <default name="spp" value="64"/>
    <default name="res" value="32"/>
    <integrator type="path"/>
    <sensor type="perspective">
        <float name="fov" value="40"/>
        <transform name="to_world"><lookat origin="0.3, 1.2, 4.2" target="0, 0.6, 0" up="0, 1, 0"/></transform>
        <sampler type="independent"><integer name="sample_count" value="$spp"/></sampler>
        <film type="hdrfilm">
            <integer name="width" value="$res"/>
            <integer name="height" value="$res"/>
            <rfilter type="box"/>
        </film>
    </sensor>
    <emitter type="constant"><rgb name="radiance" value="0.2, 0.22, 0.25"/></emitter>
    <shape type="rectangle">
        <transform name="to_world"><scale value="0.8"/><translate y="1.2" z="-2"/></transform>
        <emitter type="area"><rgb name="radiance" value="10, 9.5, 8"/></emitter>
    </shape>
    <shape type="rectangle">
        <transform name="to_world"><scale value="3"/><rotate x="1" angle="-90"/></transform>
        <bsdf type="diffuse"><rgb name="reflectance" value="0.5, 0.5, 0.45"/></bsdf>
    </shape>
    <shape type="rectangle">
        <transform name="to_world"><scale x="0.5" y="0.7"/><rotate y="1" angle="25"/><translate x="-0.8" y="0.8" z="-0.5"/></transform>
        <bsdf type="principledthin">
            <rgb name="base_color" value="0.35, 0.7, 0.2"/>
            <float name="diff_trans" value="1.2"/>
            <float name="spec_trans" value="0.3"/>
            <float name="eta" value="1.4"/>
            <texture type="checkerboard" name="roughness">
                <float name="color0" value="0.6"/><float name="color1" value="0.3"/>
                <transform name="to_uv"><scale x="3" y="3"/></transform>
            </texture>
            <float name="sheen" value="0.4"/>
            <float name="sheen_tint" value="0.6"/>
            <float name="spec_tint" value="0.5"/>
            <float name="flatness" value="0.4"/>
        </bsdf>
    </shape>
    <shape type="rectangle">
        <transform name="to_world"><scale x="0.45" y="0.6"/><rotate y="1" angle="-30"/><translate x="0.95" y="0.7" z="-0.4"/></transform>
        <bsdf type="principledthin">
            <rgb name="base_color" value="0.9, 0.8, 0.6"/>
            <float name="spec_trans" value="0.9"/>
            <float name="roughness" value="0.35"/>
            <float name="eta" value="1.5"/>
            <float name="anisotropic" value="0.4"/>
        </bsdf>
    </shape>
    <shape type="sphere">
        <point name="center" x="0.1" y="0.45" z="0.3"/><float name="radius" value="0.45"/>
        <bsdf type="blendbsdf">
            <texture type="checkerboard" name="weight">
                <float name="color0" value="0.85"/><float name="color1" value="0.15"/>
                <transform name="to_uv"><scale x="6" y="3"/></transform>
            </texture>
            <bsdf type="principled">
                <rgb name="base_color" value="0.7, 0.2, 0.15"/>
                <float name="roughness" value="0.5"/>
                <float name="clearcoat" value="1"/>
            </bsdf>
            <bsdf type="roughconductor">
                <string name="material" value="Au"/>
                <string name="distribution" value="ggx"/>
                <float name="alpha" value="0.15"/>
            </bsdf>
        </bsdf>
    </shape>
    <shape type="sphere">
        <point name="center" x="0.1" y="0.45" z="0.3"/><float name="radius" value="0.6"/>
        <bsdf type="null"/>
    </shape>
    <shape type="rectangle">
        <transform name="to_world"><scale value="1.5"/><translate x="-0.6" y="0.6" z="2.5"/></transform>
        <bsdf type="null"/>
    </shape>
</scene>
