<?xml version="1.0" encoding="utf-8"?>
<!-- Issue 14, section 5: the film's crop window (crop_offset_x/y, crop_width/height). The image
     is the 24x16 window at (10, 14) of a 48x40 film: Mitsuba 3 renders only that part of the
     whole film's view. Written for Mitsuba 3 (its reference: tests/reference/crop_window.json);
     crates/caustic/tests/film_crop.rs checks that caustic's window equals the same pixels of
     its whole-film render. -->
<scene version="3.0.0">
    <default name="spp" value="64"/>
    <default name="ox" value="10"/>
    <default name="oy" value="14"/>
    <default name="cw" value="24"/>
    <default name="ch" value="16"/>
    <integrator type="path"><integer name="max_depth" value="3"/></integrator>
    <sensor type="perspective">
        <float name="fov" value="40"/>
        <transform name="to_world"><lookat origin="0.5, 1.5, 4" target="0, 0, 0" up="0, 1, 0"/></transform>
        <sampler type="independent"><integer name="sample_count" value="$spp"/></sampler>
        <film type="hdrfilm">
            <integer name="width" value="48"/>
            <integer name="height" value="40"/>
            <integer name="crop_offset_x" value="$ox"/>
            <integer name="crop_offset_y" value="$oy"/>
            <integer name="crop_width" value="$cw"/>
            <integer name="crop_height" value="$ch"/>
            <rfilter type="box"/>
        </film>
    </sensor>
    <emitter type="constant"><rgb name="radiance" value="0.5"/></emitter>
    <shape type="rectangle">
        <transform name="to_world"><scale value="3"/><rotate x="1" angle="-90"/><translate y="-0.5"/></transform>
        <bsdf type="diffuse">
            <texture type="bitmap" name="reflectance">
                <string name="filename" value="textures/ramp.png"/>
                <transform name="to_uv"><scale value="2"/></transform>
            </texture>
        </bsdf>
    </shape>
    <shape type="sphere">
        <float name="radius" value="0.5"/>
        <bsdf type="diffuse"><rgb name="reflectance" value="0.2, 0.5, 0.8"/></bsdf>
    </shape>
    <shape type="rectangle">
        <transform name="to_world"><scale value="0.6"/><rotate x="1" angle="90"/><translate x="-1.5" y="2" z="1"/></transform>
        <emitter type="area"><rgb name="radiance" value="6"/></emitter>
    </shape>
</scene>
