//! The graph's derivation as pure data: no GPU, no Vulkan calls. Each expectation is written
//! from the Vulkan synchronisation rules, not read back from the code.

use super::pool::{Allocate, Pool};
use super::*;
use crate::vk::GraphImage;

use vk::AccessFlags2 as A;
use vk::ImageLayout as L;
use vk::PipelineStageFlags2 as S;

const HDR: vk::Format = vk::Format::R16G16B16A16_SFLOAT;
const D32: vk::Format = vk::Format::D32_SFLOAT;
const OUT: vk::Format = vk::Format::R8G8B8A8_SRGB;

fn output_image() -> GraphImage {
    GraphImage::detached(OUT, (64, 32), 1)
}

/// opaque (clear colour + depth) -> final (samples hdr, writes the imported output).
fn scene<'f>(g: &mut FrameGraph<'f>) -> (Img, Img, Img) {
    let hdr = g.create(ImageDesc::view("hdr", HDR));
    let depth = g.create(ImageDesc::view("depth", D32));
    let out = g.import(
        "output",
        output_image(),
        Prior::discard(S::COPY | S::COLOR_ATTACHMENT_OUTPUT),
    );
    g.pass("opaque")
        .uses(hdr, Use::Color(Load::Clear([0.0; 4])))
        .uses(depth, Use::Depth(Load::ClearDepth(1.0), true))
        .record(|_, _| Ok(()));
    g.pass("final")
        .uses(hdr, Use::Sampled)
        .uses(out, Use::Color(Load::DontCare))
        .record(|_, _| Ok(()));
    g.output(out, Use::CopySrc);
    (hdr, depth, out)
}

fn barriers_for(c: &Compiled, pass: &str, img: Img) -> Vec<Barrier> {
    c.passes
        .iter()
        .find(|p| p.name == pass)
        .unwrap()
        .barriers
        .iter()
        .filter(|b| b.image == img)
        .copied()
        .collect()
}

#[test]
fn a_write_then_a_read_is_exactly_one_barrier_with_the_right_scopes() {
    let mut g = FrameGraph::new((64, 32));
    let (hdr, _, _) = scene(&mut g);
    let c = g.compile().unwrap();
    let b = barriers_for(&c, "final", hdr);
    assert_eq!(b.len(), 1, "{b:?}");
    let b = b[0];
    assert_eq!(
        (b.src.stage, b.src.access, b.src.layout),
        (
            S::COLOR_ATTACHMENT_OUTPUT,
            A::COLOR_ATTACHMENT_WRITE,
            L::COLOR_ATTACHMENT_OPTIMAL
        )
    );
    assert_eq!(
        (b.dst.stage, b.dst.access, b.dst.layout),
        (
            S::FRAGMENT_SHADER,
            A::SHADER_READ,
            L::SHADER_READ_ONLY_OPTIMAL
        )
    );
    assert_eq!((b.base_mip, b.mip_count), (0, 1));
    // The first use of a transient discards (UNDEFINED) after every earlier frame's work.
    let first = barriers_for(&c, "opaque", hdr);
    assert_eq!(first.len(), 1);
    assert_eq!(first[0].src.layout, L::UNDEFINED);
    assert_eq!(first[0].src.stage, S::ALL_COMMANDS);
    assert_eq!(first[0].dst.layout, L::COLOR_ATTACHMENT_OPTIMAL);
    // The output ends ready for the copy.
    let last: Vec<_> = c.final_barriers.iter().collect();
    assert_eq!(last.len(), 1);
    assert_eq!(
        (last[0].src.stage, last[0].dst.stage, last[0].dst.layout),
        (S::COLOR_ATTACHMENT_OUTPUT, S::COPY, L::TRANSFER_SRC_OPTIMAL)
    );
}

#[test]
fn a_read_after_a_read_adds_no_barrier_but_a_new_stage_does() {
    let mut g = FrameGraph::new((64, 32));
    let (hdr, _, out) = scene(&mut g);
    let extra = g.create(ImageDesc::view("extra", HDR));
    g.pass("second reader")
        .uses(hdr, Use::Sampled)
        .uses(extra, Use::Color(Load::DontCare))
        .record(|_, _| Ok(()));
    g.output(extra, Use::Sampled);
    g.output(hdr, Use::CopySrc);
    let c = g.compile().unwrap();
    assert!(barriers_for(&c, "second reader", hdr).is_empty());
    // The copy (another stage and layout) after the two fragment reads waits for both.
    let to_copy: Vec<_> = c.final_barriers.iter().filter(|b| b.image == hdr).collect();
    assert_eq!(to_copy.len(), 1);
    assert_eq!(to_copy[0].src.stage, S::FRAGMENT_SHADER);
    assert_eq!(to_copy[0].src.layout, L::SHADER_READ_ONLY_OPTIMAL);
    assert_eq!(to_copy[0].dst.layout, L::TRANSFER_SRC_OPTIMAL);
    let _ = out;
}

