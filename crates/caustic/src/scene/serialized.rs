//! Mitsuba's `.serialized` meshes (its src/shapes/serialized.cpp, format versions 3 and 4).
//!
//! Layout (little endian): per mesh a `u16` magic `0x041C` and a `u16` version (3 or 4), then a
//! zlib stream holding a `u32` flag word (`0x0001` vertex normals, `0x0002` texture
//! coordinates, `0x0008` vertex colours, `0x0010` face normals, `0x1000` single /
//! `0x2000` double precision), the mesh name as a NUL-terminated string (version 4 only),
//! `u64` vertex and triangle counts, the positions, the normals, the texture coordinates and
//! the colours (each array present when flagged; `f32` or `f64`), and the triangles as `u32`
//! triples. Meshes are concatenated; the file ends with each mesh's file offset (`u64` in
//! version 4, `u32` in version 3) and a `u32` mesh count.
//!
//! As Mitsuba 3: `shape_index` selects the mesh, texture coordinates are not flipped, vertex
//! colours are skipped, and the file's face-normal flag is ignored (the shape's `face_normals`
//! parameter decides).

use super::mesh_io::{MeshData, MeshIoError};
use flate2::read::ZlibDecoder;
use glam::{Vec2, Vec3};
use std::io::Read;
use std::path::Path;

const MAGIC: u16 = 0x041C;
const HAS_NORMALS: u32 = 0x0001;
const HAS_TEXCOORDS: u32 = 0x0002;
const HAS_COLORS: u32 = 0x0008;
const DOUBLE_PRECISION: u32 = 0x2000;

fn err(path: &Path, message: impl Into<String>) -> MeshIoError {
    MeshIoError { path: path.to_path_buf(), message: message.into() }
}

/// Reads mesh `shape_index` of a `.serialized` file.
pub fn read_serialized(path: &Path, shape_index: usize) -> Result<MeshData, MeshIoError> {
    let bytes = std::fs::read(path).map_err(|e| err(path, format!("cannot read serialized file: {e}")))?;
    parse_serialized(&bytes, shape_index, path)
}

