// GeneratorEnergy: the source's energetic generator core. Unlit HDR emission built from masks,
// without branches: a fresnel rim, scrolling gradient noise over the object (its direction,
// speed, scale and a rotation of its domain), an overlay noise that modulates it, an inner
// colour, and in the centre zone (where the surface faces the viewer) a procedural starfield in
// screen space. An on/off state with a transition time dims all of it to `off_glow`: on and
// off differ by 1 / off_glow in luminance. Time is the frame's (`frame.exposure.y`), so a
// headless frame is the same image for the same time. The CPU reference is
// engine-render/tests/generator.rs; the parameters are engine-render/src/material/
// generator_energy.rs (`extra` of the material block).

#include "common/scene.wgsl"

struct VsIn {
    @builtin(instance_index) instance: u32,
    @location(0) position: vec3<f32>,
    @location(1) normal: vec3<f32>,
};

struct VsOut {
    @builtin(position) clip: vec4<f32>,
    @location(0) world: vec3<f32>,
    @location(1) normal: vec3<f32>,
    @location(2) @interpolate(flat) material: u32,
    @location(3) object: vec3<f32>,
#if LOD_FADE
    @location(15) @interpolate(flat) lod_fade: f32,
#endif
};

@vertex
fn vs_main(v: VsIn) -> VsOut {
    let d = draws[v.instance];
    var out: VsOut;
    let world = d.world * vec4<f32>(v.position, 1.0);
    out.clip = frame.view_proj * world;
    out.world = world.xyz;
    out.normal = mat3x3<f32>(d.n0.xyz, d.n1.xyz, d.n2.xyz) * v.normal;
    out.material = d.material.x;
    out.object = v.position;
#if LOD_FADE
    out.lod_fade = bitcast<f32>(d.material.y);
#endif
    return out;
}

// An integer hash of a lattice point (PCG's output permutation over a mix of the three).
fn hash3(c: vec3<i32>) -> u32 {
    let u = bitcast<vec3<u32>>(c);
    let h = (u.x * 0x8da6b343u) ^ (u.y * 0xd8163841u) ^ (u.z * 0xcb1ab31fu);
    let state = h * 747796405u + 2891336453u;
    let word = ((state >> ((state >> 28u) + 4u)) ^ state) * 277803737u;
    return (word >> 22u) ^ word;
}

// The gradient of a lattice point: three 10-bit fields of its hash, each in [-1, 1].
fn gradient(c: vec3<i32>) -> vec3<f32> {
    let h = hash3(c);
    let g = vec3<f32>(f32(h & 1023u), f32((h >> 10u) & 1023u), f32((h >> 20u) & 1023u));
    return g / 511.5 - 1.0;
}

// Gradient (Perlin) noise with a quintic fade: roughly in [-1, 1], 0 at lattice points.
fn gradient_noise(p: vec3<f32>) -> f32 {
    let i = vec3<i32>(floor(p));
    let f = p - floor(p);
    let u = f * f * f * (f * (f * 6.0 - 15.0) + 10.0);
    let n000 = dot(gradient(i), f);
    let n100 = dot(gradient(i + vec3<i32>(1, 0, 0)), f - vec3<f32>(1.0, 0.0, 0.0));
    let n010 = dot(gradient(i + vec3<i32>(0, 1, 0)), f - vec3<f32>(0.0, 1.0, 0.0));
    let n110 = dot(gradient(i + vec3<i32>(1, 1, 0)), f - vec3<f32>(1.0, 1.0, 0.0));
    let n001 = dot(gradient(i + vec3<i32>(0, 0, 1)), f - vec3<f32>(0.0, 0.0, 1.0));
    let n101 = dot(gradient(i + vec3<i32>(1, 0, 1)), f - vec3<f32>(1.0, 0.0, 1.0));
    let n011 = dot(gradient(i + vec3<i32>(0, 1, 1)), f - vec3<f32>(0.0, 1.0, 1.0));
    let n111 = dot(gradient(i + vec3<i32>(1, 1, 1)), f - vec3<f32>(1.0, 1.0, 1.0));
    let x00 = mix(n000, n100, u.x);
    let x10 = mix(n010, n110, u.x);
    let x01 = mix(n001, n101, u.x);
    let x11 = mix(n011, n111, u.x);
    return mix(mix(x00, x10, u.y), mix(x01, x11, u.y), u.z);
}

@fragment
fn fs_main(in: VsOut) -> @location(0) vec4<f32> {
#if LOD_FADE
    lod_fade_clip(in.clip, in.lod_fade);
#endif
    let m = materials[in.material];
    let rim_color = m.extra[0].xyz;
    let rim_power = m.extra[0].w;
    let inner_color = m.extra[1].xyz;
    let noise_scale = m.extra[1].w;
    // Scroll velocity (direction x speed, object units per second) and the domain's rotation
    // about the object's +Y.
    let scroll = m.extra[2].xyz;
    let angle = m.extra[2].w;
    let overlay_scale = m.extra[3].x;
    let overlay_speed = m.extra[3].y;
    let overlay_strength = m.extra[3].z;
    let window_size = m.extra[3].w;
    let window_color = m.extra[4].xyz;
    let star_density = m.extra[4].w;
    let off_glow = m.extra[5].w;
    let intensity = m.extra[6].x;
    let star_cell = m.extra[6].y;
    let t = frame.exposure.y;

    let n = normalize(in.normal);
    let v = normalize(frame.camera_pos.xyz - in.world);
    let facing = abs(dot(n, v));
    let rim = pow(1.0 - facing, rim_power);

    let c = cos(angle);
    let s = sin(angle);
    let o = in.object;
    let turned = vec3<f32>(c * o.x + s * o.z, o.y, c * o.z - s * o.x);
    let n1 = 0.5 + 0.5 * gradient_noise(turned * noise_scale - scroll * t);
    let n2 = 0.5 + 0.5 * gradient_noise(o * overlay_scale + vec3<f32>(0.0, overlay_speed * t, 0.0));
    // The noise's middle range stretched to full contrast (bands of energy, not a haze).
    let energy = smoothstep(0.3, 0.7, n1) * mix(1.0, n2, overlay_strength);

    // The centre zone: where the surface faces the viewer within `window_size` of head-on.
    let inside = smoothstep(1.0 - window_size, 1.0 - window_size * 0.5, facing);
    // (The position builtin in a fragment shader is the pixel's centre in framebuffer pixels.)
    let cell = vec3<i32>(vec2<i32>(floor(in.clip.xy / star_cell)), 7);
    let h = hash3(cell);
    let star_on = step(1.0 - star_density, f32(h >> 8u) / 16777216.0);
    let star = star_on * (0.5 + 0.5 * f32(h & 255u) / 255.0);

    let glow = rim_color * rim + inner_color * energy * (1.0 - inside) + window_color * star * inside;
    let level = mix(off_glow, 1.0, switch_level(m.extra[5], t));
    return vec4<f32>(glow * intensity * level * frame.exposure.x, 1.0);
}
