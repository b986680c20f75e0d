//! Mesh file readers: Wavefront OBJ (through `tobj`) and PLY (ASCII, binary little and big
//! endian; parsed here so that every malformed file gives an error and never a panic).
//!
//! Readers return object-space [`MeshData`]; [`crate::shape::TriangleMesh::new`] then
//! applies `to_world`, checks indices and finite positions, and drops degenerate triangles.

use crate::math::color::srgb_to_linear;
use crate::texture::mesh_attribute::MeshAttribute;
use glam::{Vec2, Vec3};
use std::path::{Path, PathBuf};

/// Object-space triangle data read from a file. `normals` and `uvs` are empty or hold one
/// entry per position.
#[derive(Clone, Debug, Default)]
pub struct MeshData {
    pub positions: Vec<Vec3>,
    pub normals: Vec<Vec3>,
    pub uvs: Vec<Vec2>,
    pub indices: Vec<[u32; 3]>,
    /// Faces with fewer than three vertices, which were skipped.
    pub skipped_faces: usize,
    /// PLY vertex attributes (one entry per position) and face attributes (one entry per
    /// triangle of `indices`), named as Mitsuba 3 names them (`vertex_color`, `face_weight`).
    pub attributes: Vec<MeshAttribute>,
}

#[derive(Debug, thiserror::Error)]
#[error("{path}: {message}")]
pub struct MeshIoError {
    pub path: PathBuf,
    pub message: String,
}

fn err(path: &Path, message: impl Into<String>) -> MeshIoError {
    MeshIoError { path: path.to_path_buf(), message: message.into() }
}

// ---------------------------------------------------------------------------------------------
// OBJ
// ---------------------------------------------------------------------------------------------

/// Reads an OBJ file: polygons are triangulated (fans), all objects and groups are merged
/// into one mesh, materials are ignored. With `flip_tex_coords` (Mitsuba's default) every
/// texture coordinate becomes (u, 1 − v).
pub fn read_obj(path: &Path, flip_tex_coords: bool) -> Result<MeshData, MeshIoError> {
    let file = std::fs::File::open(path).map_err(|e| err(path, format!("cannot open OBJ file: {e}")))?;
    let mut reader = std::io::BufReader::new(file);
    parse_obj(&mut reader, path, flip_tex_coords)
}

/// Parses OBJ text from a reader; `path` is only used in messages.
pub fn parse_obj(
    reader: &mut impl std::io::BufRead,
    path: &Path,
    flip_tex_coords: bool,
) -> Result<MeshData, MeshIoError> {
    // The struct update covers fields that exist only with tobj's optional features.
    #[allow(clippy::needless_update)]
    let opts = tobj::LoadOptions {
        single_index: true,
        triangulate: true,
        ignore_points: true,
        ignore_lines: true,
        ..Default::default()
    };
    // Materials are never parsed: tobj's MTL parser can panic on malformed lines.
    let (models, _materials) = tobj::load_obj_buf(reader, &opts, |_| Err(tobj::LoadError::OpenFileFailed))
        .map_err(|e| err(path, format!("malformed OBJ file: {e}")))?;
    let mut out = MeshData::default();
    let all_normals =
        models.iter().all(|m| !m.mesh.normals.is_empty() && m.mesh.normals.len() == m.mesh.positions.len());
    let all_uvs =
        models.iter().all(|m| !m.mesh.texcoords.is_empty() && m.mesh.texcoords.len() / 2 == m.mesh.positions.len() / 3);
    for model in &models {
        let m = &model.mesh;
        let base = out.positions.len();
        if base + m.positions.len() / 3 > u32::MAX as usize {
            return Err(err(path, "too many vertices (more than 2^32)"));
        }
        out.positions.extend(m.positions.chunks_exact(3).map(|p| Vec3::new(p[0], p[1], p[2])));
        if all_normals {
            out.normals.extend(m.normals.chunks_exact(3).map(|n| Vec3::new(n[0], n[1], n[2])));
        }
        if all_uvs {
            out.uvs.extend(
                m.texcoords.chunks_exact(2).map(|t| Vec2::new(t[0], if flip_tex_coords { 1.0 - t[1] } else { t[1] })),
            );
        }
        let b = base as u32;
        out.indices.extend(m.indices.chunks_exact(3).map(|t| [t[0] + b, t[1] + b, t[2] + b]));
    }
    Ok(out)
}

