//! PCD point clouds as PCL writes them: `ascii`, `binary` and `binary_compressed` (LZF).

use super::{ParseError, header_line};
use crate::mesh::Cloud;

/// One field of a PCD record, as its header declares it.
#[derive(Debug, Clone)]
struct Field {
    name: String,
    size: usize,
    kind: u8,
    count: usize,
}

impl Field {
    fn bytes(&self) -> usize {
        self.size * self.count
    }

    /// Decodes the first element of this field from its little-endian bytes.
    fn decode(&self, bytes: &[u8]) -> f64 {
        let array = |n: usize| -> [u8; 8] {
            let mut a = [0; 8];
            a[..n].copy_from_slice(&bytes[..n]);
            a
        };
        match (self.kind, self.size) {
            (b'F', 4) => f32::from_le_bytes([bytes[0], bytes[1], bytes[2], bytes[3]]) as f64,
            (b'F', 8) => f64::from_le_bytes(array(8)),
            (b'I', n) => {
                let shift = 64 - 8 * n as u32;
                ((i64::from_le_bytes(array(n)) << shift) >> shift) as f64
            }
            (_, n) => u64::from_le_bytes(array(n)) as f64,
        }
    }
}

/// Bounds that keep every size computed from a header far from overflow: a field of at
/// most 4096 values of 8 bytes, at most 2³² points.
const MAX_COUNT: usize = 4096;
const MAX_POINTS: usize = u32::MAX as usize;

struct Header {
    fields: Vec<Field>,
    points: usize,
    data: String,
    /// Line number of the DATA line; the data starts after it.
    data_line: usize,
}

/// Where each of a run of consecutive blocks of the given sizes starts.
fn starts(sizes: impl Iterator<Item = usize>) -> Vec<usize> {
    sizes
        .scan(0, |at, size| {
            let start = *at;
            *at += size;
            Some(start)
        })
        .collect()
}

/// Parses a whole PCD file.
pub fn parse(bytes: &[u8]) -> Result<Cloud, ParseError> {
    let (header, body) = parse_header(bytes)?;
    let mut xyz = [0; 3];
    for (axis, name) in ["x", "y", "z"].iter().enumerate() {
        xyz[axis] = header
            .fields
            .iter()
            .position(|f| f.name == *name)
            .ok_or_else(|| ParseError::new(format!("FIELDS has no '{name}'")))?;
    }
    let [x, y, z] = xyz;
    let raw = match header.data.as_str() {
        "ascii" => return parse_ascii(&header, body, [x, y, z]),
        "binary" => body,
        "binary_compressed" => return parse_compressed(&header, body, [x, y, z]),
        other => {
            return Err(ParseError::at(
                header.data_line,
                format!("DATA '{other}': expected ascii, binary or binary_compressed"),
            ));
        }
    };
    let record: usize = header.fields.iter().map(Field::bytes).sum();
    let need = record
        .checked_mul(header.points)
        .ok_or_else(|| ParseError::new("POINTS times the record size overflows"))?;
    if raw.len() < need {
        return Err(ParseError::new(format!(
            "the data holds {} bytes, {} points of {record} bytes need {need}",
            raw.len(),
            header.points
        )));
    }
    let offsets = starts(header.fields.iter().map(Field::bytes));
    let mut cloud = Cloud::default();
    for i in 0..header.points {
        let rec = &raw[i * record..(i + 1) * record];
        let p = [x, y, z].map(|f| header.fields[f].decode(&rec[offsets[f]..]));
        cloud.push(p);
    }
    Ok(cloud)
}