#[test]
fn a_pass_feeding_no_output_is_dropped_and_its_images_never_allocated() {
    let mut g = FrameGraph::new((64, 32));
    let (hdr, _, _) = scene(&mut g);
    let bloom = g.create(ImageDesc::view("bloom", HDR).size(Size::ViewDiv(2)));
    g.pass("bloom")
        .uses(hdr, Use::Sampled)
        .uses(bloom, Use::Color(Load::DontCare))
        .record(|_, _| panic!("a dropped pass never records"));
    let c = g.compile().unwrap();
    assert_eq!(c.pass_names(), ["opaque", "final"]);
    assert_eq!(c.culled, ["bloom"]);
    assert!(c.transients[bloom.0 as usize].is_none());
    assert!(c.transients[hdr.0 as usize].is_some());
    // An external pass is kept even though no output reads what it writes.
    let mut g = FrameGraph::new((64, 32));
    let (hdr, _, _) = scene(&mut g);
    g.pass("readback").uses(hdr, Use::CopySrc).external();
    let c = g.compile().unwrap();
    assert_eq!(c.pass_names(), ["opaque", "final", "readback"]);
}

#[test]
fn attachments_are_stored_only_when_read_later() {
    let mut g = FrameGraph::new((64, 32));
    let (hdr, depth, out) = scene(&mut g);
    let c = g.compile().unwrap();
    let r = c.passes[0].rendering.as_ref().unwrap();
    assert_eq!(r.color[0].image, hdr);
    assert!(r.color[0].store, "the final pass samples hdr");
    let d = r.depth.unwrap();
    assert_eq!(d.image, depth);
    assert!(!d.store, "nothing reads depth after the opaque pass");
    assert_eq!(d.load, Load::ClearDepth(1.0));
    let f = c.passes[1].rendering.as_ref().unwrap();
    assert!(f.color[0].image == out && f.color[0].store, "output");
    assert_eq!(r.extent, (64, 32));
    // Usage: depth is an attachment only; sampled once a pass reads it.
    let du = c.transients[depth.0 as usize].unwrap().usage;
    assert_eq!(du, vk::ImageUsageFlags::DEPTH_STENCIL_ATTACHMENT);

    let mut g = FrameGraph::new((64, 32));
    let (_, depth, _) = scene(&mut g);
    let fog = g.create(ImageDesc::view("fog", HDR));
    g.pass("fog")
        .uses(depth, Use::Sampled)
        .uses(fog, Use::Color(Load::DontCare))
        .record(|_, _| Ok(()));
    g.output(fog, Use::Sampled);
    let c = g.compile().unwrap();
    let du = c.transients[depth.0 as usize].unwrap().usage;
    assert!(
        du.contains(vk::ImageUsageFlags::SAMPLED | vk::ImageUsageFlags::DEPTH_STENCIL_ATTACHMENT)
    );
    let d = c.passes[0].rendering.as_ref().unwrap().depth.unwrap();
    assert!(d.store, "fog reads depth");
    let b = barriers_for(&c, "fog", depth);
    assert_eq!(b.len(), 1);
    assert_eq!(b[0].src.layout, L::DEPTH_ATTACHMENT_OPTIMAL);
    assert_eq!(
        b[0].src.access,
        A::DEPTH_STENCIL_ATTACHMENT_READ | A::DEPTH_STENCIL_ATTACHMENT_WRITE
    );
    assert_eq!(
        b[0].src.stage,
        S::EARLY_FRAGMENT_TESTS | S::LATE_FRAGMENT_TESTS
    );
    assert_eq!(b[0].dst.layout, L::DEPTH_READ_ONLY_OPTIMAL);
}

