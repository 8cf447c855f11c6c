//! The gizmo hooks: world-space lines drawn before FX (into the HDR target, depth-tested) and
//! after FX (over the output). Nothing is recorded while there are no lines.

use ash::vk;

use crate::graph::{FrameGraph, Img, Load, Use};

/// Gizmo lines to draw: `count` vertices from `first` of a slot's gizmo buffer.
#[derive(Debug, Clone, Copy)]
pub(crate) struct GizmoDraw {
    pub pipeline: vk::Pipeline,
    pub layout: vk::PipelineLayout,
    pub set0: vk::DescriptorSet,
    pub vertices: vk::Buffer,
    pub first: u32,
    pub count: u32,
}

/// Before FX: into `hdr`, depth-tested against `depth`.
pub(crate) fn before_fx(g: &mut FrameGraph<'_>, hdr: Img, depth: Img, draw: GizmoDraw) {
    g.pass("gizmos before fx")
        .uses(hdr, Use::Color(Load::Keep))
        .uses(depth, Use::Depth(Load::Keep, false))
        .record(move |rec, _| {
            record(rec, draw);
            Ok(())
        });
}

/// After FX: over the output.
pub(crate) fn after_fx(g: &mut FrameGraph<'_>, out: Img, draw: GizmoDraw) {
    g.pass("gizmos after fx")
        .uses(out, Use::Color(Load::Keep))
        .record(move |rec, _| {
            record(rec, draw);
            Ok(())
        });
}

fn record(rec: &mut crate::vk::Recorder<'_>, d: GizmoDraw) {
    rec.bind_pipeline(d.pipeline);
    rec.bind_sets(d.layout, 0, &[d.set0]);
    rec.bind_geometry(d.vertices, None);
    rec.draw(d.count, 1, d.first, 0);
}
