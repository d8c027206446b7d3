//! KITTI-360's annotated point windows: binary little-endian PLY files with one `vertex`
//! element. The header's `property <type> <name>` lines give each field's offset; the fields
//! read are found by name (`x`, `y`, `z`, `semantic`, `instance`, and `timestamp` when present),
//! so the static and dynamic windows' property lists need not be known in advance.

use crate::labels::Label;
use crate::{Error, Result};
use std::io::{BufRead, BufReader, Read};
use std::path::Path;

/// The most bytes a PLY header may take; a file without `end_header` in them is refused.
const MAX_HEADER_BYTES: u64 = 1 << 16;

/// Vertices read at a time.
const CHUNK_VERTICES: usize = 1 << 14;

/// KITTI-360 instance ids are `semantic * 1000 + local id`.
const INSTANCES_PER_CLASS: i64 = 1000;

/// The annotated points of one window, in world coordinates.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct PlyWindow {
    /// Point coordinates in metres, in the world frame.
    pub xyz: Vec<[f32; 3]>,
    /// One label per point: the KITTI-360 semantic id and the local instance id (see
    /// [`kitti360_label`]).
    pub labels: Vec<Label>,
    /// The frame each point was seen in, when the file has a `timestamp` property (dynamic
    /// windows do).
    pub timestamps: Option<Vec<i64>>,
}

/// The label of a KITTI-360 point: its semantic id and the local instance id
/// `instance - semantic * 1000`. A semantic id outside `0..=65535` (KITTI-360's license plate
/// is `-1`) is read as 0, unlabelled; an instance id that is not `semantic * 1000` plus a
/// local id in `0..1000` is read as 0, no instance.
///
/// ```
/// use semgraph::kitti360::kitti360_label;
/// assert_eq!(kitti360_label(26, 26_003), semgraph::Label::new(26, 3));
/// assert_eq!(kitti360_label(-1, 5), semgraph::Label::new(0, 0));
/// ```
pub fn kitti360_label(semantic: i64, instance: i64) -> Label {
    let Ok(class) = u16::try_from(semantic) else {
        return Label::default();
    };
    let local = instance - semantic * INSTANCES_PER_CLASS;
    let local = if (0..INSTANCES_PER_CLASS).contains(&local) {
        local as u16
    } else {
        0
    };
    Label::new(class, local)
}