// ---------------------------------------------------------------------------------------------
// PLY
// ---------------------------------------------------------------------------------------------

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Format {
    Ascii,
    BinaryLe,
    BinaryBe,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Scalar {
    I8,
    U8,
    I16,
    U16,
    I32,
    U32,
    F32,
    F64,
}

impl Scalar {
    fn parse(s: &str) -> Option<Scalar> {
        Some(match s {
            "char" | "int8" => Scalar::I8,
            "uchar" | "uint8" => Scalar::U8,
            "short" | "int16" => Scalar::I16,
            "ushort" | "uint16" => Scalar::U16,
            "int" | "int32" => Scalar::I32,
            "uint" | "uint32" => Scalar::U32,
            "float" | "float32" => Scalar::F32,
            "double" | "float64" => Scalar::F64,
            _ => return None,
        })
    }

    fn size(self) -> usize {
        match self {
            Scalar::I8 | Scalar::U8 => 1,
            Scalar::I16 | Scalar::U16 => 2,
            Scalar::I32 | Scalar::U32 | Scalar::F32 => 4,
            Scalar::F64 => 8,
        }
    }

    fn is_integer(self) -> bool {
        !matches!(self, Scalar::F32 | Scalar::F64)
    }
}

#[derive(Clone, Debug)]
enum Property {
    Scalar { name: String, ty: Scalar },
    List { name: String, count: Scalar, item: Scalar },
}

#[derive(Clone, Debug)]
struct Element {
    name: String,
    count: usize,
    properties: Vec<Property>,
}

/// Reads a PLY mesh: `vertex` with x y z (float or double), optional nx ny nz and texture
/// coordinates (u v, s t, texture_u texture_v or texture_s texture_t); `face` with a
/// `vertex_indices` (or `vertex_index`) list, polygons fan-triangulated (a face attribute
/// holds for each of its polygon's triangles). Other vertex and face properties become mesh
/// attributes as Mitsuba 3's `ply` plugin groups them (see [`group_attributes`]); other
/// elements are skipped.
pub fn read_ply(path: &Path) -> Result<MeshData, MeshIoError> {
    let bytes = std::fs::read(path).map_err(|e| err(path, format!("cannot read PLY file: {e}")))?;
    parse_ply(&bytes, path)
}

/// Parses PLY bytes; `path` is only used in messages.
pub fn parse_ply(bytes: &[u8], path: &Path) -> Result<MeshData, MeshIoError> {
    let (format, elements, body) =
        parse_ply_header(bytes).map_err(|m| err(path, format!("malformed PLY header: {m}")))?;
    let mut reader = match format {
        Format::Ascii => {
            let text =
                std::str::from_utf8(body).map_err(|_| err(path, "malformed ASCII PLY: the data is not valid text"))?;
            Reader::Ascii { tokens: text.split_ascii_whitespace() }
        }
        Format::BinaryLe => Reader::Binary { data: body, pos: 0, big_endian: false },
        Format::BinaryBe => Reader::Binary { data: body, pos: 0, big_endian: true },
    };
    read_ply_body(&mut reader, &elements, body.len()).map_err(|m| err(path, format!("malformed PLY data: {m}")))
}

fn parse_ply_header(bytes: &[u8]) -> Result<(Format, Vec<Element>, &[u8]), String> {
    let mut pos = 0;
    let mut next_line = || -> Option<&[u8]> {
        if pos >= bytes.len() {
            return None;
        }
        let end = bytes[pos..].iter().position(|&b| b == b'\n').map(|i| pos + i).unwrap_or(bytes.len());
        let line = &bytes[pos..end];
        pos = (end + 1).min(bytes.len());
        Some(line)
    };
    let first = next_line().ok_or("empty file")?;
    if first.strip_suffix(b"\r").unwrap_or(first) != b"ply" {
        return Err("the file does not start with 'ply'".into());
    }
    let mut format = None;
    let mut elements: Vec<Element> = Vec::new();
    loop {
        let line = next_line().ok_or("missing 'end_header'")?;
        let line = std::str::from_utf8(line).map_err(|_| "header is not valid text")?;
        let mut tok = line.split_ascii_whitespace();
        let Some(key) = tok.next() else { continue };
        match key {
            "comment" | "obj_info" => {}
            "format" => {
                let f = match tok.next() {
                    Some("ascii") => Format::Ascii,
                    Some("binary_little_endian") => Format::BinaryLe,
                    Some("binary_big_endian") => Format::BinaryBe,
                    other => return Err(format!("unknown format '{}'", other.unwrap_or(""))),
                };
                if tok.next() != Some("1.0") {
                    return Err("expected format version 1.0".into());
                }
                format = Some(f);
            }
            "element" => {
                let name = tok.next().ok_or("'element' without a name")?.to_string();
                let count = tok
                    .next()
                    .and_then(|c| c.parse::<usize>().ok())
                    .ok_or_else(|| format!("element '{name}' has no valid count"))?;
                elements.push(Element { name, count, properties: Vec::new() });
            }
            "property" => {
                let el = elements.last_mut().ok_or("'property' before any 'element'")?;
                let ty = tok.next().ok_or("'property' without a type")?;
                let prop = if ty == "list" {
                    let count = tok.next().and_then(Scalar::parse).ok_or("bad list count type")?;
                    let item = tok.next().and_then(Scalar::parse).ok_or("bad list item type")?;
                    if !count.is_integer() {
                        return Err("list count type must be an integer type".into());
                    }
                    Property::List { name: tok.next().ok_or("list property without a name")?.to_string(), count, item }
                } else {
                    let ty = Scalar::parse(ty).ok_or_else(|| format!("unknown property type '{ty}'"))?;
                    Property::Scalar { name: tok.next().ok_or("property without a name")?.to_string(), ty }
                };
                el.properties.push(prop);
            }
            "end_header" => break,
            other => return Err(format!("unknown header line '{other}'")),
        }
    }
    let format = format.ok_or("missing 'format' line")?;
    Ok((format, elements, &bytes[pos..]))
}

enum Reader<'a> {
    Ascii { tokens: std::str::SplitAsciiWhitespace<'a> },
    Binary { data: &'a [u8], pos: usize, big_endian: bool },
}

impl Reader<'_> {
    /// Next value as f64 (integers are exact up to 2^53).
    #[inline]
    fn read(&mut self, ty: Scalar) -> Result<f64, String> {
        match self {
            Reader::Ascii { tokens } => {
                let t = tokens.next().ok_or("unexpected end of file")?;
                if ty.is_integer() {
                    let v: i64 = t.parse().map_err(|_| format!("expected an integer, got '{t}'"))?;
                    let (lo, hi): (i64, i64) = match ty {
                        Scalar::I8 => (i8::MIN as i64, i8::MAX as i64),
                        Scalar::U8 => (0, u8::MAX as i64),
                        Scalar::I16 => (i16::MIN as i64, i16::MAX as i64),
                        Scalar::U16 => (0, u16::MAX as i64),
                        Scalar::I32 => (i32::MIN as i64, i32::MAX as i64),
                        _ => (0, u32::MAX as i64),
                    };
                    if v < lo || v > hi {
                        return Err(format!("value {v} does not fit its type"));
                    }
                    Ok(v as f64)
                } else {
                    t.parse::<f64>().map_err(|_| format!("expected a number, got '{t}'"))
                }
            }
            Reader::Binary { data, pos, big_endian } => {
                let n = ty.size();
                let bytes = data.get(*pos..*pos + n).ok_or("unexpected end of file")?;
                *pos += n;
                let mut b = [0u8; 8];
                b[..n].copy_from_slice(bytes);
                if *big_endian {
                    b[..n].reverse();
                }
                Ok(match ty {
                    Scalar::I8 => b[0] as i8 as f64,
                    Scalar::U8 => b[0] as f64,
                    Scalar::I16 => i16::from_le_bytes([b[0], b[1]]) as f64,
                    Scalar::U16 => u16::from_le_bytes([b[0], b[1]]) as f64,
                    Scalar::I32 => i32::from_le_bytes([b[0], b[1], b[2], b[3]]) as f64,
                    Scalar::U32 => u32::from_le_bytes([b[0], b[1], b[2], b[3]]) as f64,
                    Scalar::F32 => f32::from_le_bytes([b[0], b[1], b[2], b[3]]) as f64,
                    Scalar::F64 => f64::from_le_bytes(b),
                })
            }
        }
    }
}

/// Mitsuba 3's grouping of the remaining properties of an element into attributes
/// (`find_other_fields` in its src/shapes/ply.h): `r g b` (or `red green blue`) anywhere
/// make `{kind}_color`; then runs of consecutive `{prefix}_{c}` properties whose one-letter
/// postfixes follow one of x y z w, r g b a, 0 1 2 3, 1 2 3 4 make `{kind}_{prefix}`
/// (`{kind}_{prefix}_color` for r g b a), kept when they have 1 or 3 components (others are
/// ignored, as Mitsuba does with a warning). Returns each attribute's name and the indices of
/// its properties in `names`. The alpha of `r g b a` is dropped: caustic's attributes have 1
/// or 3 components (Mitsuba keeps a 4-component colour, which its textures cannot evaluate).
pub fn group_attributes(kind: &str, names: &[&str]) -> Vec<(String, Vec<usize>)> {
    let mut out = Vec::new();
    let find = |n: &str| names.iter().position(|x| *x == n);
    let mut used = vec![false; names.len()];
    let rgb = match (find("r"), find("g"), find("b")) {
        (Some(r), Some(g), Some(b)) => Some([r, g, b]),
        _ => match (find("red"), find("green"), find("blue")) {
            (Some(r), Some(g), Some(b)) => Some([r, g, b]),
            _ => None,
        },
    };
    if let Some(c) = rgb {
        out.push((format!("{kind}color"), c.to_vec()));
    }
    for n in ["r", "g", "b", "a", "red", "green", "blue", "alpha"] {
        if let Some(i) = find(n) {
            used[i] = true;
        }
    }
    const POSTFIXES: [&[u8; 4]; 4] = [b"xr01", b"yg12", b"zb23", b"wa34"];
    let mut seen_prefixes: Vec<String> = Vec::new();
    let mut i = 0;
    while i < names.len() {
        let Some((prefix, post)) = names[i].rsplit_once('_').filter(|(_, p)| p.len() == 1 && !used[i]) else {
            i += 1;
            continue;
        };
        let post = post.as_bytes()[0];
        let Some(category) = POSTFIXES[0].iter().position(|&c| c == post) else {
            i += 1;
            continue;
        };
        if seen_prefixes.iter().any(|p| p == prefix) {
            i += 1;
            continue;
        }
        let mut run = vec![i];
        let mut j = i + 1;
        while j < names.len() && run.len() < 4 {
            match names[j].rsplit_once('_') {
                Some((p2, q)) if p2 == prefix && q.as_bytes() == [POSTFIXES[run.len()][category]] => run.push(j),
                _ => break,
            }
            j += 1;
        }
        seen_prefixes.push(prefix.to_string());
        if run.len() == 1 || run.len() == 3 {
            let color = if category == 1 { "_color" } else { "" };
            out.push((format!("{kind}{prefix}{color}"), run));
        }
        i = j;
    }
    out
}

/// An attribute value as Mitsuba 3.9.1 reads it: floats and `uchar` as they are (its
/// converter leaves 8-bit unsigned values unnormalised, 0–255, and warns that colours are
/// expected in [0, 1]); the other integer types normalised by the type's largest value and
/// sRGB-decoded (measured with its `ply` plugin: char 100 → 0.5827, ushort 32768 → 0.2140).
fn attribute_value(v: f64, ty: Scalar) -> f32 {
    let max = match ty {
        Scalar::F32 | Scalar::F64 | Scalar::U8 => return v as f32,
        Scalar::I8 => i8::MAX as f64,
        Scalar::I16 => i16::MAX as f64,
        Scalar::U16 => u16::MAX as f64,
        Scalar::I32 => i32::MAX as f64,
        Scalar::U32 => u32::MAX as f64,
    };
    srgb_to_linear((v / max) as f32)
}

/// The attribute groups of the scalar properties `props` (index into the element's
/// properties, name, type) not otherwise used, as (attribute, property indices, types).
fn element_attributes(kind: &str, props: &[(usize, &str, Scalar)]) -> Vec<(MeshAttribute, Vec<(usize, Scalar)>)> {
    let names: Vec<&str> = props.iter().map(|p| p.1).collect();
    group_attributes(kind, &names)
        .into_iter()
        .map(|(name, idx)| {
            let fields = idx.iter().map(|&k| (props[k].0, props[k].2)).collect::<Vec<_>>();
            (MeshAttribute { name, dim: fields.len(), values: Vec::new() }, fields)
        })
        .collect()
}

/// Where a vertex property goes: 0..3 position, 3..6 normal, 6..8 texture coordinate.
fn vertex_slot(name: &str) -> Option<usize> {
    Some(match name {
        "x" => 0,
        "y" => 1,
        "z" => 2,
        "nx" => 3,
        "ny" => 4,
        "nz" => 5,
        "u" | "s" | "texture_u" | "texture_s" => 6,
        "v" | "t" | "texture_v" | "texture_t" => 7,
        _ => return None,
    })
}

fn read_ply_body(r: &mut Reader, elements: &[Element], body_len: usize) -> Result<MeshData, String> {
    let mut out = MeshData::default();
    let mut has_vertices = false;
    let mut has_faces = false;
    for el in elements {
        // Each element instance needs at least one byte (binary) or one token (ASCII):
        // reject absurd counts before reserving memory.
        let min_size: usize = el
            .properties
            .iter()
            .map(|p| match p {
                Property::Scalar { ty, .. } => ty.size(),
                Property::List { count, .. } => count.size(),
            })
            .sum::<usize>()
            .max(1);
        let fits = match r {
            Reader::Ascii { .. } => el.count.checked_mul(el.properties.len().max(1)).is_some_and(|n| n <= body_len),
            Reader::Binary { .. } => el.count.checked_mul(min_size).is_some_and(|n| n <= body_len),
        };
        if !fits && el.count > 0 && !el.properties.is_empty() {
            return Err(format!("element '{}' declares {} entries, more than the file holds", el.name, el.count));
        }
        match el.name.as_str() {
            "vertex" if !has_vertices => {
                has_vertices = true;
                read_vertices(r, el, &mut out)?;
            }
            "face" if !has_faces => {
                has_faces = true;
                read_faces(r, el, &mut out)?;
            }
            _ => skip_element(r, el)?,
        }
    }
    if !has_vertices {
        return Err("no 'vertex' element".into());
    }
    Ok(out)
}

fn read_vertices(r: &mut Reader, el: &Element, out: &mut MeshData) -> Result<(), String> {
    let mut slots = Vec::with_capacity(el.properties.len());
    let mut seen = [false; 8];
    for p in &el.properties {
        match p {
            Property::Scalar { name, ty } => {
                let s = vertex_slot(name);
                if let Some(s) = s {
                    seen[s] = true;
                }
                slots.push((s, *ty));
            }
            Property::List { name, .. } => return Err(format!("unsupported list property '{name}' in 'vertex'")),
        }
    }
    if !(seen[0] && seen[1] && seen[2]) {
        return Err("'vertex' needs x, y and z properties".into());
    }
    let has_n = seen[3] && seen[4] && seen[5];
    let has_uv = seen[6] && seen[7];
    out.positions.reserve(el.count);
    if has_n {
        out.normals.reserve(el.count);
    }
    if has_uv {
        out.uvs.reserve(el.count);
    }
    let others: Vec<(usize, &str, Scalar)> = el
        .properties
        .iter()
        .enumerate()
        .filter_map(|(i, p)| match (p, slots[i].0) {
            (Property::Scalar { name, ty }, None) => Some((i, name.as_str(), *ty)),
            _ => None,
        })
        .collect();
    let mut attributes = element_attributes("vertex_", &others);
    let mut values = vec![0.0f64; el.properties.len()];
    let mut v = [0.0f64; 8];
    for _ in 0..el.count {
        for (k, &(slot, ty)) in slots.iter().enumerate() {
            let x = r.read(ty)?;
            values[k] = x;
            if let Some(s) = slot {
                v[s] = x;
            }
        }
        for (a, fields) in attributes.iter_mut() {
            a.values.extend(fields.iter().map(|&(k, ty)| attribute_value(values[k], ty)));
        }
        out.positions.push(Vec3::new(v[0] as f32, v[1] as f32, v[2] as f32));
        if has_n {
            out.normals.push(Vec3::new(v[3] as f32, v[4] as f32, v[5] as f32));
        }
        if has_uv {
            out.uvs.push(Vec2::new(v[6] as f32, v[7] as f32));
        }
    }
    out.attributes.extend(attributes.into_iter().map(|(a, _)| a));
    Ok(())
}

fn read_faces(r: &mut Reader, el: &Element, out: &mut MeshData) -> Result<(), String> {
    let target = el
        .properties
        .iter()
        .position(|p| matches!(p, Property::List { name, .. } if name == "vertex_indices" || name == "vertex_index"))
        .ok_or("'face' has no 'vertex_indices' list")?;
    if let Property::List { item, .. } = &el.properties[target] {
        if !item.is_integer() {
            return Err("'vertex_indices' must hold integers".into());
        }
    }
    out.indices.reserve(el.count);
    let others: Vec<(usize, &str, Scalar)> = el
        .properties
        .iter()
        .enumerate()
        .filter_map(|(i, p)| match p {
            Property::Scalar { name, ty } => Some((i, name.as_str(), *ty)),
            Property::List { .. } => None,
        })
        .collect();
    let mut attributes = element_attributes("face_", &others);
    let mut values = vec![0.0f64; el.properties.len()];
    let mut poly: Vec<u32> = Vec::with_capacity(16);
    for f in 0..el.count {
        let triangles_before = out.indices.len();
        for (i, p) in el.properties.iter().enumerate() {
            match p {
                Property::Scalar { ty, .. } => {
                    values[i] = r.read(*ty)?;
                }
                Property::List { count, item, .. } => {
                    let n = r.read(*count)?;
                    if n < 0.0 {
                        return Err(format!("face {f} has a negative vertex count"));
                    }
                    let n = n as usize;
                    if i == target {
                        poly.clear();
                        for _ in 0..n {
                            let idx = r.read(*item)?;
                            if idx < 0.0 {
                                return Err(format!("face {f} has a negative vertex index {idx}"));
                            }
                            poly.push(idx as u32);
                        }
                        if n < 3 {
                            out.skipped_faces += 1;
                        }
                        for k in 1..n.saturating_sub(1) {
                            out.indices.push([poly[0], poly[k], poly[k + 1]]);
                        }
                    } else {
                        for _ in 0..n {
                            r.read(*item)?;
                        }
                    }
                }
            }
        }
        for _ in triangles_before..out.indices.len() {
            for (a, fields) in attributes.iter_mut() {
                a.values.extend(fields.iter().map(|&(k, ty)| attribute_value(values[k], ty)));
            }
        }
    }
    out.attributes.extend(attributes.into_iter().map(|(a, _)| a));
    Ok(())
}

fn skip_element(r: &mut Reader, el: &Element) -> Result<(), String> {
    for _ in 0..el.count {
        for p in &el.properties {
            match p {
                Property::Scalar { ty, .. } => {
                    r.read(*ty)?;
                }
                Property::List { count, item, .. } => {
                    let n = r.read(*count)?;
                    if n < 0.0 {
                        return Err(format!("negative list length in element '{}'", el.name));
                    }
                    for _ in 0..n as usize {
                        r.read(*item)?;
                    }
                }
            }
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn p() -> &'static Path {
        Path::new("test.ply")
    }

    #[test]
    fn ascii_ply_with_quad_normals_and_uvs() {
        let text = "ply\nformat ascii 1.0\ncomment hi\nelement vertex 4\nproperty float x\nproperty float y\nproperty float z\n\
                    property float nx\nproperty float ny\nproperty float nz\nproperty float s\nproperty float t\n\
                    element face 1\nproperty list uchar int vertex_indices\nend_header\n\
                    0 0 0 0 0 1 0 0\n1 0 0 0 0 1 1 0\n1 1 0 0 0 1 1 1\n0 1 0 0 0 1 0 1\n4 0 1 2 3\n";
        let m = parse_ply(text.as_bytes(), p()).unwrap();
        assert_eq!(m.positions.len(), 4);
        assert_eq!(m.normals.len(), 4);
        assert_eq!(m.uvs[2], Vec2::new(1.0, 1.0));
        assert_eq!(m.indices, vec![[0, 1, 2], [0, 2, 3]]);
    }

    fn binary(big_endian: bool) -> Vec<u8> {
        let mut b = format!(
            "ply\r\nformat binary_{}_endian 1.0\r\nelement vertex 3\r\nproperty double x\r\nproperty double y\r\nproperty double z\r\n\
             property uchar red\r\nelement face 1\r\nproperty uchar flags\r\nproperty list uchar uint vertex_index\r\nend_header\r\n",
            if big_endian { "big" } else { "little" }
        )
        .into_bytes();
        for v in [[0.0f64, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 2.0, 0.0]] {
            for x in v {
                b.extend_from_slice(&if big_endian { x.to_be_bytes() } else { x.to_le_bytes() });
            }
            b.push(255);
        }
        b.push(7);
        b.push(3);
        for i in [0u32, 1, 2] {
            b.extend_from_slice(&if big_endian { i.to_be_bytes() } else { i.to_le_bytes() });
        }
        b
    }

    #[test]
    fn binary_ply_both_endians() {
        for be in [false, true] {
            let m = parse_ply(&binary(be), p()).unwrap();
            assert_eq!(m.positions[2], Vec3::new(0.0, 2.0, 0.0), "big endian: {be}");
            assert_eq!(m.indices, vec![[0, 1, 2]]);
            assert!(m.normals.is_empty() && m.uvs.is_empty());
        }
    }

    /// Attribute names, grouping and values as Mitsuba 3.9.1's `ply` plugin reads this file
    /// (`mi.load_dict({'type': 'ply', ...}).attribute_buffer(name)`).
    #[test]
    fn ply_attributes_are_grouped_and_read_as_mitsuba() {
        let text = "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\n\
            property uchar red\nproperty uchar green\nproperty uchar blue\nproperty ushort temp_0\nproperty char c_x\n\
            element face 2\nproperty list uchar int vertex_indices\nproperty uchar quality_x\nproperty uchar quality_y\n\
            property uchar quality_z\nproperty float w_1\nproperty float uv_0\nproperty float uv_1\nend_header\n\
            0 0 0 255 128 0 65535 100\n1 0 0 10 20 30 0 0\n0 1 0 0 0 255 32768 -127\n\
            3 0 1 2 51 102 204 0.25 7 8\n4 0 1 2 0 1 2 3 0.5 7 8\n";
        let m = parse_ply(text.as_bytes(), p()).unwrap();
        let names: Vec<&str> = m.attributes.iter().map(|a| a.name.as_str()).collect();
        // uv_0 uv_1 has two components: ignored, as Mitsuba does.
        assert_eq!(names, ["vertex_color", "vertex_temp", "vertex_c", "face_quality", "face_w"]);
        let get = |n: &str| &m.attributes.iter().find(|a| a.name == n).unwrap().values;
        assert_eq!(get("vertex_color"), &[255., 128., 0., 10., 20., 30., 0., 0., 255.]);
        let t = get("vertex_temp");
        assert!((t[0] - 1.0).abs() < 1e-6 && t[1] == 0.0 && (t[2] - 0.214_048).abs() < 1e-5, "{t:?}");
        assert!((get("vertex_c")[0] - 0.582_693).abs() < 1e-5, "{:?}", get("vertex_c"));
        // The quad is two triangles, each with the quad's attributes.
        assert_eq!(get("face_quality"), &[51., 102., 204., 1., 2., 3., 1., 2., 3.]);
        assert_eq!(get("face_w"), &[0.25, 0.5, 0.5]);
        assert_eq!(group_attributes("vertex_", &["n_r", "n_g", "n_b", "q_0", "q_1", "q_2", "q_3"]).len(), 1);
        assert_eq!(group_attributes("vertex_", &["n_r", "n_g", "n_b"])[0].0, "vertex_n_color");
    }

    #[test]
    fn malformed_ply_is_an_error_not_a_panic() {
        let good = binary(false);
        for cut in [0, 3, 40, good.len() - 1] {
            assert!(parse_ply(&good[..cut], p()).is_err(), "truncated at {cut}");
        }
        let huge = "ply\nformat binary_little_endian 1.0\nelement vertex 999999999999\nproperty float x\nproperty float y\nproperty float z\nend_header\n";
        assert!(parse_ply(huge.as_bytes(), p()).unwrap_err().message.contains("more than the file holds"));
        let neg = "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n0 0 0\n1 0 0\n0 1 0\n3 0 -1 2\n";
        assert!(parse_ply(neg.as_bytes(), p()).unwrap_err().message.contains("negative"));
        let bad_tok = "ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nproperty float y\nproperty float z\nend_header\n0 zero 0\n";
        assert!(parse_ply(bad_tok.as_bytes(), p()).unwrap_err().message.contains("'zero'"));
        assert!(parse_ply(b"PLY\n", p()).is_err());
    }

    #[test]
    fn obj_quads_are_triangulated_and_v_flipped() {
        let text =
            "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nvt 0 0\nvt 1 0\nvt 1 1\nvt 0 1\nvn 0 0 1\nf 1/1/1 2/2/1 3/3/1 4/4/1\n";
        let m = parse_obj(&mut text.as_bytes(), Path::new("t.obj"), true).unwrap();
        assert_eq!(m.indices.len(), 2);
        assert_eq!(m.positions.len(), 4);
        assert_eq!(m.normals.len(), 4);
        assert_eq!(m.uvs[0], Vec2::new(0.0, 1.0));
        let bad = "v 0 0 0\nf 1 2 3\n";
        assert!(parse_obj(&mut bad.as_bytes(), Path::new("t.obj"), true).is_err());
    }
}
