//! Helpers shared by the integration tests: paths to the bundled samples, and a tiny builder
//! that writes handcrafted glTF/GLB files from JSON plus a binary buffer.
#![allow(dead_code)]

use std::path::{Path, PathBuf};

use base64::Engine as _;
use serde_json::{json, Value};

pub fn assets() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../test-assets")
}

pub fn sample(rel: &str) -> PathBuf {
    assets().join("gltf").join(rel)
}

/// A fresh empty folder for one test.
pub fn temp_dir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("alone-core-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// Accumulates a binary buffer with bufferViews and accessors.
#[derive(Default)]
pub struct Bin {
    pub data: Vec<u8>,
    pub views: Vec<Value>,
    pub accessors: Vec<Value>,
}

impl Bin {
    fn align(&mut self) {
        while self.data.len() % 4 != 0 {
            self.data.push(0);
        }
    }

    pub fn view(&mut self, bytes: &[u8]) -> usize {
        self.align();
        let offset = self.data.len();
        self.data.extend_from_slice(bytes);
        self.views
            .push(json!({"buffer": 0, "byteOffset": offset, "byteLength": bytes.len()}));
        self.views.len() - 1
    }

    pub fn accessor(&mut self, view: usize, component: u32, ty: &str, count: usize) -> usize {
        self.accessors.push(
            json!({"bufferView": view, "componentType": component, "type": ty, "count": count}),
        );
        self.accessors.len() - 1
    }

    pub fn vec3(&mut self, v: &[[f32; 3]]) -> usize {
        let bytes: Vec<u8> = v.iter().flatten().flat_map(|f| f.to_le_bytes()).collect();
        let view = self.view(&bytes);
        let (mut lo, mut hi) = ([f32::MAX; 3], [f32::MIN; 3]);
        for p in v {
            for k in 0..3 {
                lo[k] = lo[k].min(p[k]);
                hi[k] = hi[k].max(p[k]);
            }
        }
        let a = self.accessor(view, 5126, "VEC3", v.len());
        self.accessors[a]["min"] = json!(lo);
        self.accessors[a]["max"] = json!(hi);
        a
    }

    pub fn vec2(&mut self, v: &[[f32; 2]]) -> usize {
        let bytes: Vec<u8> = v.iter().flatten().flat_map(|f| f.to_le_bytes()).collect();
        let view = self.view(&bytes);
        self.accessor(view, 5126, "VEC2", v.len())
    }

    pub fn indices_u16(&mut self, v: &[u16]) -> usize {
        let bytes: Vec<u8> = v.iter().flat_map(|f| f.to_le_bytes()).collect();
        let view = self.view(&bytes);
        self.accessor(view, 5123, "SCALAR", v.len())
    }

    /// Adds bufferViews/accessors/buffers to `doc`, the buffer as a data URI.
    pub fn embed(&self, doc: &mut Value) {
        let uri = format!(
            "data:application/octet-stream;base64,{}",
            base64::engine::general_purpose::STANDARD.encode(&self.data)
        );
        doc["buffers"] = json!([{"uri": uri, "byteLength": self.data.len()}]);
        doc["bufferViews"] = json!(self.views);
        doc["accessors"] = json!(self.accessors);
    }

    /// Adds the views/accessors and an external buffer file `name` written into `dir`.
    pub fn external(&self, doc: &mut Value, dir: &Path, name: &str) {
        std::fs::write(dir.join(name), &self.data).unwrap();
        doc["buffers"] = json!([{"uri": name, "byteLength": self.data.len()}]);
        doc["bufferViews"] = json!(self.views);
        doc["accessors"] = json!(self.accessors);
    }

    /// A GLB container: JSON chunk + BIN chunk holding this buffer.
    pub fn glb(&self, doc: &mut Value) -> Vec<u8> {
        doc["buffers"] = json!([{"byteLength": self.data.len()}]);
        doc["bufferViews"] = json!(self.views);
        doc["accessors"] = json!(self.accessors);
        glb_bytes(doc, &self.data)
    }
}

pub fn glb_bytes(doc: &Value, bin: &[u8]) -> Vec<u8> {
    engine_core::gltf::glb_bytes(&serde_json::to_vec(doc).unwrap(), bin)
}

/// A unit quad in the XY plane (facing +Z) with UVs, as one indexed primitive.
pub fn quad(bin: &mut Bin, with_normals: bool) -> Value {
    let pos = bin.vec3(&[[0., 0., 0.], [1., 0., 0.], [1., 1., 0.], [0., 1., 0.]]);
    let uv = bin.vec2(&[[0., 1.], [1., 1.], [1., 0.], [0., 0.]]);
    let idx = bin.indices_u16(&[0, 1, 2, 0, 2, 3]);
    let mut attributes = json!({"POSITION": pos, "TEXCOORD_0": uv});
    if with_normals {
        attributes["NORMAL"] = json!(bin.vec3(&[[0., 0., 1.]; 4]));
    }
    json!({"attributes": attributes, "indices": idx})
}

/// A solid-colour PNG, base64 data URI.
pub fn png_uri(w: u32, h: u32, f: impl Fn(u32, u32) -> [u8; 4]) -> String {
    format!(
        "data:image/png;base64,{}",
        base64::engine::general_purpose::STANDARD.encode(png_bytes(w, h, f))
    )
}

pub fn png_bytes(w: u32, h: u32, f: impl Fn(u32, u32) -> [u8; 4]) -> Vec<u8> {
    let img = image::RgbaImage::from_fn(w, h, |x, y| image::Rgba(f(x, y)));
    let mut out = Vec::new();
    img.write_to(&mut std::io::Cursor::new(&mut out), image::ImageFormat::Png)
        .unwrap();
    out
}

pub fn load_json(doc: &Value) -> Result<engine_core::SceneAsset, engine_core::ImportError> {
    engine_core::gltf::load_slice(&serde_json::to_vec(doc).unwrap(), None, "test.gltf")
}

/// A valid file: one node (named `Crate`) drawing a quad mesh (`Quad`) with normals and UVs,
/// and its buffer (embed it, or put it in a GLB).
pub fn good() -> (Value, Bin) {
    let mut bin = Bin::default();
    let prim = quad(&mut bin, true);
    let doc = json!({
        "asset": {"version": "2.0"},
        "scenes": [{"nodes": [0]}],
        "nodes": [{"name": "Crate", "mesh": 0}],
        "meshes": [{"name": "Quad", "primitives": [prim]}],
    });
    (doc, bin)
}

/// The good file with its buffer embedded, edited by `edit`, imported.
pub fn embedded(
    edit: impl FnOnce(&mut Value),
) -> Result<engine_core::SceneAsset, engine_core::ImportError> {
    let (mut doc, bin) = good();
    bin.embed(&mut doc);
    edit(&mut doc);
    load_json(&doc)
}
