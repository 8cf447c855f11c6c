//! The skybox: one full-screen triangle at the far plane after the opaque pass, where depth
//! still holds the clear value (gradient, or an equirectangular panorama from set 0).

use ash::vk;

use crate::frame::view::SkyPush;
use crate::graph::{FrameGraph, Img, Load, Use};

/// A sky pipeline with its layout and, for the panorama, its texture set.
#[derive(Debug, Clone, Copy)]
pub(crate) struct SkyDraw {
    pub pipeline: vk::Pipeline,
    pub layout: vk::PipelineLayout,
    pub panorama: Option<vk::DescriptorSet>,
    pub push: SkyPush,
}

pub(crate) fn add(g: &mut FrameGraph<'_>, hdr: Img, depth: Img, sky: SkyDraw) {
    g.pass("sky")
        .uses(hdr, Use::Color(Load::Keep))
        .uses(depth, Use::Depth(Load::Keep, false))
        .record(move |rec, _| {
            rec.bind_pipeline(sky.pipeline);
            if let Some(set) = sky.panorama {
                rec.bind_sets(sky.layout, 0, &[set]);
            }
            rec.push_constants(
                sky.layout,
                vk::ShaderStageFlags::FRAGMENT,
                bytemuck::bytes_of(&sky.push),
            );
            rec.draw(3, 1, 0, 0);
            Ok(())
        });
}
