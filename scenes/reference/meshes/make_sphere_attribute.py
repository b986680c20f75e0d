import numpy as np, mitsuba as mi, sys
mi.set_variant("scalar_rgb")
rng = np.random.default_rng(14)
m = mi.load_dict({'type': 'ply', 'filename': '/tmp/mdata/common/meshes/sphere.ply'})
m.add_attribute("face_weight", 1, rng.random(m.face_count()).astype(np.float32))
m.add_attribute("face_color", 3, rng.random(3 * m.face_count()).astype(np.float32))
m.add_attribute("vertex_color", 3, rng.random(3 * m.vertex_count()).astype(np.float32))
m.write_ply(sys.argv[1])
print(m.vertex_count(), m.face_count())
