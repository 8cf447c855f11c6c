//! A shadow atlas (directional cascades, or the 16 units of point and spot lights): each tile to draw this frame gets its viewport, is cleared
//! (the whole atlas at once when every tile is drawn) and draws its casters depth-only with
//! the tile's projection and biases as push constants. Not added when every tile is kept from
//! an earlier frame (static shadow caching) or nothing casts.

use ash::vk;

use crate::frame::shadows_gpu::CasterPush;
use crate::graph::{FrameGraph, Img, Load, Use};

/// One instanced caster draw.
#[derive(Debug, Clone, Copy)]
pub(crate) struct CasterBatch {
    pub pipeline: vk::Pipeline,
    /// The pipeline's layout (set 1 of an alpha-clipped caster is bound with it).
    pub layout: vk::PipelineLayout,
    /// An alpha-clipped caster's material textures.
    pub material_set: Option<vk::DescriptorSet>,
    pub vertices: vk::Buffer,
    pub indices: vk::Buffer,
    pub index_count: u32,
    pub first_index: u32,
    pub vertex_offset: i32,
    pub first_instance: u32,
    pub count: u32,
    pub cull: vk::CullModeFlags,
    pub front: vk::FrontFace,
}

/// One tile: where it is, its push constants, its draws.
pub(crate) struct TileRecord {
    pub origin: (u32, u32),
    pub size: u32,
    pub push: CasterPush,
    pub batches: Vec<CasterBatch>,
}

pub(crate) struct ShadowPass {
    /// Set 0 with the frame's draw ring.
    pub set0: vk::DescriptorSet,
    pub layout: vk::PipelineLayout,
    pub tiles: Vec<TileRecord>,
    /// Every tile is drawn: clear the whole atlas when the pass starts.
    pub clear_all: bool,
}

/// Adds the pass `name` drawing `pass` into `atlas`.
pub(crate) fn add(g: &mut FrameGraph<'_>, name: &'static str, atlas: Img, pass: ShadowPass) {
    if pass.tiles.is_empty() {
        return;
    }
    let load = if pass.clear_all {
        Load::ClearDepth(1.0)
    } else {
        Load::Keep
    };
    g.pass(name)
        .uses(atlas, Use::Depth(load, true))
        .record(move |rec, _| {
            rec.bind_sets(pass.layout, 0, &[pass.set0]);
            let mut pipeline = vk::Pipeline::null();
            let mut material = None;
            for t in &pass.tiles {
                rec.set_tile(t.origin.0, t.origin.1, t.size);
                if !pass.clear_all {
                    rec.clear_depth_square(t.origin.0, t.origin.1, t.size, 1.0);
                }
                rec.push_constants(
                    pass.layout,
                    vk::ShaderStageFlags::VERTEX,
                    bytemuck::bytes_of(&t.push),
                );
                for b in &t.batches {
                    if b.pipeline != pipeline {
                        rec.bind_pipeline(b.pipeline);
                        pipeline = b.pipeline;
                    }
                    if let Some(set) = b.material_set {
                        if material != Some((set, b.layout)) {
                            rec.bind_sets(b.layout, 1, &[set]);
                            material = Some((set, b.layout));
                        }
                    }
                    rec.bind_geometry(b.vertices, Some(b.indices));
                    rec.set_cull(b.cull, b.front);
                    rec.draw_indexed(
                        b.index_count,
                        b.count,
                        b.first_index,
                        b.vertex_offset,
                        b.first_instance,
                    );
                }
            }
            Ok(())
        });
}
