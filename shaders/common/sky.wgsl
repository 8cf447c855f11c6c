// The skies' push constants (SkyPush in engine-render/src/frame/view.rs): the inverse
// view-projection and three colours — the gradient's; the equirect sky ignores them and the
// backdrop reads its view size from zenith.xy — with ground.w the display-relative factor of
// auto exposure (1 otherwise) that every sky multiplies its colour by.

struct Sky {
    inv_view_proj: mat4x4<f32>,
    zenith: vec4<f32>,
    horizon: vec4<f32>,
    ground: vec4<f32>,
};

var<immediate> sky: Sky;
