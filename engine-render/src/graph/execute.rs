//! Walks a compiled graph with the frame's [`Recorder`]: barriers, rendering instances, each
//! kept pass's recording, a timestamp after each pass, the outputs' final barriers.

use super::{Compiled, FrameGraph, Origin, Views};
use crate::vk::{GpuError, GraphImage, Recorder};

/// The physical image of every virtual image: pooled transients (`pooled`, from
/// [`super::pool::Pool::acquire`]) and imports.
pub(crate) fn resolve(
    g: &FrameGraph<'_>,
    pooled: Vec<Option<GraphImage>>,
) -> Vec<Option<GraphImage>> {
    g.images
        .iter()
        .zip(pooled)
        .map(|(origin, p)| match origin {
            Origin::Transient(_) => p,
            Origin::Imported { image, .. } => Some(image.clone()),
        })
        .collect()
}

/// Records the graph. Returns each kept pass with the index of the timestamp written after it
/// (the first timestamp, before everything, is the one returned alongside).
#[allow(clippy::type_complexity)]
pub(crate) fn execute(
    mut g: FrameGraph<'_>,
    compiled: &Compiled,
    images: &[Option<GraphImage>],
    rec: &mut Recorder<'_>,
) -> Result<(Option<u32>, Vec<(&'static str, Option<u32>)>), GpuError> {
    let names: Vec<&'static str> = (0..g.images.len())
        .map(|i| g.desc(super::Img(i as u32)).map_or("(unknown)", |d| d.name))
        .collect();
    let start = rec.timestamp();
    let mut timed = Vec::with_capacity(compiled.passes.len());
    let mut rendering = false;
    for cp in &compiled.passes {
        let decl = &mut g.passes[cp.index];
        if !cp.continues_rendering {
            if rendering {
                rec.end_rendering();
                rendering = false;
            }
            rec.barriers(&cp.barriers, images);
            if let Some(r) = &cp.rendering {
                rec.begin_rendering(r, images)?;
                rendering = true;
            }
        }
        let extent = compiled.passes[..]
            .iter()
            .take_while(|p| p.index <= cp.index)
            .filter_map(|p| p.rendering.as_ref())
            .last()
            .filter(|_| rendering)
            .map_or(g.view, |r| r.extent);
        let views = Views {
            pass: decl.name,
            declared: decl.uses.iter().map(|u| u.0).collect(),
            images,
            names: &names,
            extent,
        };
        if let Some(f) = decl.record.take() {
            f(rec, &views)?;
        }
        timed.push((cp.name, rec.timestamp()));
    }
    if rendering {
        rec.end_rendering();
    }
    rec.barriers(&compiled.final_barriers, images);
    Ok((start, timed))
}