/// A scalar property type.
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
    /// The type of a PLY type name, with its sized aliases (`uchar` or `uint8`, ...).
    fn parse(name: &str) -> Option<Scalar> {
        Some(match name {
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

    /// Bytes of one value.
    fn size(self) -> usize {
        match self {
            Scalar::I8 | Scalar::U8 => 1,
            Scalar::I16 | Scalar::U16 => 2,
            Scalar::I32 | Scalar::U32 | Scalar::F32 => 4,
            Scalar::F64 => 8,
        }
    }

    /// Decodes a little-endian value at the start of `b` (which holds at least `size()`
    /// bytes).
    fn decode(self, b: &[u8]) -> f64 {
        match self {
            Scalar::I8 => f64::from(b[0] as i8),
            Scalar::U8 => f64::from(b[0]),
            Scalar::I16 => f64::from(i16::from_le_bytes([b[0], b[1]])),
            Scalar::U16 => f64::from(u16::from_le_bytes([b[0], b[1]])),
            Scalar::I32 => f64::from(i32::from_le_bytes([b[0], b[1], b[2], b[3]])),
            Scalar::U32 => f64::from(u32::from_le_bytes([b[0], b[1], b[2], b[3]])),
            Scalar::F32 => f64::from(f32::from_le_bytes([b[0], b[1], b[2], b[3]])),
            Scalar::F64 => f64::from_le_bytes([b[0], b[1], b[2], b[3], b[4], b[5], b[6], b[7]]),
        }
    }
}

/// One property of the vertex element: its type and byte offset in a vertex record.
#[derive(Clone, Copy, Debug)]
struct Field {
    kind: Scalar,
    offset: usize,
}

impl Field {
    /// The value of this field in a vertex record.
    fn read(self, record: &[u8]) -> f64 {
        self.kind.decode(&record[self.offset..])
    }
}

/// What the header says about the vertex records.
#[derive(Debug)]
struct Header {
    /// Bytes of the header, `end_header` line included.
    len: u64,
    /// Number of vertices.
    vertices: u64,
    /// Bytes of one vertex record.
    stride: usize,
    /// The properties by name, in file order.
    properties: Vec<(String, Field)>,
}

impl Header {
    /// The property called `name`.
    fn field(&self, name: &str) -> Option<Field> {
        self.properties
            .iter()
            .find(|(n, _)| n == name)
            .map(|&(_, f)| f)
    }

    /// The property called `name`, which the reader needs.
    fn needed(&self, path: &Path, name: &str) -> Result<Field> {
        self.field(name).ok_or_else(|| {
            Error::parse(
                path,
                0,
                format!("the vertex element has no `{name}` property"),
            )
        })
    }
}

/// Reads the header up to and including `end_header`.
fn read_header(path: &Path, reader: &mut impl BufRead) -> Result<Header> {
    let mut header = Header {
        len: 0,
        vertices: 0,
        stride: 0,
        properties: Vec::new(),
    };
    let mut seen_vertex = false;
    let mut line = Vec::new();
    let mut line_no = 0;
    loop {
        line_no += 1;
        line.clear();
        let n = reader
            .by_ref()
            .take(MAX_HEADER_BYTES - header.len)
            .read_until(b'\n', &mut line)
            .map_err(|e| Error::io(path, e))?;
        header.len += n as u64;
        if n == 0 || line.last() != Some(&b'\n') {
            return Err(Error::parse(
                path,
                line_no,
                format!(
                    "the header has no `end_header` line in its first {MAX_HEADER_BYTES} bytes"
                ),
            ));
        }
        let text = std::str::from_utf8(&line)
            .map_err(|_| Error::parse(path, line_no, "a header line that is not text"))?;
        let words: Vec<&str> = text.split_whitespace().collect();
        let bad = |reason: String| Err(Error::parse(path, line_no, reason));
        match (line_no, words.as_slice()) {
            (1, ["ply"]) => {}
            (1, _) => return bad("not a PLY file: the first line is not `ply`".into()),
            (2, ["format", "binary_little_endian", "1.0"]) => {}
            (2, ["format", format, ..]) => {
                return bad(format!(
                    "format `{format}`: only `binary_little_endian 1.0` is read"
                ));
            }
            (2, _) => return bad("the second line is not `format ...`".into()),
            (_, ["comment" | "obj_info", ..]) => {}
            (_, ["element", "vertex", count]) if !seen_vertex => {
                let Ok(vertices) = count.parse() else {
                    return bad(format!("`{count}` is not a vertex count"));
                };
                header.vertices = vertices;
                seen_vertex = true;
            }
            (_, ["element", name, ..]) => {
                return bad(format!(
                    "element `{name}`: only one `vertex` element is read"
                ));
            }
            (_, ["property", "list", ..]) => {
                return bad("a list property: only scalar properties are read".into());
            }
            (_, ["property", kind, name]) if seen_vertex => {
                let Some(kind) = Scalar::parse(kind) else {
                    return bad(format!("property `{name}` has an unknown type `{kind}`"));
                };
                if header.field(name).is_some() {
                    return bad(format!("property `{name}` appears twice"));
                }
                let field = Field {
                    kind,
                    offset: header.stride,
                };
                header.stride += kind.size();
                header.properties.push(((*name).to_string(), field));
            }
            (_, ["end_header"]) if seen_vertex => return Ok(header),
            (_, ["end_header"]) => return bad("no `element vertex` line".into()),
            _ => return bad(format!("unexpected header line `{}`", text.trim_end())),
        }
    }
}

/// Reads a KITTI-360 PLY window (see the module documentation). Extra bytes after the vertex
/// records are ignored.
///
/// # Errors
/// [`Error::Io`] or [`Error::NotAFile`]; [`Error::Parse`] naming the file and header line
/// for a header that is not a binary little-endian PLY header with one `vertex` element of
/// scalar properties ended by `end_header`, or lacks a needed property (line 0);
/// [`Error::Truncated`] when the file is shorter than its vertices; [`Error::Invalid`]
/// naming the file for a vertex with a non-finite coordinate.
pub fn read_ply_window(path: &Path) -> Result<PlyWindow> {
    let file = crate::io::open_regular(path)?;
    let len = file.metadata().map_err(|e| Error::io(path, e))?.len();
    let mut reader = BufReader::new(file);
    let header = read_header(path, &mut reader)?;
    let field = |name| header.needed(path, name);
    let (x, y, z) = (field("x")?, field("y")?, field("z")?);
    let (semantic, instance) = (field("semantic")?, field("instance")?);
    let timestamp = header.field("timestamp");
    let needed = (header.stride as u64)
        .checked_mul(header.vertices)
        .and_then(|body| body.checked_add(header.len))
        .unwrap_or(u64::MAX);
    if needed > len {
        return Err(Error::Truncated {
            path: path.into(),
            len,
            needed,
        });
    }
    let vertices = header.vertices as usize; // at most the file's size
    let mut window = PlyWindow {
        xyz: Vec::with_capacity(vertices),
        labels: Vec::with_capacity(vertices),
        timestamps: timestamp.map(|_| Vec::with_capacity(vertices)),
    };
    let mut chunk = vec![0u8; CHUNK_VERTICES.min(vertices) * header.stride];
    while window.xyz.len() < vertices {
        let n = CHUNK_VERTICES.min(vertices - window.xyz.len());
        let bytes = &mut chunk[..n * header.stride];
        reader.read_exact(bytes).map_err(|e| Error::io(path, e))?;
        for record in bytes.chunks_exact(header.stride) {
            let p = [x, y, z].map(|f| f.read(record) as f32);
            if !crate::math::is_finite_point(&p) {
                return Err(Error::invalid(
                    path.display().to_string(),
                    format!("vertex {} has a non-finite coordinate", window.xyz.len()),
                ));
            }
            window.xyz.push(p);
            window.labels.push(kitti360_label(
                semantic.read(record) as i64,
                instance.read(record) as i64,
            ));
            if let (Some(stamps), Some(f)) = (window.timestamps.as_mut(), timestamp) {
                stamps.push(f.read(record) as i64);
            }
        }
    }
    Ok(window)
}

/// Writes a window as a binary little-endian PLY file with KITTI-360's static property list
/// (`x y z red green blue semantic instance visible confidence`), plus `timestamp` before
/// `confidence` when the window has timestamps, as the dynamic windows do. Colours are 0,
/// `visible` 1 and `confidence` 1; `instance` is written as `semantic * 1000 + local id`.
/// For tests and synthetic drives.
///
/// # Errors
/// [`Error::Io`] naming the file; [`Error::Invalid`] when the arrays differ in length.
pub fn write_ply_window(path: &Path, window: &PlyWindow) -> Result<()> {
    let n = window.xyz.len();
    if window.labels.len() != n || window.timestamps.as_ref().is_some_and(|t| t.len() != n) {
        return Err(Error::invalid(
            path.display().to_string(),
            "points, labels and timestamps differ in length",
        ));
    }
    let stamp_line = if window.timestamps.is_some() {
        "property int timestamp\n"
    } else {
        ""
    };
    let mut bytes = format!(
        "ply\nformat binary_little_endian 1.0\ncomment written by semgraph\nelement vertex {n}\n\
         property float x\nproperty float y\nproperty float z\nproperty uchar red\n\
         property uchar green\nproperty uchar blue\nproperty int semantic\n\
         property int instance\nproperty uchar visible\n{stamp_line}property float confidence\n\
         end_header\n"
    )
    .into_bytes();
    for (i, (p, label)) in window.xyz.iter().zip(&window.labels).enumerate() {
        for v in p {
            bytes.extend_from_slice(&v.to_le_bytes());
        }
        bytes.extend_from_slice(&[0, 0, 0]);
        let semantic = i32::from(label.semantic());
        let instance = semantic * INSTANCES_PER_CLASS as i32 + i32::from(label.instance());
        bytes.extend_from_slice(&semantic.to_le_bytes());
        bytes.extend_from_slice(&instance.to_le_bytes());
        bytes.push(1);
        if let Some(stamps) = &window.timestamps {
            let stamp = i32::try_from(stamps[i]).map_err(|_| {
                Error::invalid(
                    path.display().to_string(),
                    format!("timestamp {} does not fit an `int`", stamps[i]),
                )
            })?;
            bytes.extend_from_slice(&stamp.to_le_bytes());
        }
        bytes.extend_from_slice(&1f32.to_le_bytes());
    }
    crate::io::write_atomic(path, &bytes)
}