#[test]
fn adjacent_passes_on_the_same_attachments_share_one_rendering() {
    let mut g = FrameGraph::new((64, 32));
    let hdr = g.create(ImageDesc::view("hdr", HDR));
    let depth = g.create(ImageDesc::view("depth", D32));
    g.pass("opaque")
        .uses(hdr, Use::Color(Load::Clear([0.0; 4])))
        .uses(depth, Use::Depth(Load::ClearDepth(1.0), true))
        .record(|_, _| Ok(()));
    g.pass("sky")
        .uses(hdr, Use::Color(Load::Keep))
        .uses(depth, Use::Depth(Load::Keep, false))
        .record(|_, _| Ok(()));
    g.pass("transparent")
        .uses(hdr, Use::Color(Load::Keep))
        .uses(depth, Use::Depth(Load::Keep, false))
        .record(|_, _| Ok(()));
    g.output(hdr, Use::CopySrc);
    let c = g.compile().unwrap();
    assert!(c.passes[0].rendering.is_some());
    assert!(c.passes[1].continues_rendering && c.passes[2].continues_rendering);
    assert!(c.passes[1].barriers.is_empty() && c.passes[2].barriers.is_empty());
    let r = c.passes[0].rendering.as_ref().unwrap();
    assert!(r.color[0].store && !r.depth.unwrap().store);

    // A pass that needs a barrier for another image cannot continue the instance.
    let mut g = FrameGraph::new((64, 32));
    let a = g.create(ImageDesc::view("a", HDR));
    let b = g.create(ImageDesc::view("b", HDR));
    g.pass("write b")
        .uses(b, Use::Color(Load::Clear([1.0; 4])))
        .record(|_, _| Ok(()));
    g.pass("write a")
        .uses(a, Use::Color(Load::Clear([0.0; 4])))
        .record(|_, _| Ok(()));
    g.pass("a reads b")
        .uses(a, Use::Color(Load::Keep))
        .uses(b, Use::Sampled)
        .record(|_, _| Ok(()));
    g.output(a, Use::CopySrc);
    let c = g.compile().unwrap();
    let last = &c.passes[2];
    assert!(!last.continues_rendering && last.rendering.is_some());
    assert_eq!(last.barriers.len(), 2, "{:?}", last.barriers);
}

#[test]
fn mip_chains_are_tracked_per_level() {
    let mut g = FrameGraph::new((64, 64));
    let chain = g.create(ImageDesc::view("chain", HDR).mips(4));
    g.pass("mip 0")
        .uses_mip(chain, 0, Use::Color(Load::Clear([1.0; 4])))
        .record(|_, _| Ok(()));
    for (m, name) in [(1, "down 1"), (2, "down 2"), (3, "down 3")] {
        g.pass(name)
            .uses_mip(chain, m - 1, Use::Sampled)
            .uses_mip(chain, m, Use::Color(Load::DontCare))
            .record(|_, _| Ok(()));
    }
    g.output(chain, Use::Sampled);
    let c = g.compile().unwrap();
    assert_eq!(c.pass_names(), ["mip 0", "down 1", "down 2", "down 3"]);
    for (i, p) in c.passes.iter().enumerate().skip(1) {
        let m = i as u32;
        // The level read turns from attachment to sampled; the level written starts.
        assert_eq!(p.barriers.len(), 2, "{}: {:?}", p.name, p.barriers);
        let read = p.barriers.iter().find(|b| b.base_mip == m - 1).unwrap();
        assert_eq!(read.mip_count, 1);
        assert_eq!(read.src.layout, L::COLOR_ATTACHMENT_OPTIMAL);
        assert_eq!(read.dst.layout, L::SHADER_READ_ONLY_OPTIMAL);
        let write = p.barriers.iter().find(|b| b.base_mip == m).unwrap();
        assert_eq!(write.src.layout, L::UNDEFINED);
        assert_eq!(p.rendering.as_ref().unwrap().extent, (64 >> m, 64 >> m));
    }
    // Only the last level still needs to become sampled at the end.
    assert_eq!(c.final_barriers.len(), 1);
    assert_eq!(c.final_barriers[0].base_mip, 3);
    let t = c.transients[chain.0 as usize].unwrap();
    assert_eq!(
        t.usage,
        vk::ImageUsageFlags::COLOR_ATTACHMENT | vk::ImageUsageFlags::SAMPLED
    );
}

