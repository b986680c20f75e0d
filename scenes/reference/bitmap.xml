<?xml version="1.0" encoding="utf-8"?>
<!-- Issue 14, section 5: the bitmap texture's filter_type (rows 1-2: bilinear, nearest), wrap_mode
     (columns: repeat, mirror, clamp), to_uv (uv' = 1.6 uv - 0.3, so every wrap mode shows), raw,
     format, and BMP/TGA/HDR files (row 3: ramp.bmp raw, ramp.tga as float16, ramp.hdr as uint8,
     which clamps its values above 1). Diffuse panels under a constant emitter. The textures are
     made by textures/make_textures.py (Mitsuba 3). Written for Mitsuba 3 (its reference:
     tests/reference/bitmap.json). -->
<scene version="3.0.0">
    <default name="spp" value="64"/>
    <default name="res" value="32"/>
    <integrator type="path"><integer name="max_depth" value="2"/></integrator>
    <sensor type="perspective">
        <float name="fov" value="40"/>
        <transform name="to_world"><lookat origin="0, 0, 9" target="0, 0, 0" up="0, 1, 0"/></transform>
        <sampler type="independent"><integer name="sample_count" value="$spp"/></sampler>
        <film type="hdrfilm">
            <integer name="width" value="$res"/>
            <integer name="height" value="$res"/>
            <rfilter type="box"/>
        </film>
    </sensor>
    <emitter type="constant"><rgb name="radiance" value="1"/></emitter>
    <shape type="rectangle">
        <transform name="to_world"><translate x="-2.2" y="2.2"/></transform>
        <bsdf type="diffuse">
            <texture type="bitmap" name="reflectance">
                <string name="filename" value="textures/ramp.png"/>
                <string name="filter_type" value="bilinear"/>
                <string name="wrap_mode" value="repeat"/>
                <transform name="to_uv"><scale value="1.6"/><translate x="-0.3" y="-0.3"/></transform>
            </texture>
        </bsdf>
    </shape>
    <shape type="rectangle">
        <transform name="to_world"><translate x="0" y="2.2"/></transform>
        <bsdf type="diffuse">
            <texture type="bitmap" name="reflectance">
                <string name="filename" value="textures/ramp.png"/>
                <string name="filter_type" value="bilinear"/>
                <string name="wrap_mode" value="mirror"/>
                <transform name="to_uv"><scale value="1.6"/><translate x="-0.3" y="-0.3"/></transform>
            </texture>
        </bsdf>
    </shape>
    <shape type="rectangle">
        <transform name="to_world"><translate x="2.2" y="2.2"/></transform>
        <bsdf type="diffuse">
            <texture type="bitmap" name="reflectance">
                <string name="filename" value="textures/ramp.png"/>
                <string name="filter_type" value="bilinear"/>
                <string name="wrap_mode" value="clamp"/>
                <transform name="to_uv"><scale value="1.6"/><translate x="-0.3" y="-0.3"/></transform>
            </texture>
        </bsdf>
    </shape>
    <shape type="rectangle">
        <transform name="to_world"><translate x="-2.2" y="0"/></transform>
        <bsdf type="diffuse">
            <texture type="bitmap" name="reflectance">
                <string name="filename" value="textures/ramp.png"/>
                <string name="filter_type" value="nearest"/>
                <string name="wrap_mode" value="repeat"/>
                <transform name="to_uv"><scale value="1.6"/><translate x="-0.3" y="-0.3"/></transform>
            </texture>
        </bsdf>
    </shape>
    <shape type="rectangle">
        <transform name="to_world"><translate x="0" y="0"/></transform>
        <bsdf type="diffuse">
            <texture type="bitmap" name="reflectance">
                <string name="filename" value="textures/ramp.png"/>
                <string name="filter_type" value="nearest"/>
                <string name="wrap_mode" value="mirror"/>
                <transform name="to_uv"><scale value="1.6"/><translate x="-0.3" y="-0.3"/></transform>
            </texture>
        </bsdf>
    </shape>
    <shape type="rectangle">
        <transform name="to_world"><translate x="2.2" y="0"/></transform>
        <bsdf type="diffuse">
            <texture type="bitmap" name="reflectance">
                <string name="filename" value="textures/ramp.png"/>
                <string name="filter_type" value="nearest"/>
                <string name="wrap_mode" value="clamp"/>
                <transform name="to_uv"><scale value="1.6"/><translate x="-0.3" y="-0.3"/></transform>
            </texture>
        </bsdf>
    </shape>
    <shape type="rectangle">
        <transform name="to_world"><translate x="-2.2" y="-2.2"/></transform>
        <bsdf type="diffuse">
            <texture type="bitmap" name="reflectance">
                <string name="filename" value="textures/ramp.bmp"/>
                <string name="filter_type" value="nearest"/>
                <string name="wrap_mode" value="clamp"/>
                <transform name="to_uv"><scale value="1.6"/><translate x="-0.3" y="-0.3"/></transform>
                <boolean name="raw" value="true"/>
            </texture>
        </bsdf>
    </shape>
    <shape type="rectangle">
        <transform name="to_world"><translate x="0" y="-2.2"/></transform>
        <bsdf type="diffuse">
            <texture type="bitmap" name="reflectance">
                <string name="filename" value="textures/ramp.tga"/>
                <string name="filter_type" value="bilinear"/>
                <string name="wrap_mode" value="mirror"/>
                <transform name="to_uv"><scale value="1.6"/><translate x="-0.3" y="-0.3"/></transform>
                <string name="format" value="float16"/>
            </texture>
        </bsdf>
    </shape>
    <shape type="rectangle">
        <transform name="to_world"><translate x="2.2" y="-2.2"/></transform>
        <bsdf type="diffuse">
            <texture type="bitmap" name="reflectance">
                <string name="filename" value="textures/ramp.hdr"/>
                <string name="filter_type" value="nearest"/>
                <string name="wrap_mode" value="repeat"/>
                <transform name="to_uv"><scale value="1.6"/><translate x="-0.3" y="-0.3"/></transform>
                <string name="format" value="uint8"/>
            </texture>
        </bsdf>
    </shape>
</scene>
