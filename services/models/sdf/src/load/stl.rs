//! STL meshes, ASCII or binary, read with `stl_io` (which merges shared vertices).

use super::ParseError;
use crate::mesh::TriangleMesh;

pub fn parse(bytes: &[u8]) -> Result<TriangleMesh, ParseError> {
    let mut reader = std::io::Cursor::new(bytes);
    let stl = stl_io::read_stl(&mut reader).map_err(|e| ParseError::new(e.to_string()))?;
    let vertices = stl.vertices.iter().map(|v| v.0.map(f64::from)).collect();
    let triangles = stl
        .faces
        .iter()
        .map(|f| f.vertices.map(|i| i as u32))
        .collect();
    TriangleMesh::new(vertices, triangles).map_err(|e| ParseError::new(e.to_string()))
}
