//! Wavefront OBJ meshes, read with `tobj` (materials ignored, polygons triangulated).

use super::{Input, ParseError};
use crate::mesh::TriangleMesh;

pub fn parse(bytes: &[u8]) -> Result<Input, ParseError> {
    let models = read(bytes).map_err(|e| {
        let line = first_failing_line(bytes);
        ParseError {
            line,
            message: e.to_string(),
        }
    })?;
    let mut mesh = TriangleMesh::default();
    for model in models {
        let positions = &model.mesh.positions;
        let part_vertices: Vec<[f64; 3]> = positions
            .chunks_exact(3)
            .map(|p| [p[0] as f64, p[1] as f64, p[2] as f64])
            .collect();
        let part_triangles: Vec<[u32; 3]> = model
            .mesh
            .indices
            .chunks_exact(3)
            .map(|t| [t[0], t[1], t[2]])
            .collect();
        let part = TriangleMesh::new(part_vertices, part_triangles)
            .map_err(|e| ParseError::new(format!("object '{}': {e}", model.name)))?;
        mesh.append(&part);
    }
    Ok(Input::Mesh(mesh))
}

fn read(bytes: &[u8]) -> Result<Vec<tobj::Model>, tobj::LoadError> {
    let options = tobj::LoadOptions {
        triangulate: true,
        single_index: false,
        ..Default::default()
    };
    let mut reader = bytes;
    let (models, _materials) =
        tobj::load_obj_buf(&mut reader, &options, |_| Ok(Default::default()))?;
    Ok(models)
}

/// `tobj` does not say where it failed: the first line whose prefix of the file fails to
/// parse, by bisection (a prefix that fails keeps failing as lines are added).
fn first_failing_line(bytes: &[u8]) -> Option<usize> {
    let ends: Vec<usize> = bytes
        .iter()
        .enumerate()
        .filter(|&(_, &b)| b == b'\n')
        .map(|(i, _)| i + 1)
        .chain(std::iter::once(bytes.len()))
        .collect();
    let fails = |lines: usize| read(&bytes[..ends[lines - 1]]).is_err();
    let (mut good, mut bad) = (0, ends.len());
    if !fails(bad) {
        return None;
    }
    while bad - good > 1 {
        let mid = (good + bad) / 2;
        if fails(mid) { bad = mid } else { good = mid }
    }
    Some(bad)
}