fn parse_header(bytes: &[u8]) -> Result<(Header, &[u8]), ParseError> {
    let mut fields: Vec<Field> = Vec::new();
    let mut sizes: Option<Vec<usize>> = None;
    let mut kinds: Option<Vec<u8>> = None;
    let mut counts: Option<Vec<usize>> = None;
    let mut points = None;
    let mut width_height = (None, None);
    let mut at = 0;
    let mut line_number = 0;
    while let Some((next, line)) = header_line(bytes, at, line_number + 1)? {
        line_number += 1;
        at = next;
        if line.is_empty() || line.starts_with('#') {
            continue;
        }
        let mut words = line.split_whitespace();
        let key = words.next().unwrap_or_default();
        let values: Vec<&str> = words.collect();
        let numbers = |what: &str| -> Result<Vec<usize>, ParseError> {
            values
                .iter()
                .map(|v| {
                    v.parse().map_err(|_| {
                        ParseError::at(line_number, format!("{what} '{v}' is not a count"))
                    })
                })
                .collect()
        };
        match key {
            "VERSION" | "VIEWPOINT" => {}
            "FIELDS" => fields = named_fields(&values),
            "SIZE" => sizes = Some(numbers("SIZE")?),
            "TYPE" => kinds = Some(field_kinds(&values, line_number)?),
            "COUNT" => counts = Some(numbers("COUNT")?),
            "WIDTH" => width_height.0 = numbers("WIDTH")?.first().copied(),
            "HEIGHT" => width_height.1 = numbers("HEIGHT")?.first().copied(),
            "POINTS" => points = numbers("POINTS")?.first().copied(),
            "DATA" => {
                let data = values.first().copied().unwrap_or_default().to_string();
                let header = finish_header(fields, sizes, kinds, counts, points, width_height)
                    .map_err(|e| ParseError::at(line_number, e.message))?;
                let header = Header {
                    data,
                    data_line: line_number,
                    ..header
                };
                return Ok((header, &bytes[at..]));
            }
            other => {
                return Err(ParseError::at(
                    line_number,
                    format!("unknown header entry '{other}'"),
                ));
            }
        }
    }
    Err(ParseError::new(if bytes.is_empty() {
        "the file is empty".to_string()
    } else {
        "the header has no DATA line".to_string()
    }))
}

/// The fields FIELDS names, as 4-byte floats of one value until SIZE, TYPE and COUNT say
/// otherwise.
fn named_fields(names: &[&str]) -> Vec<Field> {
    names
        .iter()
        .map(|name| Field {
            name: name.to_string(),
            size: 4,
            kind: b'F',
            count: 1,
        })
        .collect()
}

/// The fields' kinds from the TYPE entry on line `line_number`: `F`, `I` or `U`.
fn field_kinds(values: &[&str], line_number: usize) -> Result<Vec<u8>, ParseError> {
    values
        .iter()
        .map(|v| match *v {
            "F" | "I" | "U" => Ok(v.as_bytes()[0]),
            other => Err(ParseError::at(
                line_number,
                format!("TYPE '{other}': expected F, I or U"),
            )),
        })
        .collect()
}

/// The header the entries before DATA declare. Its errors carry no line: the caller puts
/// the DATA line's on them.
fn finish_header(
    mut fields: Vec<Field>,
    sizes: Option<Vec<usize>>,
    kinds: Option<Vec<u8>>,
    counts: Option<Vec<usize>>,
    points: Option<usize>,
    (width, height): (Option<usize>, Option<usize>),
) -> Result<Header, ParseError> {
    if fields.is_empty() {
        return Err(ParseError::new("the header declares no FIELDS"));
    }
    let n = fields.len();
    let check = |what: &str, len: usize| {
        if len == n {
            Ok(())
        } else {
            Err(ParseError::new(format!(
                "{what} lists {len} entries for {n} fields"
            )))
        }
    };
    let sizes = sizes.ok_or_else(|| ParseError::new("the header has no SIZE"))?;
    let kinds = kinds.ok_or_else(|| ParseError::new("the header has no TYPE"))?;
    check("SIZE", sizes.len())?;
    check("TYPE", kinds.len())?;
    let counts = counts.unwrap_or_else(|| vec![1; n]);
    check("COUNT", counts.len())?;
    for (i, field) in fields.iter_mut().enumerate() {
        field.size = sizes[i];
        field.kind = kinds[i];
        field.count = counts[i];
        let valid = match field.kind {
            b'F' => matches!(field.size, 4 | 8),
            _ => matches!(field.size, 1 | 2 | 4 | 8),
        };
        if !valid || field.count == 0 || field.count > MAX_COUNT {
            return Err(ParseError::new(format!(
                "field '{}': TYPE {} with SIZE {} and COUNT {} is not supported",
                field.name, field.kind as char, field.size, field.count
            )));
        }
    }
    let points = match (points, width, height) {
        (Some(p), _, _) => p,
        (None, Some(w), Some(h)) => w.saturating_mul(h),
        _ => {
            return Err(ParseError::new(
                "the header gives neither POINTS nor WIDTH and HEIGHT",
            ));
        }
    };
    if points > MAX_POINTS {
        return Err(ParseError::new(format!(
            "{points} points: more than the {MAX_POINTS} a scan may hold"
        )));
    }
    Ok(Header {
        fields,
        points,
        data: String::new(),
        data_line: 0,
    })
}