/// Parses a `.serialized` file held in memory; `path` is only used in messages.
pub fn parse_serialized(bytes: &[u8], shape_index: usize, path: &Path) -> Result<MeshData, MeshIoError> {
    let bad = |m: String| err(path, format!("malformed serialized mesh: {m}"));
    let u16_at = |o: usize| bytes.get(o..o + 2).map(|b| u16::from_le_bytes([b[0], b[1]]));
    let (Some(magic), Some(version)) = (u16_at(0), u16_at(2)) else {
        return Err(bad("the file is shorter than its 4-byte header".into()));
    };
    if magic != MAGIC {
        return Err(bad(format!("bad file identifier 0x{magic:04X} (expected 0x041C)")));
    }
    if version != 3 && version != 4 {
        return Err(bad(format!("unsupported format version {version} (expected 3 or 4)")));
    }
    let start = if shape_index == 0 {
        0
    } else {
        let n = bytes.len();
        let count =
            bytes.get(n.saturating_sub(4)..).filter(|_| n >= 8).map(|b| u32::from_le_bytes([b[0], b[1], b[2], b[3]]));
        let count = count.ok_or_else(|| bad("no end-of-file dictionary".into()))? as usize;
        if shape_index >= count {
            return Err(err(
                path,
                format!(
                    "shape_index {shape_index} is out of range: the file holds {count} meshes (0..{})",
                    count.max(1) - 1
                ),
            ));
        }
        let width = if version == 4 { 8 } else { 4 };
        let at = (count - shape_index)
            .checked_mul(width)
            .and_then(|d| n.checked_sub(4 + d))
            .ok_or_else(|| bad("end-of-file dictionary larger than the file".into()))?;
        let offset = if version == 4 {
            u64::from_le_bytes(bytes[at..at + 8].try_into().unwrap_or([0; 8]))
        } else {
            u32::from_le_bytes(bytes[at..at + 4].try_into().unwrap_or([0; 4])) as u64
        };
        let offset = usize::try_from(offset).ok().filter(|&o| o + 4 <= n);
        offset.ok_or_else(|| bad(format!("mesh {shape_index} starts past the end of the file")))?
    };
    if u16_at(start) != Some(MAGIC) {
        return Err(bad(format!("mesh {shape_index} at byte {start} has no 0x041C header")));
    }
    let mut z = Stream { inner: ZlibDecoder::new(&bytes[start + 4..]), path, shape_index };
    let flags = z.u32()?;
    if version == 4 {
        // The mesh name, NUL-terminated.
        while z.bytes::<1>()?[0] != 0 {}
    }
    let vertex_count = z.u64()?;
    let face_count = z.u64()?;
    // Every vertex takes at least 12 bytes and every triangle 12: reject absurd counts before
    // reserving memory (a zlib stream expands at most about 1032 times).
    let limit = (bytes.len() as u64).saturating_mul(1100);
    if vertex_count.saturating_mul(12) > limit || face_count.saturating_mul(12) > limit {
        return Err(bad(format!("{vertex_count} vertices and {face_count} triangles are more than the file holds")));
    }
    let (nv, nf) = (vertex_count as usize, face_count as usize);
    let double = flags & DOUBLE_PRECISION != 0;
    let positions = z.floats(nv * 3, double)?;
    let normals = if flags & HAS_NORMALS != 0 { z.floats(nv * 3, double)? } else { Vec::new() };
    let uvs = if flags & HAS_TEXCOORDS != 0 { z.floats(nv * 2, double)? } else { Vec::new() };
    if flags & HAS_COLORS != 0 {
        z.floats(nv * 3, double)?;
    }
    let mut indices = Vec::with_capacity(nf);
    for _ in 0..nf {
        let b = z.bytes::<12>()?;
        let i = |k: usize| u32::from_le_bytes([b[4 * k], b[4 * k + 1], b[4 * k + 2], b[4 * k + 3]]);
        indices.push([i(0), i(1), i(2)]);
    }
    let v3 = |v: &[f32]| v.chunks_exact(3).map(|c| Vec3::new(c[0], c[1], c[2])).collect::<Vec<_>>();
    Ok(MeshData {
        positions: v3(&positions),
        normals: v3(&normals),
        uvs: uvs.chunks_exact(2).map(|c| Vec2::new(c[0], c[1])).collect(),
        indices,
        ..MeshData::default()
    })
}

struct Stream<'a> {
    inner: ZlibDecoder<&'a [u8]>,
    path: &'a Path,
    shape_index: usize,
}

