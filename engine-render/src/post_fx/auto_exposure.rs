//! Auto exposure (HDRP has it, URP does not): a luminance histogram of the HDR target built by
//! a compute pass every frame, read back by the CPU once the frame's fence has signalled (one
//! or two frames later: the frames in flight), from which the exposure the eye adapts towards
//! is found — the mean log luminance between two percentiles, as EV100 = log2(L · 100 / 12.5),
//! minus a compensation, clamped to [min, max] — and approached at a rate of its own for each
//! direction. The exposure then pre-exposes the next frames' lights like a manual one, and
//! display-relative sources (emission, Unlit, ambient, skies) follow by the ratio of the
//! current exposure to the level's reference one, so the loop sees one consistent scene.
//!
//! The CPU half ([`target_ev100`], [`adapt`]) is plain functions, unit-tested here; the GPU
//! half is shaders/post_fx/luminance_histogram.wgsl and [`AutoExposureGpu`].

use ash::vk;

use crate::graph::{FrameGraph, Img, Use};
use crate::material::library::{builtin, ShaderLibrary};
use crate::vk::{ComputePipeline, GpuError, Tracker};

/// The histogram's bins (bin 0: below the range, black included).
pub const BINS: usize = 256;
/// log2 of the smallest exposed luminance binned, and bins per stop: 1..255 cover
/// [2^-16, 2^8) of display-relative luminance, ~0.09 stop per bin.
pub const MIN_LOG2: f32 = -16.0;
pub const BINS_PER_STOP: f32 = 254.0 / 24.0;

/// How auto exposure behaves (`post_fx.exposure.auto` in a level).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AutoExposureSettings {
    pub min_ev100: f32,
    pub max_ev100: f32,
    /// Percentiles of the pixels (by luminance) the mean is taken between, in [0, 100].
    pub low_percent: f32,
    pub high_percent: f32,
    /// Rates (1/s) of the exponential approach when the scene got brighter (the target EV
    /// is higher) and darker.
    pub speed_dark_to_light: f32,
    pub speed_light_to_dark: f32,
    /// Stops added to the image's brightness (subtracted from the target EV100).
    pub compensation: f32,
}

impl Default for AutoExposureSettings {
    fn default() -> Self {
        AutoExposureSettings {
            min_ev100: -4.0,
            max_ev100: 16.0,
            low_percent: 40.0,
            high_percent: 95.0,
            speed_dark_to_light: 3.0,
            speed_light_to_dark: 1.0,
            compensation: 0.0,
        }
    }
}

/// The EV100 a histogram asks for: `bins` counted from a frame exposed by `k` (the factor its
/// lights were multiplied by), or None when the frame had no pixel above black.
pub fn target_ev100(bins: &[u32], k: f32, s: &AutoExposureSettings) -> Option<f32> {
    let total: u64 = bins.iter().skip(1).map(|&b| b as u64).sum();
    if total == 0 || !(k.is_finite() && k > 0.0) {
        return None;
    }
    let lo_p = s.low_percent.clamp(0.0, 100.0) as f64 / 100.0;
    let hi_p = (s.high_percent.clamp(0.0, 100.0) as f64 / 100.0).max(lo_p);
    let (lo, hi) = (total as f64 * lo_p, total as f64 * hi_p);
    let mut below = 0.0f64;
    let (mut sum, mut weight) = (0.0f64, 0.0f64);
    for (i, &count) in bins.iter().enumerate().skip(1) {
        let c = count as f64;
        // The part of this bin between the two percentiles.
        let start = below.max(lo);
        let end = (below + c).min(hi);
        if end > start {
            let centre = MIN_LOG2 as f64 + (i as f64 - 0.5) / BINS_PER_STOP as f64;
            sum += centre * (end - start);
            weight += end - start;
        }
        below += c;
    }
    if weight <= 0.0 {
        // Both percentiles inside one bin (or equal): that bin's centre.
        let mut acc = 0.0;
        for (i, &count) in bins.iter().enumerate().skip(1) {
            acc += count as f64;
            if acc >= lo.max(1.0) {
                let centre = MIN_LOG2 as f64 + (i as f64 - 0.5) / BINS_PER_STOP as f64;
                sum = centre;
                weight = 1.0;
                break;
            }
        }
    }
    let exposed_log2 = sum / weight;
    // Scene luminance: what the frame showed, divided by the exposure it was shown at.
    let scene_log2 = exposed_log2 - (k as f64).log2();
    let ev = scene_log2 + (100.0f64 / 12.5).log2() - s.compensation as f64;
    Some((ev as f32).clamp(s.min_ev100, s.max_ev100.max(s.min_ev100)))
}

