<?xml version="1.0" encoding="utf-8"?>
<!-- The world of plugins.xml and plugins_ortho.xml (issue 14, section 5): a floor with a
     checkerboard, a diffuse cylinder, a rough gold cylinder lying on the floor, a ceiling
     panel whose area emitter is declared at the top level with an id and referenced, and an
     emitting cylinder (a neon tube). -->
<scene version="3.0.0">
    <emitter type="area" id="lamp"><rgb name="radiance" value="3, 2.8, 2.5"/></emitter>
    <texture type="checkerboard" id="checks">
        <rgb name="color0" value="0.75, 0.72, 0.65"/>
        <rgb name="color1" value="0.15, 0.2, 0.3"/>
        <transform name="to_uv"><scale x="6" y="4"/><translate x="0.1"/></transform>
    </texture>
    <shape type="rectangle">
        <transform name="to_world"><scale value="3"/><rotate x="1" angle="-90"/></transform>
        <bsdf type="diffuse"><ref name="reflectance" id="checks"/></bsdf>
    </shape>
    <shape type="rectangle">
        <transform name="to_world"><scale value="3"/><translate y="2" z="-1.5"/></transform>
        <bsdf type="diffuse"><rgb name="reflectance" value="0.5, 0.5, 0.55"/></bsdf>
    </shape>
    <shape type="cylinder">
        <point name="p0" x="-0.6" y="0" z="0"/>
        <point name="p1" x="-0.6" y="1.2" z="0"/>
        <float name="radius" value="0.35"/>
        <bsdf type="diffuse"><rgb name="reflectance" value="0.7, 0.3, 0.2"/></bsdf>
    </shape>
    <shape type="cylinder">
        <transform name="to_world"><rotate y="1" angle="30"/><translate x="0.7" y="0.3" z="0.2"/></transform>
        <point name="p0" x="-0.4" y="0" z="0"/>
        <point name="p1" x="0.4" y="0" z="0"/>
        <float name="radius" value="0.3"/>
        <bsdf type="roughconductor"><string name="material" value="Au"/><float name="alpha" value="0.2"/></bsdf>
    </shape>
    <shape type="rectangle">
        <transform name="to_world"><scale value="0.8"/><rotate x="1" angle="90"/><translate y="2.6" z="-0.3"/></transform>
        <ref id="lamp"/>
    </shape>
    <shape type="cylinder">
        <point name="p0" x="-1.2" y="1.6" z="-1.2"/>
        <point name="p1" x="1.2" y="1.6" z="-1.2"/>
        <float name="radius" value="0.04"/>
        <emitter type="area"><rgb name="radiance" value="6, 5.5, 5"/></emitter>
    </shape>
</scene>
