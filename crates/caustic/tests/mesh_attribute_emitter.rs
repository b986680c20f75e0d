//! A `mesh_attribute` texture as an area emitter's radiance: a sphere mesh whose triangles
//! emit their PLY face colour (or its vertex colours, interpolated) over a floor. The path
//! tracer (next-event estimation at each sampled triangle, MIS against the emission its BSDF
//! samples find at the hit) and the light tracer (emission from each sampled triangle) must
//! agree per pixel and in the image mean. A lookup that ignored the sampled triangle (what
//! Mitsuba 3.9's emitter sampling does: its sampled interaction has `prim_index` 0) makes the
//! two disagree.

mod common;

use caustic::integrator::{BidirMode, BidirSettings};
use common::{render_bidir, render_path, z_test};

const RES: u32 = 24;

fn scene(attr: &str) -> common::Loaded {
    let xml = format!(
        r#"<scene version="3.0.0">
    <integrator type="path"><integer name="max_depth" value="3"/></integrator>
    <sensor type="perspective">
        <float name="fov" value="50"/>
        <transform name="to_world"><lookat origin="0, 2.5, 3" target="0, 0, 0" up="0, 1, 0"/></transform>
        <sampler type="independent"><integer name="sample_count" value="16"/></sampler>
        <film type="hdrfilm"><integer name="width" value="{RES}"/><integer name="height" value="{RES}"/>
            <rfilter type="box"/></film>
    </sensor>
    <shape type="rectangle">
        <transform name="to_world"><scale value="3"/><rotate x="1" angle="-90"/></transform>
        <bsdf type="diffuse"><rgb name="reflectance" value="0.7"/></bsdf>
    </shape>
    <shape type="ply">
        <string name="filename" value="scenes/reference/meshes/sphere_attribute.ply"/>
        <transform name="to_world"><scale value="0.004"/><translate value="0.3, 0.9, 0"/></transform>
        <emitter type="area">
            <texture type="mesh_attribute" name="radiance">
                <string name="name" value="{attr}"/>
                <float name="scale" value="6"/>
            </texture>
        </emitter>
    </shape>
</scene>"#
    );
    let mut l = common::load_xml(&xml).unwrap_or_else(|e| panic!("{e}"));
    l.scene.filter = caustic::film::Filter::Box;
    l
}

#[test]
fn path_and_light_tracer_agree_on_a_mesh_attribute_emitter() {
    let mut failures = Vec::new();
    for attr in ["face_color", "vertex_color"] {
        let l = scene(attr);
        let path = render_path(&l.scene, &l.job.integrator, 256, 31);
        let lt = BidirSettings { max_depth: 3, ..BidirSettings::new(BidirMode::LightTrace) };
        let light = render_bidir(&l.scene, &lt, 256, 32);
        let z = z_test(&path, &light);
        let line = format!(
            "{attr}: {:.1}% of pixels pass (worst |z| {:.1}), means {:.5} (path) vs {:.5} (light tracer), image z {:.2}",
            100.0 * z.pass_fraction,
            z.worst.1,
            z.means.0,
            z.means.1,
            z.image_z
        );
        eprintln!("{line}");
        assert!(z.means.0 > 1e-3, "{attr}: the emitter lights nothing ({line})");
        if z.pass_fraction < 0.99 || z.image_z.abs() > 4.0 {
            failures.push(line);
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}