/// Targets closer than this to where the adaptation stands are not followed: a target is
/// known to a bin (0.094 stop), and a view whose exposed mean sits on a bin boundary would
/// otherwise hunt between two bins forever. 0.6 of a bin leaves one stable band.
pub const DEAD_BAND_EV: f32 = 0.6 / BINS_PER_STOP;

/// One step of adaptation from `current` towards `target` over `dt` seconds (none within
/// [`DEAD_BAND_EV`]).
pub fn adapt(current: f32, target: f32, dt: f32, s: &AutoExposureSettings) -> f32 {
    if (target - current).abs() <= DEAD_BAND_EV {
        return current;
    }
    let rate = if target > current {
        s.speed_dark_to_light
    } else {
        s.speed_light_to_dark
    };
    let dt = if dt.is_finite() {
        dt.clamp(0.0, 1.0)
    } else {
        0.0
    };
    let a = 1.0 - (-dt * rate.max(0.0)).exp();
    current + (target - current) * a
}

/// The histogram's GPU objects: the pipeline and one host-visible buffer per frame slot,
/// with the exposure each slot's pending histogram was counted at.
pub(crate) struct AutoExposureGpu {
    pipeline: ComputePipeline,
    buffers: Vec<(vk::Buffer, usize)>,
    pending: Vec<Option<f32>>,
}

/// `Histogram` in shaders/post_fx/luminance_histogram.wgsl.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, bytemuck::Pod, bytemuck::Zeroable)]
pub struct HistogramPush {
    pub min_log2: f32,
    pub bins_per_stop: f32,
    pub width: u32,
    pub height: u32,
}

impl AutoExposureGpu {
    pub(crate) fn new(
        t: &mut Tracker<'_>,
        shaders: &mut ShaderLibrary,
        slots: usize,
    ) -> Result<AutoExposureGpu, GpuError> {
        let compiled = shaders.get(
            &builtin::LUMINANCE_HISTOGRAM,
            crate::material::Keywords::NONE,
        )?;
        let pipeline = t.image_to_buffer_pipeline(
            &compiled.spirv,
            std::mem::size_of::<HistogramPush>() as u32,
        )?;
        let mut buffers = Vec::new();
        for _ in 0..slots {
            buffers.push(t.buffer(
                "luminance histogram",
                (BINS * 4) as u64,
                vk::BufferUsageFlags::STORAGE_BUFFER | vk::BufferUsageFlags::TRANSFER_DST,
                gpu_allocator::MemoryLocation::GpuToCpu,
            )?);
        }
        Ok(AutoExposureGpu {
            pipeline,
            buffers,
            pending: vec![None; slots],
        })
    }

    /// The histogram slot `slot` holds (its frame has completed: its fence was waited) and
    /// the exposure it was counted at; taken, so each is read once.
    pub(crate) fn take(&mut self, t: &mut Tracker<'_>, slot: usize) -> Option<(Vec<u32>, f32)> {
        let k = self.pending[slot].take()?;
        let map = t.mapped(self.buffers[slot].1).ok()?;
        let bins = map[..BINS * 4]
            .chunks_exact(4)
            .map(|b| u32::from_le_bytes([b[0], b[1], b[2], b[3]]))
            .collect();
        Some((bins, k))
    }

    /// Adds the histogram pass over `hdr` for frame slot `slot`, exposed by `k`.
    pub(crate) fn add(&mut self, g: &mut FrameGraph<'_>, hdr: Img, slot: usize, k: f32) {
        let (w, h) = g.view();
        let pipeline = self.pipeline;
        let buffer = self.buffers[slot].0;
        self.pending[slot] = Some(k);
        let push = HistogramPush {
            min_log2: MIN_LOG2,
            bins_per_stop: BINS_PER_STOP,
            width: w,
            height: h,
        };
        g.pass("luminance histogram")
            .uses(hdr, Use::ComputeSampled)
            .external()
            .record(move |rec, views| {
                let img = views.image(hdr)?;
                rec.image_to_buffer(
                    &pipeline,
                    img,
                    buffer,
                    (BINS * 4) as u64,
                    // 16 x 16 invocations of 4 x 4 pixels each.
                    (w.div_ceil(64), h.div_ceil(64)),
                    bytemuck::bytes_of(&push),
                )
            });
    }

