<?xml version="1.0" encoding="utf-8"?>
<!-- SmallVCM's Cornell box (area light: the light box under the ceiling),
     reproduced from the scene's published numbers (no SmallVCM code copied), as Mitsuba-style XML.

     Facts (z up, SmallVCM's units):
     * box x in [-1.27029, 1.28975], y in [-1.25549, 1.30455], z in [-1.28002, 1.28002]; the front
       face (y = -1.25549) is open. Walls are one-sided rectangles whose normals point into the box
       (the matrices map the rectangle's [-1,1]^2 to a face: columns = half edges, normal, centre).
     * camera at (-0.0439815, -4.12529, 0.222539) looking along (0.00688625, 0.998505, -0.0542161),
       up (3.73896e-4, 0.0542148, 0.998529), horizontal field of view 45 degrees, 512 x 512, one
       sample per pixel without a reconstruction filter in SmallVCM (box filter here), max path
       length 10 (max_depth 10).
     * diffuse white 0.803922 (floor, ceiling, back wall), green left wall
       (x = -1.27029) 0.156863 0.803922 0.172549, red right wall (x = 1.28975) 0.803922 0.152941 0.152941.
     * two spheres of radius 0.5 on the floor: a perfect mirror at (-0.53885, 0.02453, -0.78002) and
       glass (ior 1.6) at (0.55831, 0.02453, -0.78002).
     * light box 0.5 x 0.5 x 0.02 (x, y in [-0.25, 0.25], z in [1.26002, 1.28002]) with white diffuse
       sides and top; its bottom face (z = 1.26002, facing down) emits radiance 25.0333 (one-sided).
-->
<scene version="3.0.0">
    <default name="spp" value="16"/>
    <default name="res" value="512"/>
    <default name="max_depth" value="10"/>
    <!-- SmallVCM ends paths by Russian roulette on the albedo from the first bounce; rr_depth 1
         does the same here (caustic's integrator option keeps max_depth and rr_depth). -->
    <default name="rr_depth" value="1"/>

    <integrator type="path">
        <integer name="max_depth" value="$max_depth"/>
        <integer name="rr_depth" value="$rr_depth"/>
    </integrator>

    <sensor type="perspective">
        <float name="fov" value="45"/>
        <string name="fov_axis" value="x"/>
        <transform name="to_world">
            <lookat origin="-0.0439815, -4.12529, 0.222539"
                    target="-0.03709525, -3.126785, 0.1683229"
                    up="3.73896e-4, 0.0542148, 0.998529"/>
        </transform>
        <sampler type="independent">
            <integer name="sample_count" value="$spp"/>
        </sampler>
        <film type="hdrfilm">
            <integer name="width" value="$res"/>
            <integer name="height" value="$res"/>
            <rfilter type="box"/>
        </film>
    </sensor>

    <bsdf type="diffuse" id="white">
        <rgb name="reflectance" value="0.803922, 0.803922, 0.803922"/>
    </bsdf>
    <bsdf type="diffuse" id="green">
        <rgb name="reflectance" value="0.156863, 0.803922, 0.172549"/>
    </bsdf>
    <bsdf type="diffuse" id="red">
        <rgb name="reflectance" value="0.803922, 0.152941, 0.152941"/>
    </bsdf>
    <bsdf type="conductor" id="mirror"/>
    <bsdf type="dielectric" id="glass">
        <float name="int_ior" value="1.6"/>
        <float name="ext_ior" value="1"/>
    </bsdf>

    <!-- floor, z = -1.28002; normal (0 0 1) -->
    <shape type="rectangle" id="floor">
        <transform name="to_world">
            <matrix value="1.28002 0 0 0.00973 0 1.28002 0 0.02453 0 0 1 -1.28002 0 0 0 1"/>
        </transform>
        <ref id="white"/>
    </shape>
    <!-- ceiling, z = 1.28002; normal (0 0 -1) -->
    <shape type="rectangle" id="ceiling">
        <transform name="to_world">
            <matrix value="1.28002 0 0 0.00973 0 -1.28002 0 0.02453 0 0 -1 1.28002 0 0 0 1"/>
        </transform>
        <ref id="white"/>
    </shape>
    <!-- back wall, y = 1.30455; normal (0 -1 0) -->
    <shape type="rectangle" id="back">
        <transform name="to_world">
            <matrix value="1.28002 0 0 0.00973 0 0 -1 1.30455 0 1.28002 0 0 0 0 0 1"/>
        </transform>
        <ref id="white"/>
    </shape>
    <!-- left wall (green), x = -1.27029; normal (1 0 0) -->
    <shape type="rectangle" id="left">
        <transform name="to_world">
            <matrix value="0 0 1 -1.27029 1.28002 0 0 0.02453 0 1.28002 0 0 0 0 0 1"/>
        </transform>
        <ref id="green"/>
    </shape>
    <!-- right wall (red), x = 1.28975; normal (-1 0 0) -->
    <shape type="rectangle" id="right">
        <transform name="to_world">
            <matrix value="0 0 -1 1.28975 0 1.28002 0 0.02453 1.28002 0 0 0 0 0 0 1"/>
        </transform>
        <ref id="red"/>
    </shape>

    <shape type="sphere" id="mirror_sphere">
        <point name="center" x="-0.53885" y="0.02453" z="-0.78002"/>
        <float name="radius" value="0.5"/>
        <ref id="mirror"/>
    </shape>
    <shape type="sphere" id="glass_sphere">
        <point name="center" x="0.55831" y="0.02453" z="-0.78002"/>
        <float name="radius" value="0.5"/>
        <ref id="glass"/>
    </shape>

    <!-- The light box: white sides and top with outward normals, emitting bottom. -->
    <!-- light box side, x = 0.25; normal (1 0 0) -->
    <shape type="rectangle" id="lightbox_px">
        <transform name="to_world">
            <matrix value="0 0 1 0.25 0.25 0 0 0 0 0.01 0 1.27002 0 0 0 1"/>
        </transform>
        <ref id="white"/>
    </shape>
    <!-- light box side, x = -0.25; normal (-1 0 0) -->
    <shape type="rectangle" id="lightbox_nx">
        <transform name="to_world">
            <matrix value="0 0 -1 -0.25 0 0.25 0 0 0.01 0 0 1.27002 0 0 0 1"/>
        </transform>
        <ref id="white"/>
    </shape>
    <!-- light box side, y = 0.25; normal (0 1 0) -->
    <shape type="rectangle" id="lightbox_py">
        <transform name="to_world">
            <matrix value="0 0.25 0 0 0 0 1 0.25 0.01 0 0 1.27002 0 0 0 1"/>
        </transform>
        <ref id="white"/>
    </shape>
    <!-- light box side, y = -0.25; normal (0 -1 0) -->
    <shape type="rectangle" id="lightbox_ny">
        <transform name="to_world">
            <matrix value="0.25 0 0 0 0 0 -1 -0.25 0 0.01 0 1.27002 0 0 0 1"/>
        </transform>
        <ref id="white"/>
    </shape>
    <!-- light box top, z = 1.28002; normal (0 0 1) -->
    <shape type="rectangle" id="lightbox_top">
        <transform name="to_world">
            <matrix value="0.25 0 0 0 0 0.25 0 0 0 0 1 1.28002 0 0 0 1"/>
        </transform>
        <ref id="white"/>
    </shape>
    <!-- emitting bottom of the light box, z = 1.26002; normal (0 0 -1) -->
    <shape type="rectangle" id="light">
        <transform name="to_world">
            <matrix value="0.25 0 0 0 0 -0.25 0 0 0 0 -1 1.26002 0 0 0 1"/>
        </transform>
        <bsdf type="diffuse">
            <rgb name="reflectance" value="0"/>
        </bsdf>
        <emitter type="area">
            <rgb name="radiance" value="25.0333, 25.0333, 25.0333"/>
        </emitter>
    </shape>
</scene>
