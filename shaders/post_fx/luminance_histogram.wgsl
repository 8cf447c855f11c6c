// Auto exposure's luminance histogram (post_fx/auto_exposure.rs): every pixel of the HDR
// target into one of 256 bins of log2 luminance — bin 0 for luminance below the range
// (black included), bins 1..255 evenly over [min_log2, min_log2 + 255 / bins_per_stop).
// Each workgroup counts into shared memory, then adds its counts to the buffer.

@group(0) @binding(0) var src: texture_2d<f32>;
@group(0) @binding(1) var<storage, read_write> bins: array<atomic<u32>, 256>;

struct Histogram {
    min_log2: f32,
    bins_per_stop: f32,
    width: u32,
    height: u32,
};

var<immediate> hist: Histogram;

var<workgroup> local: array<atomic<u32>, 256>;

@compute @workgroup_size(16, 16, 1)
fn cs_main(
    @builtin(global_invocation_id) gid: vec3<u32>,
    @builtin(local_invocation_index) li: u32,
) {
    atomicStore(&local[li], 0u);
    workgroupBarrier();
    if gid.x < hist.width && gid.y < hist.height {
        let c = textureLoad(src, vec2<i32>(gid.xy), 0).rgb;
        let l = dot(c, vec3<f32>(0.2126, 0.7152, 0.0722));
        var bin = 0u;
        // NaN and non-positive luminance count as black.
        if l > 0.0 {
            let t = (log2(l) - hist.min_log2) * hist.bins_per_stop;
            if t >= 0.0 {
                bin = min(u32(t) + 1u, 255u);
            }
        }
        atomicAdd(&local[bin], 1u);
    }
    workgroupBarrier();
    let n = atomicLoad(&local[li]);
    if n > 0u {
        atomicAdd(&bins[li], n);
    }
}
