//! A scene's geometry: each primitive's streams interleaved (on the CPU, any thread) into the
//! buffer of its variant's vertex layout, then device-local buffers filled by upload jobs.

use std::collections::{HashMap, VecDeque};

use ash::vk;
use engine_core::math::{Vec3, Vec4};
use engine_core::scene::{Material, SceneAsset};
use gpu_allocator::MemoryLocation;

use crate::material::gpu::{variant_of, Materials};
use crate::material::vertex::VertexLayout;
use crate::material::{Keywords, MaterialRegistry};
use crate::vk::upload::Job;
use crate::vk::{GpuError, Tracker};

/// Where one primitive lives in its layout's buffers.
pub(crate) struct PrimGpu {
    pub layout: VertexLayout,
    /// FNV-1a 128 of the layout and the primitive's interleaved vertex and index bytes: equal
    /// content in two scenes is drawn from one of them (instanced across scenes).
    pub content: u128,
    /// The material it is drawn with (the asset's index; the default material last).
    pub material: usize,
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

/// A scene's interleaved geometry, prepared on the CPU (any thread): per vertex layout, the
/// vertex and index bytes; where each primitive lies in them.
pub(crate) struct PreparedGeometry {
    pub buffers: Vec<(VertexLayout, Vec<u8>, Vec<u8>)>,
    pub prims: HashMap<(usize, usize), PrimGpu>,
}

impl PreparedGeometry {
    /// Interleaves each used primitive's streams into the buffer of its variant's layout.
    pub fn new(
        asset: &SceneAsset,
        used: &[(usize, usize)],
        kinds: &MaterialRegistry,
        lightmapped: &std::collections::HashSet<(usize, usize)>,
    ) -> PreparedGeometry {
        let default_material = Material::default();
        let mut prims = HashMap::new();
        let mut streams: HashMap<VertexLayout, (Vec<f32>, Vec<u32>)> = HashMap::new();
        for &(mi, pi) in used {
            let p = &asset.meshes[mi].primitives[pi];
            let mat = asset
                .materials
                .get(Materials::index_of(asset, p))
                .unwrap_or(&default_material);
            let kind = kinds.kind_of(mat).unwrap_or(MaterialRegistry::ERROR);
            let keywords = variant_of(
                &kinds.get(kind).shader(),
                asset,
                mat,
                p,
                lightmapped.contains(&(mi, pi)),
            );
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
            let mut h = engine_core::guid::GuidHasher::new();
            h.update(&[
                layout.uv0 as u8,
                layout.uv1 as u8,
                layout.tangent as u8,
                layout.color as u8,
            ]);
            for f in &vertices[base * layout.floats()..] {
                h.update(&f.to_bits().to_le_bytes());
            }
            h.end_part();
            for i in &p.indices {
                h.update(&i.to_le_bytes());
            }
            let content = h.finish().0;
            prims.insert(
                (mi, pi),
                PrimGpu {
                    layout,
                    content,
                    material: Materials::index_of(asset, p),
                    first_index: first,
                    index_count: p.indices.len() as u32,
                    vertex_offset: base as i32,
                    keywords,
                    local_min: p.bounds.min,
                    local_max: p.bounds.max,
                },
            );
        }
        let mut layouts: Vec<_> = streams.keys().copied().collect();
        layouts.sort_by_key(|l| l.floats());
        let buffers = layouts
            .into_iter()
            .map(|layout| {
                let (v, i) = &streams[&layout];
                let vbytes: Vec<u8> = v.iter().flat_map(|f| f.to_le_bytes()).collect();
                let ibytes: Vec<u8> = i.iter().flat_map(|f| f.to_le_bytes()).collect();
                (layout, vbytes, ibytes)
            })
            .collect();
        PreparedGeometry { buffers, prims }
    }
}

impl SceneGpu {
    /// Device-local buffers for `geometry`, and the jobs that fill them.
    pub fn create(
        t: &mut Tracker<'_>,
        geometry: PreparedGeometry,
        jobs: &mut VecDeque<Job>,
    ) -> Result<SceneGpu, GpuError> {
        let mut out = SceneGpu {
            geometry: HashMap::new(),
            prims: geometry.prims,
        };
        for (layout, v, i) in geometry.buffers {
            let (vb, _) = t.buffer(
                "vertices",
                v.len() as u64,
                vk::BufferUsageFlags::VERTEX_BUFFER | vk::BufferUsageFlags::TRANSFER_DST,
                MemoryLocation::GpuOnly,
            )?;
            let (ib, _) = t.buffer(
                "indices",
                i.len() as u64,
                vk::BufferUsageFlags::INDEX_BUFFER | vk::BufferUsageFlags::TRANSFER_DST,
                MemoryLocation::GpuOnly,
            )?;
            jobs.push_back(Job::Buffer {
                dst: vb,
                data: v,
                done: 0,
            });
            jobs.push_back(Job::Buffer {
                dst: ib,
                data: i,
                done: 0,
            });
            out.geometry.insert(layout, (vb, ib));
        }
        Ok(out)
    }

    /// Frees the buffers (the device is idle: the caller waited).
    pub fn release(self, t: &mut Tracker<'_>) {
        for (vb, ib) in self.geometry.into_values() {
            t.release_buffer(vb);
            t.release_buffer(ib);
        }
    }
}
