//! MSAA's resolve: the scene passes drew into multisampled colour and depth; two empty
//! rendering instances resolve them into the single-sampled images the post effects read —
//! colour by averaging the samples, depth by taking sample 0 (the depth one is culled when no
//! later pass reads depth, so it costs nothing then).

use crate::graph::{FrameGraph, Img, Load, Use};

pub(crate) fn add(g: &mut FrameGraph<'_>, ms_colour: Img, ms_depth: Img, colour: Img, depth: Img) {
    g.pass("msaa resolve")
        .uses(ms_colour, Use::Color(Load::Keep))
        .uses(colour, Use::Resolve)
        .record(|_, _| Ok(()));
    g.pass("msaa depth resolve")
        .uses(ms_depth, Use::Depth(Load::Keep, false))
        .uses(depth, Use::Resolve)
        .record(|_, _| Ok(()));
}
