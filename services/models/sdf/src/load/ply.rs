//! PLY files, ASCII and binary (either byte order): a vertex element with `x`, `y`, `z` and,
//! for meshes, a face element with a `vertex_indices` list (polygons are split into fans).

use super::{Input, ParseError, header_line};
use crate::mesh::TriangleMesh;

#[derive(Debug, Clone, Copy, PartialEq)]
enum Format {
    Ascii,
    LittleEndian,
    BigEndian,
}

#[derive(Debug, Clone, Copy)]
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

    fn size(self) -> usize {
        match self {
            Scalar::I8 | Scalar::U8 => 1,
            Scalar::I16 | Scalar::U16 => 2,
            Scalar::I32 | Scalar::U32 | Scalar::F32 => 4,
            Scalar::F64 => 8,
        }
    }

    fn decode(self, b: &[u8], format: Format) -> f64 {
        macro_rules! num {
            ($t:ty, $n:expr) => {{
                let a: [u8; $n] = b[..$n].try_into().unwrap();
                (if format == Format::BigEndian {
                    <$t>::from_be_bytes(a)
                } else {
                    <$t>::from_le_bytes(a)
                }) as f64
            }};
        }
        match self {
            Scalar::I8 => b[0] as i8 as f64,
            Scalar::U8 => b[0] as f64,
            Scalar::I16 => num!(i16, 2),
            Scalar::U16 => num!(u16, 2),
            Scalar::I32 => num!(i32, 4),
            Scalar::U32 => num!(u32, 4),
            Scalar::F32 => num!(f32, 4),
            Scalar::F64 => num!(f64, 8),
        }
    }
}

#[derive(Debug)]
struct Property {
    name: String,
    /// `Some(count type)` for a list property.
    list: Option<Scalar>,
    value: Scalar,
}

#[derive(Debug)]
struct Element {
    name: String,
    count: usize,
    properties: Vec<Property>,
}

/// Reads values one at a time from the body, in the file's format.
struct Reader<'a> {
    format: Format,
    bytes: &'a [u8],
    at: usize,
    /// ASCII: the tokens of the body with their line numbers.
    tokens: Vec<(&'a str, usize)>,
}

impl Reader<'_> {
    /// The next value; `what` names it, and is only formatted for an error.
    fn next(&mut self, scalar: Scalar, what: &dyn Fn() -> String) -> Result<f64, ParseError> {
        if self.format == Format::Ascii {
            let (token, line) = *self
                .tokens
                .get(self.at)
                .ok_or_else(|| ParseError::new(format!("the file ends before {}", what())))?;
            self.at += 1;
            return token.parse().map_err(|_| {
                ParseError::at(line, format!("{}: '{token}' is not a number", what()))
            });
        }
        let b = self
            .bytes
            .get(self.at..self.at + scalar.size())
            .ok_or_else(|| ParseError::new(format!("the file ends before {}", what())))?;
        self.at += scalar.size();
        Ok(scalar.decode(b, self.format))
    }

    /// Values (ASCII tokens or bytes) not read yet: an upper bound on the elements left.
    fn remaining(&self) -> usize {
        match self.format {
            Format::Ascii => self.tokens.len().saturating_sub(self.at),
            _ => self.bytes.len().saturating_sub(self.at),
        }
    }
}

pub fn parse(bytes: &[u8]) -> Result<Input, ParseError> {
    let (format, elements, body_start, header_lines) = parse_header(bytes)?;
    let mut reader = body_reader(format, &bytes[body_start..], header_lines)?;
    let mut vertices: Vec<[f64; 3]> = Vec::new();
    let mut triangles: Vec<[u32; 3]> = Vec::new();
    let mut has_faces = false;
    for element in &elements {
        let is_vertex = element.name == "vertex";
        let is_face = element.name == "face";
        let xyz = ["x", "y", "z"].map(|n| element.properties.iter().position(|p| p.name == n));
        if is_vertex && xyz.iter().any(Option::is_none) {
            return Err(ParseError::new("the vertex element lacks x, y or z"));
        }
        has_faces |= is_face && element.count > 0;
        if element.properties.is_empty() {
            continue; // Holds no data, however many it counts.
        }
        // Every element takes at least one value: a count beyond what is left is a lie.
        if element.count > reader.remaining() {
            return Err(ParseError::new(format!(
                "element {} counts {}, more than the file holds",
                element.name, element.count
            )));
        }
        for index in 0..element.count {
            let mut p = [0.0; 3];
            for (k, property) in element.properties.iter().enumerate() {
                let what = || format!("{} {index} property '{}'", element.name, property.name);
                match property.list {
                    None => {
                        let v = reader.next(property.value, &what)?;
                        if let Some(axis) = xyz.iter().position(|&a| a == Some(k)) {
                            p[axis] = v;
                        }
                    }
                    Some(count_type) => {
                        let polygon = read_list(&mut reader, count_type, property.value, &what)?;
                        let is_indices =
                            matches!(property.name.as_str(), "vertex_indices" | "vertex_index");
                        if is_face && is_indices {
                            push_fan(&polygon, &mut triangles).map_err(|e| {
                                ParseError::new(format!("{}: {}", what(), e.message))
                            })?;
                        }
                    }
                }
            }
            if is_vertex {
                vertices.push(p);
            }
        }
    }
    if has_faces {
        let mesh =
            TriangleMesh::new(vertices, triangles).map_err(|e| ParseError::new(e.to_string()))?;
        Ok(Input::Mesh(mesh))
    } else {
        Ok(Input::Cloud(vertices.into_iter().collect()))
    }
}

