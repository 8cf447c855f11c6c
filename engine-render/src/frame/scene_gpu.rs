//! A scene's geometry on the GPU: each primitive's streams interleaved into the buffer of its
//! variant's vertex layout, uploaded once through one staging buffer into device-local memory.

use std::collections::HashMap;

use ash::vk;
use engine_core::math::{Vec3, Vec4};
use engine_core::scene::{Material, SceneAsset};
use gpu_allocator::MemoryLocation;

use crate::material::gpu::{keywords_of, Materials};
use crate::material::vertex::VertexLayout;
use crate::material::{Keywords, MaterialRegistry};
use crate::vk::{GpuError, Tracker};

/// Where one primitive lives in its layout's buffers.
pub(crate) struct PrimGpu {
    pub layout: VertexLayout,
    pub first_index: u32,
    pub index_count: u32,
    pub vertex_offset: i32,
    pub keywords: Keywords,
    pub local_min: Vec3,
    pub local_max: Vec3,
}

pub(crate) struct SceneGpu {
    /// Vertex and index buffer per layout.
    pub geometry: HashMap<VertexLayout, (vk::Buffer, vk::Buffer)>,
    pub prims: HashMap<(usize, usize), PrimGpu>,
}

impl SceneGpu {
    /// Interleaves each primitive's streams into the buffer of its variant's vertex layout and
    /// uploads them through one staging buffer into device-local memory.
    pub fn upload(
        t: &mut Tracker<'_>,
        asset: &SceneAsset,
        used: &[(usize, usize)],
        kinds: &MaterialRegistry,
    ) -> Result<SceneGpu, GpuError> {
        let mut out = SceneGpu {
            geometry: HashMap::new(),
            prims: HashMap::new(),
        };
        let default_material = Material::default();
        let mut streams: HashMap<VertexLayout, (Vec<f32>, Vec<u32>)> = HashMap::new();
        for &(mi, pi) in used {
            let p = &asset.meshes[mi].primitives[pi];
            let mat = asset
                .materials
                .get(Materials::index_of(asset, p))
                .unwrap_or(&default_material);
            let kind = kinds.kind_of(mat).unwrap_or(MaterialRegistry::ERROR);
            let keywords = keywords_of(asset, mat, p).masked(kinds.get(kind).shader().keywords);
            let layout = VertexLayout::of(keywords);
            let (vertices, indices) = streams.entry(layout).or_default();
            let base = vertices.len() / layout.floats();
            let first = indices.len() as u32;
            let uv = |set: Option<&Vec<engine_core::math::Vec2>>, k: usize| {
                set.and_then(|u| u.get(k))
                    .copied()
                    .unwrap_or(engine_core::math::Vec2::ZERO)
            };
            for (k, pos) in p.positions.iter().enumerate() {
                let n = p.normals.get(k).copied().unwrap_or(Vec3::Z);
                vertices.extend_from_slice(&[pos.x, pos.y, pos.z, n.x, n.y, n.z]);
                if layout.uv0 {
                    vertices.extend_from_slice(&uv(p.uv0.as_ref(), k).to_array());
                }
                if layout.uv1 {
                    vertices.extend_from_slice(&uv(p.uv1.as_ref(), k).to_array());
                }
                if layout.tangent {
                    let t = p
                        .tangents
                        .as_ref()
                        .and_then(|t| t.get(k))
                        .copied()
                        .unwrap_or(Vec4::new(1.0, 0.0, 0.0, 1.0));
                    vertices.extend_from_slice(&t.to_array());
                }
                if layout.color {
                    let c = p
                        .colors
                        .as_ref()
                        .and_then(|c| c.get(k))
                        .copied()
                        .unwrap_or(Vec4::ONE);
                    vertices.extend_from_slice(&c.to_array());
                }
            }
            indices.extend_from_slice(&p.indices);
            out.prims.insert(
                (mi, pi),
                PrimGpu {
                    layout,
                    first_index: first,
                    index_count: p.indices.len() as u32,
                    vertex_offset: base as i32,
                    keywords,
                    local_min: p.bounds.min,
                    local_max: p.bounds.max,
                },
            );
        }
        if streams.is_empty() {
            return Ok(out);
        }
        // One staging buffer for everything, one submission, then released.
        let total: u64 = streams
            .values()
            .map(|(v, i)| 4 * (v.len() + i.len()) as u64)
            .sum();
        let (staging, sm) = t.buffer(
            "geometry staging",
            total,
            vk::BufferUsageFlags::TRANSFER_SRC,
            MemoryLocation::CpuToGpu,
        )?;
        let mut copies = Vec::new();
        let mut offset = 0u64;
        let mut layouts: Vec<_> = streams.keys().copied().collect();
        layouts.sort_by_key(|l| l.floats());
        for layout in layouts {
            let (v, i) = &streams[&layout];
            let vb_bytes = 4 * v.len() as u64;
            let ib_bytes = 4 * i.len() as u64;
            let (vb, _) = t.buffer(
                "vertices",
                vb_bytes,
                vk::BufferUsageFlags::VERTEX_BUFFER | vk::BufferUsageFlags::TRANSFER_DST,
                MemoryLocation::GpuOnly,
            )?;
            let (ib, _) = t.buffer(
                "indices",
                ib_bytes,
                vk::BufferUsageFlags::INDEX_BUFFER | vk::BufferUsageFlags::TRANSFER_DST,
                MemoryLocation::GpuOnly,
            )?;
            let map = t.mapped(sm)?;
            let vbytes: Vec<u8> = v.iter().flat_map(|f| f.to_le_bytes()).collect();
            map[offset as usize..(offset + vb_bytes) as usize].copy_from_slice(&vbytes);
            copies.push((vb, offset, vb_bytes));
            offset += vb_bytes;
            let ibytes: Vec<u8> = i.iter().flat_map(|f| f.to_le_bytes()).collect();
            map[offset as usize..(offset + ib_bytes) as usize].copy_from_slice(&ibytes);
            copies.push((ib, offset, ib_bytes));
            offset += ib_bytes;
            out.geometry.insert(layout, (vb, ib));
        }
        t.copy_buffers_to_vertex_input(staging, &copies)?;
        t.release_buffer(staging);
        Ok(out)
    }
}
