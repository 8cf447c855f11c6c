//! Materials whose kind the renderer does not have, in flat magenta (development builds only:
//! release builds never collect them).

use super::{add_overlay_queue, SceneSet};
use crate::frame::draw_list::Batch;
use crate::graph::{FrameGraph, Img};

pub(crate) fn add(
    g: &mut FrameGraph<'_>,
    hdr: Img,
    depth: Img,
    batches: Vec<Batch>,
    scene: SceneSet,
) {
    add_overlay_queue(g, "unsupported", hdr, depth, true, batches, scene, &[]);
}