#[test]
fn an_import_keeps_its_declared_state() {
    let mut g = FrameGraph::new((64, 32));
    let lut = g.import(
        "lut",
        GraphImage::detached(HDR, (32, 32), 1),
        Prior::after(Use::Sampled, false),
    );
    let out = g.import(
        "output",
        output_image(),
        Prior::discard(S::COLOR_ATTACHMENT_OUTPUT),
    );
    g.pass("grade")
        .uses(lut, Use::Sampled)
        .uses(out, Use::Color(Load::DontCare))
        .record(|_, _| Ok(()));
    g.output(out, Use::Present);
    let c = g.compile().unwrap();
    // Already sampled-ready from earlier frames: no barrier for the LUT.
    assert!(barriers_for(&c, "grade", lut).is_empty());
    let o = barriers_for(&c, "grade", out);
    assert_eq!(o.len(), 1);
    assert_eq!(
        (o[0].src.stage, o[0].src.layout),
        (S::COLOR_ATTACHMENT_OUTPUT, L::UNDEFINED)
    );
    assert!(
        c.transients.iter().all(|t| t.is_none()),
        "imports are not allocated"
    );
    assert_eq!(c.final_barriers.len(), 1);
    assert_eq!(c.final_barriers[0].dst.layout, L::PRESENT_SRC_KHR);

    // A kept-contents import read with another layout transitions from its own layout.
    let mut g = FrameGraph::new((64, 32));
    let kept = g.import("kept", output_image(), Prior::after(Use::CopySrc, false));
    g.pass("draw on top")
        .uses(kept, Use::Color(Load::Keep))
        .record(|_, _| Ok(()));
    g.output(kept, Use::CopySrc);
    let c = g.compile().unwrap();
    let b = barriers_for(&c, "draw on top", kept);
    // Write after read: an execution dependency on the copy (no access to make visible),
    // from the layout it was left in.
    assert_eq!(
        (b[0].src.stage, b[0].src.access, b[0].src.layout),
        (S::COPY, A::NONE, L::TRANSFER_SRC_OPTIMAL)
    );
    assert_eq!(b[0].dst.layout, L::COLOR_ATTACHMENT_OPTIMAL);
}

