<?xml version="1.0" encoding="utf-8"?>
<!-- Issue 16: a smooth-shaded low-poly dielectric sphere (10 x 5 quads, exact radial vertex
     normals: shading normals up to ~18 degrees off the faces) filled with a scattering medium,
     on a diffuse floor under a constant sky. Mitsuba 3 keeps every BSDF sample and every
     emitter sample whatever side of the *geometric* surface it lies on (BSDFs work in the
     shading frame; the medium follows the geometric side); caustic used to discard those
     (Veach's consistency check) and came out darker along the facets' rims, as in mitsuba-data's
     homo_dielectric_envmap (bench/RESULTS.md). Written for Mitsuba 3 volpath
     (tests/reference/media_lowpoly_glass.json). -->
<scene version="3.0.0">
    <default name="spp" value="64"/>
    <default name="res" value="32"/>
    <integrator type="volpath"><integer name="max_depth" value="16"/></integrator>
    <sensor type="perspective">
        <float name="fov" value="35"/>
        <transform name="to_world"><lookat origin="0, 1.3, 3.2" target="0, 0.55, 0" up="0, 1, 0"/></transform>
        <sampler type="independent"><integer name="sample_count" value="$spp"/></sampler>
        <film type="hdrfilm"><integer name="width" value="$res"/><integer name="height" value="$res"/><rfilter type="box"/></film>
    </sensor>
    <shape type="rectangle">
        <transform name="to_world"><scale value="3"/><rotate x="1" angle="-90"/></transform>
        <bsdf type="diffuse"><rgb name="reflectance" value="0.6, 0.55, 0.45"/></bsdf>
    </shape>
    <shape type="obj">
        <string name="filename" value="meshes/lowpoly_sphere.obj"/>
        <bsdf type="dielectric"><float name="int_ior" value="1.33"/></bsdf>
        <medium type="homogeneous" name="interior">
            <rgb name="sigma_t" value="0.5, 0.75, 1"/>
            <float name="scale" value="2"/>
            <float name="albedo" value="0.9"/>
        </medium>
    </shape>
    <emitter type="constant"><rgb name="radiance" value="1"/></emitter>
</scene>