    /// Frees the buffers (the caller has waited for the device to be idle).
    pub(crate) fn release(self, t: &mut Tracker<'_>) {
        for (b, _) in self.buffers {
            t.release_buffer(b);
        }
    }

    pub(crate) fn bytes(&self) -> u64 {
        (self.buffers.len() * BINS * 4) as u64
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The bin a display-relative luminance falls in (the shader's rule).
    fn bin_of(l: f32) -> usize {
        let t = (l.log2() - MIN_LOG2) * BINS_PER_STOP;
        if t < 0.0 {
            0
        } else {
            (t as usize + 1).min(255)
        }
    }

    #[test]
    fn a_uniform_frame_asks_for_log2_of_8_l() {
        let s = AutoExposureSettings::default();
        // Scene luminance 50 cd/m² shown at exposure k: every pixel at 50 k.
        for k in [1.0f32, 0.01, 1.0 / 683.0] {
            let mut bins = vec![0u32; BINS];
            bins[bin_of(50.0 * k)] = 1000;
            let ev = target_ev100(&bins, k, &s).unwrap();
            // log2(50 x 8) = 8.64, within half a bin (0.047 stop).
            assert!((ev - (400f32).log2()).abs() < 0.05, "k {k}: {ev}");
        }
        // Compensation +1 stop: one EV lower.
        let mut bins = vec![0u32; BINS];
        bins[bin_of(50.0)] = 10;
        let c = AutoExposureSettings {
            compensation: 1.0,
            ..s
        };
        let a = target_ev100(&bins, 1.0, &s).unwrap();
        let b = target_ev100(&bins, 1.0, &c).unwrap();
        assert!((a - b - 1.0).abs() < 1e-5);
        // Black frames keep the exposure; limits clamp.
        assert_eq!(target_ev100(&[5], 1.0, &s), None);
        let mut black = vec![0u32; BINS];
        black[0] = 100;
        assert_eq!(target_ev100(&black, 1.0, &s), None);
        let mut bright = vec![0u32; BINS];
        bright[255] = 1;
        assert_eq!(target_ev100(&bright, 1e-9, &s), Some(s.max_ev100));
    }

    #[test]
    fn the_percentiles_ignore_a_few_bright_pixels() {
        let s = AutoExposureSettings::default();
        let mut bins = vec![0u32; BINS];
        bins[bin_of(0.1)] = 970;
        // 3 % of the pixels 1,000x brighter (a lamp): above the 95th percentile.
        bins[bin_of(100.0)] = 30;
        let ev = target_ev100(&bins, 1.0, &s).unwrap();
        assert!((ev - (0.8f32).log2()).abs() < 0.05, "{ev}");
        // Without the upper clamp they pull the exposure up.
        let all = AutoExposureSettings {
            low_percent: 0.0,
            high_percent: 100.0,
            ..s
        };
        assert!(target_ev100(&bins, 1.0, &all).unwrap() > ev + 0.2);
    }

    #[test]
    fn adaptation_approaches_exponentially_at_its_own_rate_each_way() {
        let s = AutoExposureSettings::default();
        let mut ev = 0.0;
        for _ in 0..60 {
            ev = adapt(ev, 10.0, 1.0 / 60.0, &s);
        }
        // One second at rate 3: 1 - e^-3 of the way.
        assert!((ev - 10.0 * (1.0 - (-3.0f32).exp())).abs() < 1e-3, "{ev}");
        let down = adapt(10.0, 0.0, 1.0, &s);
        assert!((down - 10.0 * (-1.0f32).exp()).abs() < 1e-4);
        assert_eq!(adapt(5.0, 5.0, 0.1, &s), 5.0);
        // Within the dead band: no hunting between neighbouring bins.
        assert_eq!(adapt(5.0, 5.0 + 0.9 * DEAD_BAND_EV, 0.1, &s), 5.0);
        assert!(adapt(5.0, 5.0 + 1.1 * DEAD_BAND_EV, 0.1, &s) > 5.0);
        assert_eq!(adapt(5.0, 9.0, f32::NAN, &s), 5.0);
    }
}
