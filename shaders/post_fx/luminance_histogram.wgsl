// Auto exposure's luminance histogram (post_fx/auto_exposure.rs): every pixel of the HDR
// target into one of 256 bins of log2 luminance — bin 0 for luminance below the range
// (black included), bins 1..255 evenly over [min_log2, min_log2 + 255 / bins_per_stop).
// Each workgroup (16 x 16 invocations, 64 x 64 pixels) counts into shared memory, then adds its
// counts to the buffer.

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

fn bin_of(c: vec3<f32>) -> u32 {
    let l = dot(c, vec3<f32>(0.2126, 0.7152, 0.0722));
    // NaN and non-positive luminance count as black.
    if l > 0.0 {
        let t = (log2(l) - hist.min_log2) * hist.bins_per_stop;
        if t >= 0.0 {
            return min(u32(t) + 1u, 255u);
        }
    }
    return 0u;
}

// Each invocation bins a 4 x 4 block and adds runs of equal bins at once: neighbouring pixels
// mostly share a bin, so a flat region costs one shared atomic per block, not sixteen
// contending ones (which llvmpipe serialises: 44 ms a 640 x 360 frame one pixel an atomic).
@compute @workgroup_size(16, 16, 1)
fn cs_main(
    @builtin(global_invocation_id) gid: vec3<u32>,
    @builtin(local_invocation_index) li: u32,
) {
    atomicStore(&local[li], 0u);
    workgroupBarrier();
    let base = gid.xy * 4u;
    var run_bin = 0u;
    var run = 0u;
    for (var y = 0u; y < 4u; y++) {
        for (var x = 0u; x < 4u; x++) {
            let p = base + vec2<u32>(x, y);
            if p.x < hist.width && p.y < hist.height {
                let b = bin_of(textureLoad(src, vec2<i32>(p), 0).rgb);
                if run > 0u && b != run_bin {
                    atomicAdd(&local[run_bin], run);
                    run = 0u;
                }
                run_bin = b;
                run += 1u;
            }
        }
    }
    if run > 0u {
        atomicAdd(&local[run_bin], run);
    }
    workgroupBarrier();
    let n = atomicLoad(&local[li]);
    if n > 0u {
        atomicAdd(&bins[li], n);
    }
}
