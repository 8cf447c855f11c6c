//! The camera renderer's passes, one file each. Each adds itself to the frame graph with the
//! images it uses and a recording closure over data it owns (handles, batches), so a pass
//! never reaches into another's function or into the renderer.

pub(crate) mod gizmos;
pub(crate) mod opaque;
pub(crate) mod resolve;
pub(crate) mod shadows;
pub(crate) mod sky;
pub(crate) mod transparent;
pub(crate) mod unsupported;

use ash::vk;

use super::draw_list::Batch;
use crate::graph::{FrameGraph, Img, Load, Use};
use crate::vk::Recorder;

/// The pipeline layout set 0 of the scene shaders is bound with (each batch carries its
/// scene's set 0).
#[derive(Debug, Clone, Copy)]
pub(crate) struct SceneSet {
    pub layout: vk::PipelineLayout,
}

/// A pass that draws one queue's batches over the colour and depth already in `hdr` and
/// `depth` (both kept), writing depth or not, sampling `sampled` (the shadow atlases); nothing is added when the queue is empty, so a scene without such draws pays
/// nothing.
#[allow(clippy::too_many_arguments)]
pub(crate) fn add_overlay_queue(
    g: &mut FrameGraph<'_>,
    name: &'static str,
    hdr: Img,
    depth: Img,
    depth_write: bool,
    batches: Vec<Batch>,
    scene: SceneSet,
    sampled: &[Img],
) {
    if batches.is_empty() {
        return;
    }
    let mut p = g
        .pass(name)
        .uses(hdr, Use::Color(Load::Keep))
        .uses(depth, Use::Depth(Load::Keep, depth_write));
    for s in sampled {
        p = p.uses(*s, Use::Sampled);
    }
    p.record(move |rec, _| {
        draw_batches(rec, &batches, scene);
        Ok(())
    });
}

/// Draws `batches` (one queue's, in order), binding only what changes between them.
pub(crate) fn draw_batches(rec: &mut Recorder<'_>, batches: &[Batch], scene: SceneSet) {
    let mut set0 = None;
    let mut pipeline = vk::Pipeline::null();
    let mut set = None;
    let mut lights = None;
    let mut shadows = None;
    let mut geometry = None;
    let mut state = None;
    for b in batches {
        if set0 != Some(b.set0) {
            rec.bind_sets(scene.layout, 0, &[b.set0]);
            set0 = Some(b.set0);
            // Binding set 0 disturbs sets 1 to 3.
            set = None;
            lights = None;
            shadows = None;
        }
        if pipeline != b.pipeline {
            rec.bind_pipeline(b.pipeline);
            pipeline = b.pipeline;
        }
        if let Some(s) = b.material_set {
            if set != Some(s) {
                rec.bind_sets(b.layout, 1, &[s]);
                set = Some(s);
                // (Sets 2 and 3 are bound with the layout that follows.)
                lights = None;
                shadows = None;
            }
        }
        if let Some(l) = b.lights_set {
            if lights != Some((l, b.layout)) {
                rec.bind_sets(b.layout, 2, &[l]);
                lights = Some((l, b.layout));
                shadows = None;
            }
        }
        if let Some(s) = b.shadow_set {
            if shadows != Some((s, b.layout)) {
                rec.bind_sets(b.layout, 3, &[s]);
                shadows = Some((s, b.layout));
            }
        }
        if geometry != Some(b.vertices) {
            rec.bind_geometry(b.vertices, Some(b.indices));
            geometry = Some(b.vertices);
        }
        if state != Some((b.cull, b.front)) {
            rec.set_cull(b.cull, b.front);
            state = Some((b.cull, b.front));
        }
        rec.draw_indexed(
            b.index_count,
            b.count,
            b.first_index,
            b.vertex_offset,
            b.first_instance,
        );
    }
}
