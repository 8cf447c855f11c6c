//! Materials whose kind the renderer does not have, in flat magenta (development builds only:
//! release builds never collect them).

use super::{draw_batches, SceneSet};
use crate::frame::draw_list::Batch;
use crate::graph::{FrameGraph, Img, Load, Use};

pub(crate) fn add(
    g: &mut FrameGraph<'_>,
    hdr: Img,
    depth: Img,
    batches: Vec<Batch>,
    scene: SceneSet,
) {
    if batches.is_empty() {
        return;
    }
    g.pass("unsupported")
        .uses(hdr, Use::Color(Load::Keep))
        .uses(depth, Use::Depth(Load::Keep, true))
        .record(move |rec, _| {
            draw_batches(rec, &batches, scene);
            Ok(())
        });
}
