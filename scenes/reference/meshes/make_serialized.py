"""Writes the .serialized test meshes from the format Mitsuba 3 documents (src/shapes/serialized.cpp):
shapes.serialized (version 4): mesh 0 an octahedron subdivided twice, projected on the unit sphere,
with vertex normals, single precision; mesh 1 a unit quad with texture coordinates, double precision.
shapes_v3.serialized (version 3): the octahedron again, without normals. Run with any python3."""
import struct, zlib, math

def octa_sphere(levels):
    v = [(1,0,0),(-1,0,0),(0,1,0),(0,-1,0),(0,0,1),(0,0,-1)]
    f = [(0,2,4),(2,1,4),(1,3,4),(3,0,4),(2,0,5),(1,2,5),(3,1,5),(0,3,5)]
    for _ in range(levels):
        cache, nf = {}, []
        def mid(a, b):
            k = (min(a,b), max(a,b))
            if k not in cache:
                p = [(v[a][i]+v[b][i])/2 for i in range(3)]
                l = math.sqrt(sum(x*x for x in p)); v.append(tuple(x/l for x in p)); cache[k] = len(v)-1
            return cache[k]
        for a,b,c in f:
            ab, bc, ca = mid(a,b), mid(b,c), mid(c,a)
            nf += [(a,ab,ca),(ab,b,bc),(ca,bc,c),(ab,bc,ca)]
        f = nf
    return v, f

def mesh(version, double, name, pos, faces, normals=None, uvs=None):
    flags = (0x0001 if normals else 0) | (0x0002 if uvs else 0) | (0x2000 if double else 0x1000)
    fmt = '<d' if double else '<f'
    body = struct.pack('<I', flags)
    if version == 4:
        body += name.encode() + b'\0'
    body += struct.pack('<QQ', len(pos), len(faces))
    for arr in [pos, normals, uvs]:
        if arr:
            body += b''.join(struct.pack(fmt, x) for p in arr for x in p)
    body += b''.join(struct.pack('<III', *t) for t in faces)
    return struct.pack('<HH', 0x041C, version) + zlib.compress(body)

def write(path, version, meshes):
    out, offs = b'', []
    for m in meshes:
        offs.append(len(out)); out += m
    out += b''.join(struct.pack('<Q' if version == 4 else '<I', o) for o in offs) + struct.pack('<I', len(meshes))
    open(path, 'wb').write(out)

v, f = octa_sphere(2)
quad = [(-1,-1,0),(1,-1,0),(1,1,0),(-1,1,0)]
write('shapes.serialized', 4, [mesh(4, False, 'sphere', v, f, normals=v),
                               mesh(4, True, 'quad', quad, [(0,1,2),(0,2,3)], uvs=[(0,0),(1,0),(1,1),(0,1)])])
write('shapes_v3.serialized', 3, [mesh(3, False, '', v, f)])