/// The reader of the body after the header's `header_lines` lines: in an ASCII file, of its
/// tokens, each with its line number for errors.
fn body_reader(format: Format, body: &[u8], header_lines: usize) -> Result<Reader<'_>, ParseError> {
    let mut reader = Reader {
        format,
        bytes: body,
        at: 0,
        tokens: Vec::new(),
    };
    if format == Format::Ascii {
        let text =
            std::str::from_utf8(body).map_err(|_| ParseError::new("ascii data is not text"))?;
        reader.tokens = text
            .lines()
            .enumerate()
            .flat_map(|(k, line)| {
                line.split_whitespace()
                    .map(move |t| (t, header_lines + 1 + k))
            })
            .collect();
    }
    Ok(reader)
}

/// The entries of a list property: its count as `count_type`, then that many `value`s.
fn read_list(
    reader: &mut Reader,
    count_type: Scalar,
    value: Scalar,
    what: &dyn Fn() -> String,
) -> Result<Vec<f64>, ParseError> {
    let n = reader.next(count_type, what)?;
    if !(0.0..=1e6).contains(&n) {
        return Err(ParseError::new(format!("{}: list of {n} entries", what())));
    }
    let mut entries = Vec::with_capacity(n as usize);
    for _ in 0..n as usize {
        entries.push(reader.next(value, what)?);
    }
    Ok(entries)
}

/// Splits a face into a fan of triangles. Its errors carry no line: the caller names the face.
fn push_fan(polygon: &[f64], triangles: &mut Vec<[u32; 3]>) -> Result<(), ParseError> {
    if polygon.len() < 3 {
        return Err(ParseError::new(format!(
            "a face of {} vertices",
            polygon.len()
        )));
    }
    let index = |v: f64| -> Result<u32, ParseError> {
        if v >= 0.0 && v <= u32::MAX as f64 && v.fract() == 0.0 {
            Ok(v as u32)
        } else {
            Err(ParseError::new(format!("vertex index {v} is invalid")))
        }
    };
    let first = index(polygon[0])?;
    for pair in polygon[1..].windows(2) {
        triangles.push([first, index(pair[0])?, index(pair[1])?]);
    }
    Ok(())
}

type Header = (Format, Vec<Element>, usize, usize);

fn parse_header(bytes: &[u8]) -> Result<Header, ParseError> {
    if bytes.is_empty() {
        return Err(ParseError::new("the file is empty"));
    }
    let mut format = None;
    let mut elements: Vec<Element> = Vec::new();
    let mut at = 0;
    let mut line_number = 0;
    while let Some((next, line)) = header_line(bytes, at, line_number + 1)? {
        line_number += 1;
        at = next;
        let words: Vec<&str> = line.split_whitespace().collect();
        let bad = |m: String| ParseError::at(line_number, m);
        if line_number == 1 {
            if line != "ply" {
                return Err(bad("not a PLY file: the first line must be 'ply'".into()));
            }
            continue;
        }
        match words.as_slice() {
            [] | ["comment", ..] | ["obj_info", ..] => {}
            ["format", kind, _version] => {
                format = Some(match *kind {
                    "ascii" => Format::Ascii,
                    "binary_little_endian" => Format::LittleEndian,
                    "binary_big_endian" => Format::BigEndian,
                    other => return Err(bad(format!("format '{other}' is unknown"))),
                })
            }
            ["element", name, count] => elements.push(Element {
                name: name.to_string(),
                count: count
                    .parse()
                    .map_err(|_| bad(format!("element count '{count}' is not a count")))?,
                properties: Vec::new(),
            }),
            ["property", rest @ ..] => {
                let element = elements
                    .last_mut()
                    .ok_or_else(|| bad("a property before any element".into()))?;
                let scalar = |name: &str| {
                    Scalar::parse(name).ok_or_else(|| bad(format!("type '{name}' is unknown")))
                };
                let property = match rest {
                    ["list", count, value, name] => Property {
                        name: name.to_string(),
                        list: Some(scalar(count)?),
                        value: scalar(value)?,
                    },
                    [value, name] => Property {
                        name: name.to_string(),
                        list: None,
                        value: scalar(value)?,
                    },
                    _ => return Err(bad(format!("malformed property line '{line}'"))),
                };
                element.properties.push(property);
            }
            ["end_header"] => {
                let format = format.ok_or_else(|| bad("end_header before any format".into()))?;
                return Ok((format, elements, at, line_number));
            }
            _ => return Err(bad(format!("unexpected header line '{line}'"))),
        }
    }
    Err(ParseError::new("the header has no end_header line"))
}
