//! Opaque geometry: clears colour (to the background) and depth, draws state-sorted batches
//! front to back, sampling the shadow atlas when the frame has one. Always recorded (it
//! clears the targets even when nothing is visible).

use super::{draw_batches, SceneSet};
use crate::frame::draw_list::Batch;
use crate::graph::{FrameGraph, Img, Load, Use};

pub(crate) fn add(
    g: &mut FrameGraph<'_>,
    hdr: Img,
    depth: Img,
    background: [f32; 3],
    batches: Vec<Batch>,
    scene: SceneSet,
    shadow_atlases: &[Img],
) {
    let bg = [background[0], background[1], background[2], 1.0];
    let mut p = g
        .pass("opaque")
        .uses(hdr, Use::Color(Load::Clear(bg)))
        .uses(depth, Use::Depth(Load::ClearDepth(1.0), true));
    for a in shadow_atlases {
        p = p.uses(*a, Use::Sampled);
    }
    p.record(move |rec, _| {
        draw_batches(rec, &batches, scene);
        Ok(())
    });
}