impl Stream<'_> {
    fn bytes<const N: usize>(&mut self) -> Result<[u8; N], MeshIoError> {
        let mut b = [0u8; N];
        self.inner.read_exact(&mut b).map_err(|e| {
            let what = if e.kind() == std::io::ErrorKind::UnexpectedEof {
                "unexpected end of the compressed data (truncated file?)".to_string()
            } else {
                format!("corrupt compressed data ({e})")
            };
            err(self.path, format!("malformed serialized mesh {}: {what}", self.shape_index))
        })?;
        Ok(b)
    }

    fn u32(&mut self) -> Result<u32, MeshIoError> {
        Ok(u32::from_le_bytes(self.bytes::<4>()?))
    }

    fn u64(&mut self) -> Result<u64, MeshIoError> {
        Ok(u64::from_le_bytes(self.bytes::<8>()?))
    }

    fn floats(&mut self, n: usize, double: bool) -> Result<Vec<f32>, MeshIoError> {
        let mut v = Vec::with_capacity(n);
        for _ in 0..n {
            v.push(if double {
                f64::from_le_bytes(self.bytes::<8>()?) as f32
            } else {
                f32::from_le_bytes(self.bytes::<4>()?)
            });
        }
        Ok(v)
    }
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;
    use flate2::write::ZlibEncoder;
    use std::io::Write;

    /// One mesh in the documented layout: positions, optional normals and uvs, triangles.
    pub(crate) fn mesh_bytes(
        version: u16,
        double: bool,
        p: &[[f64; 3]],
        n: bool,
        uv: bool,
        tris: &[[u32; 3]],
    ) -> Vec<u8> {
        let mut body = Vec::new();
        let flags =
            ((n as u32) * HAS_NORMALS) | ((uv as u32) * HAS_TEXCOORDS) | if double { DOUBLE_PRECISION } else { 0x1000 };
        body.extend(flags.to_le_bytes());
        if version == 4 {
            body.extend(b"mesh\0");
        }
        body.extend((p.len() as u64).to_le_bytes());
        body.extend((tris.len() as u64).to_le_bytes());
        let mut put = |x: f64| {
            if double {
                body.extend(x.to_le_bytes())
            } else {
                body.extend((x as f32).to_le_bytes())
            }
        };
        for v in p {
            v.iter().for_each(|&x| put(x));
        }
        if n {
            for _ in p {
                [0.0, 0.0, 1.0].iter().for_each(|&x| put(x));
            }
        }
        if uv {
            for v in p {
                [v[0], v[1]].iter().for_each(|&x| put(x));
            }
        }
        for t in tris {
            t.iter().for_each(|i| body.extend(i.to_le_bytes()));
        }
        let mut out = Vec::new();
        out.extend(MAGIC.to_le_bytes());
        out.extend(version.to_le_bytes());
        let mut z = ZlibEncoder::new(Vec::new(), flate2::Compression::default());
        z.write_all(&body).unwrap();
        out.extend(z.finish().unwrap());
        out
    }

    /// Meshes concatenated with the end-of-file dictionary.
    pub(crate) fn file_bytes(version: u16, meshes: &[Vec<u8>]) -> Vec<u8> {
        let mut out = Vec::new();
        let mut offsets = Vec::new();
        for m in meshes {
            offsets.push(out.len() as u64);
            out.extend(m);
        }
        for o in offsets {
            if version == 4 {
                out.extend(o.to_le_bytes());
            } else {
                out.extend((o as u32).to_le_bytes());
            }
        }
        out.extend((meshes.len() as u32).to_le_bytes());
        out
    }

    #[test]
    fn versions_3_and_4_and_shape_index() {
        let tri = [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]];
        let quad = [[0.0, 0.0, 1.0], [2.0, 0.0, 1.0], [2.0, 2.0, 1.0], [0.0, 2.0, 1.0]];
        let p = Path::new("t.serialized");
        for version in [3, 4] {
            let a = mesh_bytes(version, false, &tri, true, false, &[[0, 1, 2]]);
            let b = mesh_bytes(version, true, &quad, false, true, &[[0, 1, 2], [0, 2, 3]]);
            let file = file_bytes(version, &[a, b]);
            let m0 = parse_serialized(&file, 0, p).unwrap();
            assert_eq!((m0.positions.len(), m0.normals.len(), m0.uvs.len(), m0.indices.len()), (3, 3, 0, 1));
            let m1 = parse_serialized(&file, 1, p).unwrap();
            assert_eq!((m1.positions.len(), m1.normals.len(), m1.uvs.len()), (4, 0, 4));
            assert_eq!(m1.indices, vec![[0, 1, 2], [0, 2, 3]]);
            assert_eq!(m1.positions[2], Vec3::new(2.0, 2.0, 1.0));
            assert_eq!(m1.uvs[1], Vec2::new(2.0, 0.0));
            let e = parse_serialized(&file, 2, p).unwrap_err().message;
            assert!(e.contains("shape_index 2 is out of range: the file holds 2 meshes"), "{e}");
            // Truncated: every cut is an error, never a panic.
            for cut in [0, 3, 10, 20] {
                assert!(parse_serialized(&file[..cut], 0, p).is_err(), "cut at {cut}");
            }
            assert!(parse_serialized(&file[..file.len() - 3], 1, p).is_err());
        }
        let mut bad = file_bytes(4, &[mesh_bytes(4, false, &tri, false, false, &[[0, 1, 2]])]);
        bad[0] = 0x1D;
        assert!(parse_serialized(&bad, 0, p).unwrap_err().message.contains("bad file identifier 0x041D"));
        bad[0] = 0x1C;
        bad[2] = 5;
        assert!(parse_serialized(&bad, 0, p).unwrap_err().message.contains("unsupported format version 5"));
    }
}