fn parse_ascii(header: &Header, body: &[u8], xyz: [usize; 3]) -> Result<Cloud, ParseError> {
    let text = std::str::from_utf8(body)
        .map_err(|_| ParseError::at(header.data_line + 1, "ascii data is not text"))?;
    // Element index of each field's first value within a row.
    let starts = starts(header.fields.iter().map(|f| f.count));
    let row_len: usize = header.fields.iter().map(|f| f.count).sum();
    let mut cloud = Cloud::default();
    let mut rows = 0;
    for (k, line) in text.lines().enumerate() {
        let line_number = header.data_line + 1 + k;
        let values: Vec<&str> = line.split_whitespace().collect();
        if values.is_empty() {
            continue;
        }
        if values.len() != row_len {
            return Err(ParseError::at(
                line_number,
                format!("{} values, the fields need {row_len}", values.len()),
            ));
        }
        let mut p = [0.0; 3];
        for (axis, &field) in xyz.iter().enumerate() {
            let v = values[starts[field]];
            // PCL writes invalid points as `nan`.
            p[axis] = v
                .parse::<f64>()
                .map_err(|_| ParseError::at(line_number, format!("'{v}' is not a number")))?;
        }
        cloud.push(p);
        rows += 1;
    }
    if rows != header.points {
        return Err(ParseError::new(format!(
            "the data has {rows} points, the header promises {}",
            header.points
        )));
    }
    Ok(cloud)
}

/// `binary_compressed`: two little-endian u32 sizes, then LZF data that decompresses to the
/// fields one after another (all of field 0, then all of field 1, ...); PCL leaves padding
/// fields (named `_`) out of these planes.
fn parse_compressed(header: &Header, body: &[u8], xyz: [usize; 3]) -> Result<Cloud, ParseError> {
    let word = |at: usize| -> Result<usize, ParseError> {
        body.get(at..at + 4)
            .map(|b| u32::from_le_bytes(b.try_into().unwrap()) as usize)
            .ok_or_else(|| ParseError::new("the compressed data's sizes are missing"))
    };
    let (packed_len, raw_len) = (word(0)?, word(4)?);
    let packed = body.get(8..8 + packed_len).ok_or_else(|| {
        ParseError::new(format!(
            "the header promises {packed_len} compressed bytes, the file holds {}",
            body.len().saturating_sub(8)
        ))
    })?;
    // Where each field's plane starts.
    let mut plane_start = vec![0; header.fields.len()];
    let mut planes = 0;
    for (i, field) in header.fields.iter().enumerate() {
        plane_start[i] = planes;
        if field.name != "_" {
            planes = field
                .bytes()
                .checked_mul(header.points)
                .and_then(|b| b.checked_add(planes))
                .ok_or_else(|| ParseError::new("POINTS times the field sizes overflows"))?;
        }
    }
    if raw_len != planes {
        return Err(ParseError::new(format!(
            "the compressed data unpacks to {raw_len} bytes, {} points need {planes}",
            header.points
        )));
    }
    let data = super::lzf::decompress(packed, raw_len)
        .map_err(|e| ParseError::new(format!("binary_compressed: {e}")))?;
    let mut cloud = Cloud::default();
    for i in 0..header.points {
        let p = xyz.map(|f| {
            let field = &header.fields[f];
            let at = plane_start[f] + i * field.bytes();
            field.decode(&data[at..at + field.size])
        });
        cloud.push(p);
    }
    Ok(cloud)
}
