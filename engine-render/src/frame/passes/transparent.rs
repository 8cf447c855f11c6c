//! Transparent geometry after the sky, back to front, blended, depth-tested without writes.

use super::{add_overlay_queue, SceneSet};
use crate::frame::draw_list::Batch;
use crate::graph::{FrameGraph, Img};

pub(crate) fn add(
    g: &mut FrameGraph<'_>,
    hdr: Img,
    depth: Img,
    batches: Vec<Batch>,
    scene: SceneSet,
    shadow_atlases: &[Img],
) {
    add_overlay_queue(
        g,
        "transparent",
        hdr,
        depth,
        false,
        batches,
        scene,
        shadow_atlases,
    );
}
