//! Triangle meshes as the renderer holds them: positions and indices in the layout Embree
//! shares without a copy, checked once when they are built.

use glam::Vec3;

/// A mesh whose arrays cannot be handed to the ray-tracing kernels.
#[derive(Debug, thiserror::Error)]
pub enum MeshError {
    #[error("mesh has {0} vertices and {1} triangles: Embree takes at most 2^32-1 of each")]
    TooLarge(usize, usize),
    #[error("triangle {tri} indexes vertex {index}, but the mesh has {count} vertices")]
    BadIndex {
        tri: usize,
        index: u32,
        count: usize,
    },
}

/// Triangle data shared with Embree without a copy. Positions carry one trailing padding
/// vertex because Embree reads each vertex with a 16-byte load.
pub struct TriangleBuffers {
    positions: Vec<[f32; 3]>,
    vertex_count: usize,
    indices: Vec<[u32; 3]>,
}

impl TriangleBuffers {
    /// Takes ownership of the arrays (no copy); checks indices.
    pub fn new(mut positions: Vec<[f32; 3]>, indices: Vec<[u32; 3]>) -> Result<Self, MeshError> {
        let vertex_count = positions.len();
        if vertex_count >= u32::MAX as usize || indices.len() >= u32::MAX as usize {
            return Err(MeshError::TooLarge(vertex_count, indices.len()));
        }
        for (tri, idx) in indices.iter().enumerate() {
            for &index in idx {
                if index as usize >= vertex_count {
                    return Err(MeshError::BadIndex {
                        tri,
                        index,
                        count: vertex_count,
                    });
                }
            }
        }
        positions.push([0.0; 3]);
        Ok(TriangleBuffers {
            positions,
            vertex_count,
            indices,
        })
    }
    pub fn positions(&self) -> &[[f32; 3]] {
        &self.positions[..self.vertex_count]
    }
    /// The positions followed by the padding vertex: what a kernel that reads each vertex
    /// with a 16-byte load may be given.
    pub fn padded_positions(&self) -> &[[f32; 3]] {
        &self.positions
    }
    pub fn indices(&self) -> &[[u32; 3]] {
        &self.indices
    }
    /// Bytes held by the two arrays (for memory reports).
    pub fn bytes(&self) -> usize {
        self.positions.capacity() * 12 + self.indices.capacity() * 12
    }
    #[inline]
    pub fn triangle(&self, prim: u32) -> [Vec3; 3] {
        let [a, b, c] = self.indices[prim as usize];
        [
            Vec3::from(self.positions[a as usize]),
            Vec3::from(self.positions[b as usize]),
            Vec3::from(self.positions[c as usize]),
        ]
    }
}