#[test]
fn bad_declarations_are_typed_errors() {
    // An image of no graph.
    let mut g = FrameGraph::new((8, 8));
    g.pass("p").uses(Img(7), Use::Sampled).record(|_, _| Ok(()));
    let e = g.compile().unwrap_err();
    assert!(matches!(e, GraphError::UnknownImage { image: 7, .. }));
    assert_eq!(
        e.to_string(),
        "pass \"p\" uses image 7 which is not part of this frame's graph"
    );
    // A mip the image does not have.
    let mut g = FrameGraph::new((8, 8));
    let a = g.create(ImageDesc::view("a", HDR).mips(2));
    g.pass("p")
        .uses_mip(a, 2, Use::Color(Load::DontCare))
        .external()
        .record(|_, _| Ok(()));
    let e = g.compile().unwrap_err();
    assert!(matches!(
        e,
        GraphError::NoSuchMip {
            mip: 2,
            mips: 2,
            ..
        }
    ));
    assert_eq!(e.to_string(), "pass \"p\" uses mip 2 of \"a\", which has 2");
    // Reading what nobody wrote.
    let mut g = FrameGraph::new((8, 8));
    let a = g.create(ImageDesc::view("a", HDR));
    let b = g.create(ImageDesc::view("b", HDR));
    g.pass("p")
        .uses(a, Use::Sampled)
        .uses(b, Use::Color(Load::DontCare))
        .record(|_, _| Ok(()));
    g.output(b, Use::CopySrc);
    assert_eq!(
        g.compile(),
        Err(GraphError::ReadBeforeWrite {
            pass: "p",
            image: "a",
            mip: 0
        })
    );
    // The same image twice in one pass, attachments of different sizes, Present in a pass.
    let mut g = FrameGraph::new((8, 8));
    let a = g.create(ImageDesc::view("a", HDR));
    g.pass("p")
        .uses(a, Use::Color(Load::DontCare))
        .uses(a, Use::Sampled)
        .external();
    let e = g.compile().unwrap_err();
    assert!(matches!(e, GraphError::DeclaredTwice { .. }));
    assert_eq!(e.to_string(), "pass \"p\" declares \"a\" twice");
    let mut g = FrameGraph::new((8, 8));
    let a = g.create(ImageDesc::view("a", HDR));
    let d = g.create(ImageDesc::view("d", D32).size(Size::ViewDiv(2)));
    g.pass("p")
        .uses(a, Use::Color(Load::DontCare))
        .uses(d, Use::Depth(Load::ClearDepth(1.0), true))
        .external();
    let e = g.compile().unwrap_err();
    assert!(matches!(e, GraphError::MixedExtents { .. }));
    assert_eq!(
        e.to_string(),
        "pass \"p\" has attachments of different sizes"
    );
    let mut g = FrameGraph::new((8, 8));
    let a = g.create(ImageDesc::view("a", HDR));
    g.pass("p").uses(a, Use::Present).external();
    let e = g.compile().unwrap_err();
    assert!(matches!(e, GraphError::OutputOnly(_)));
    assert_eq!(e.to_string(), "the Present use is for outputs only");
    // A pass touching an image it did not declare gets an error from its views, not a handle.
    let images = vec![Some(output_image()), Some(output_image())];
    let names = ["declared", "other"];
    let views = Views {
        pass: "p",
        declared: vec![Img(0)],
        images: &images,
        names: &names,
        extent: (8, 8),
    };
    assert!(views.image(Img(0)).is_ok());
    assert_eq!(
        views.image(Img(1)).unwrap_err(),
        GraphError::Undeclared {
            pass: "p",
            image: "other"
        }
    );
    assert_eq!(
        views.image(Img(1)).unwrap_err().to_string(),
        "pass \"p\" touched \"other\", which it did not declare"
    );
    // The messages of the two errors above that were matched by value.
    assert_eq!(
        GraphError::ReadBeforeWrite {
            pass: "p",
            image: "a",
            mip: 0
        }
        .to_string(),
        "pass \"p\" reads \"a\" (mip 0) before any pass wrote it"
    );
    // An output that is no image of the graph.
    let mut g = FrameGraph::new((8, 8));
    let a = g.create(ImageDesc::view("a", HDR));
    g.pass("p")
        .uses(a, Use::Color(Load::DontCare))
        .record(|_, _| Ok(()));
    g.output(Img(9), Use::CopySrc);
    let e = g.compile().unwrap_err();
    assert_eq!(e, GraphError::UnknownOutput(9));
    assert_eq!(
        e.to_string(),
        "image 9 used as an output is not part of this frame's graph"
    );
}

/// A fake allocator counting what it makes and frees.
#[derive(Default)]
struct Fake {
    next: u32,
    live: Vec<(u32, vk::ImageUsageFlags)>,
    destroyed: u32,
}

impl Allocate for Fake {
    type Image = u32;
    type Error = ();
    fn create(&mut self, _: &CompiledImage, usage: vk::ImageUsageFlags) -> Result<u32, ()> {
        self.next += 1;
        self.live.push((self.next, usage));
        Ok(self.next)
    }
    fn destroy(&mut self, image: u32, _: Category) {
        self.live.retain(|(i, _)| *i != image);
        self.destroyed += 1;
    }
}

#[test]
fn the_pool_reuses_images_across_frames_and_frees_them_on_resize() {
    let mut pool = Pool::default();
    let mut fake = Fake::default();
    let compile_at = |size: (u32, u32), sample_depth: bool| {
        let mut g = FrameGraph::new(size);
        let (_, depth, _) = scene(&mut g);
        if sample_depth {
            let fog = g.create(ImageDesc::view("fog", HDR));
            g.pass("fog")
                .uses(depth, Use::Sampled)
                .uses(fog, Use::Color(Load::DontCare))
                .record(|_, _| Ok(()));
            g.output(fog, Use::Sampled);
        }
        g.compile().unwrap().transients
    };
    let first = pool
        .acquire(&compile_at((64, 32), false), &mut fake)
        .unwrap();
    assert_eq!(pool.created, 2, "hdr and depth");
    for _ in 0..3 {
        let again = pool
            .acquire(&compile_at((64, 32), false), &mut fake)
            .unwrap();
        assert_eq!(again, first, "the same physical images");
    }
    assert_eq!(pool.created, 2);
    // Depth becomes sampled: remade with the union of usages (and the fog target added).
    let with_fog = pool
        .acquire(&compile_at((64, 32), true), &mut fake)
        .unwrap();
    assert_eq!(pool.created, 4);
    let depth_usage = fake
        .live
        .iter()
        .find(|(i, _)| Some(*i) == with_fog[1])
        .unwrap()
        .1;
    assert!(depth_usage.contains(vk::ImageUsageFlags::SAMPLED));
    // Back without fog: nothing new (usage only grows); the fog target waits, idle.
    pool.acquire(&compile_at((64, 32), false), &mut fake)
        .unwrap();
    assert_eq!(pool.created, 4);
    assert_eq!(fake.live.len(), 3);
    // A resize frees the old sizes.
    pool.acquire(&compile_at((128, 64), false), &mut fake)
        .unwrap();
    assert_eq!(fake.live.len(), 2);
    assert_eq!(pool.len(), 2);
    pool.clear(&mut fake);
    assert!(fake.live.is_empty());
}

#[test]
fn an_msaa_resolve_is_its_own_instance_writing_its_targets_at_colour_output() {
    let mut g = FrameGraph::new((64, 32));
    let ms = g.create(ImageDesc::view("hdr ms", HDR).samples(4));
    let ms_depth = g.create(ImageDesc::view("depth ms", D32).samples(4));
    let hdr = g.create(ImageDesc::view("hdr", HDR));
    let depth = g.create(ImageDesc::view("depth", D32));
    let out = g.import("output", output_image(), Prior::discard(S::COPY));
    g.pass("opaque")
        .uses(ms, Use::Color(Load::Clear([0.0; 4])))
        .uses(ms_depth, Use::Depth(Load::ClearDepth(1.0), true))
        .record(|_, _| Ok(()));
    g.pass("resolve")
        .uses(ms, Use::Color(Load::Keep))
        .uses(hdr, Use::Resolve)
        .record(|_, _| Ok(()));
    g.pass("depth resolve")
        .uses(ms_depth, Use::Depth(Load::Keep, false))
        .uses(depth, Use::Resolve)
        .record(|_, _| Ok(()));
    g.pass("final")
        .uses(hdr, Use::Sampled)
        .uses(out, Use::Color(Load::DontCare))
        .record(|_, _| Ok(()));
    g.output(out, Use::CopySrc);
    let c = g.compile().unwrap();
    // Nobody reads the resolved depth: its resolve is culled, its images never made.
    assert_eq!(c.pass_names(), ["opaque", "resolve", "final"]);
    assert!(c.transients[depth.0 as usize].is_none());
    let r = c.passes[1]
        .rendering
        .as_ref()
        .expect("a rendering instance of its own");
    assert!(!c.passes[1].continues_rendering);
    assert_eq!(r.color_resolve, Some(hdr));
    assert_eq!(r.depth_resolve, None);
    // The multisampled colour: kept from opaque (stored there), not stored after the resolve.
    assert!(c.passes[0].rendering.as_ref().unwrap().color[0].store);
    assert!(!r.color[0].store);
    // The resolve target: from nothing to COLOR_ATTACHMENT_OPTIMAL in the colour-output stage
    // (resolves run there), then to shader reads for final.
    let b = barriers_for(&c, "resolve", hdr);
    assert_eq!(b.len(), 1, "{b:?}");
    assert_eq!(b[0].dst.stage, S::COLOR_ATTACHMENT_OUTPUT);
    assert_eq!(b[0].dst.access, A::COLOR_ATTACHMENT_WRITE);
    assert_eq!(b[0].dst.layout, L::COLOR_ATTACHMENT_OPTIMAL);
    let b = barriers_for(&c, "final", hdr);
    assert_eq!(b[0].src.stage, S::COLOR_ATTACHMENT_OUTPUT);
    assert_eq!(b[0].dst.layout, L::SHADER_READ_ONLY_OPTIMAL);
    let t = c.transients[hdr.0 as usize].unwrap();
    assert!(t
        .usage
        .contains(vk::ImageUsageFlags::COLOR_ATTACHMENT | vk::ImageUsageFlags::SAMPLED));
    assert_eq!(c.transients[ms.0 as usize].unwrap().desc.samples, 4);
    // A depth resolve target is a depth attachment.
    assert_eq!(
        usage_of_image(Use::Resolve, D32),
        vk::ImageUsageFlags::DEPTH_STENCIL_ATTACHMENT
    );
    assert_eq!(
        access_of(Use::Resolve, true).layout,
        L::DEPTH_ATTACHMENT_OPTIMAL
    );
}
