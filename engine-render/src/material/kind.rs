//! Material kinds: what a material's `extras.shader` name means. Lit, Unlit and the magenta
//! error shader are registered exactly as a user's kind is (a user kind is one file with an
//! `impl MaterialKind` and one [`MaterialRegistry::register`] line; tests/extend.rs does it
//! from outside the crate). A kind supplies its name, shader (with its keyword axes), queue,
//! pipeline state per pass tag, textures (through its keywords) and parameter block.

use std::sync::Arc;

use engine_core::scene::{AlphaMode, Material};

use super::gpu::MaterialData;
use super::library::{builtin, ShaderDesc};

/// The passes a material can be drawn in. Forward exists today; the shadow work adds the
/// casters and depth-only passes, and a kind answers `None` for a pass it is not drawn in.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum PassTag {
    Forward,
    ShadowCaster,
    DepthOnly,
}

/// The render queue of a material.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Queue {
    /// State-sorted, front to back, depth written.
    Opaque,
    /// Back to front after the sky, blended.
    Transparent,
    /// Kinds the renderer does not know: magenta in development builds (internal).
    Unsupported,
}

/// Colour blending of a pipeline.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Blend {
    /// Replace.
    Opaque,
    /// Straight alpha: `src·a + dst·(1 − a)`.
    Alpha,
    /// Premultiplied alpha: `src + dst·(1 − a)`.
    Premultiplied,
    /// Additive (HDR glow): `src·a + dst`.
    Additive,
}

/// Which faces are culled.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Cull {
    /// Back faces, unless the material is double-sided (glTF's rule).
    Material,
    Back,
    Front,
    None,
}

/// The fixed-function state a kind asks for in one pass.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct PipelineState {
    pub blend: Blend,
    pub cull: Cull,
    pub depth_write: bool,
}

impl PipelineState {
    pub const OPAQUE: PipelineState = PipelineState {
        blend: Blend::Opaque,
        cull: Cull::Material,
        depth_write: true,
    };
    pub const TRANSPARENT: PipelineState = PipelineState {
        blend: Blend::Alpha,
        cull: Cull::Material,
        depth_write: false,
    };
}

/// Which vertex streams a kind's shader reads.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum VertexInputs {
    /// Position, normal and what the variant's keywords add (UVs, tangents, colours).
    Streams,
    /// Position only (the error shader).
    PositionOnly,
}

/// A kind of material, chosen by the material's `extras.shader` name.
pub trait MaterialKind: Send + Sync {
    /// The `extras.shader` string that selects this kind.
    fn name(&self) -> &'static str;

    /// Its shader; `keywords` are the material toggles it reacts to, and its textures are
    /// those its keywords read (base, normal, mask maps: set 1).
    fn shader(&self) -> ShaderDesc;

    fn queue(&self, m: &Material) -> Queue {
        if m.alpha_mode == AlphaMode::Blend {
            Queue::Transparent
        } else {
            Queue::Opaque
        }
    }

    /// The state in pass `pass`, or None when the kind is not drawn there. By default opaque
    /// materials cast shadows (drawn by the engine's depth-only caster shader, with the
    /// material's culling) and transparent ones do not.
    fn state(&self, pass: PassTag, m: &Material) -> Option<PipelineState> {
        match pass {
            PassTag::Forward => Some(if self.queue(m) == Queue::Transparent {
                PipelineState::TRANSPARENT
            } else {
                PipelineState::OPAQUE
            }),
            PassTag::ShadowCaster => {
                (self.queue(m) == Queue::Opaque).then_some(PipelineState::OPAQUE)
            }
            PassTag::DepthOnly => None,
        }
    }

    /// Whether `m`'s parameters (its `extras`) are ones this kind can draw: an error says
    /// which parameter and why (the renderer adds the material's name). Called before
    /// `parameters`, when a scene is added and when a material is edited.
    fn check(&self, _m: &Material) -> Result<(), String> {
        Ok(())
    }

    /// The parameter block the shader reads from the material buffer.
    fn parameters(&self, m: &Material) -> MaterialData {
        MaterialData::from_material(m)
    }

    fn vertex_inputs(&self) -> VertexInputs {
        VertexInputs::Streams
    }
}

/// The standard physically based surface (the source's Lit).
pub struct Lit;

impl MaterialKind for Lit {
    fn name(&self) -> &'static str {
        "Lit"
    }
    fn shader(&self) -> ShaderDesc {
        builtin::LIT
    }
}

/// Base colour only (glTF KHR_materials_unlit).
pub struct Unlit;

impl MaterialKind for Unlit {
    fn name(&self) -> &'static str {
        "Unlit"
    }
    fn shader(&self) -> ShaderDesc {
        builtin::UNLIT
    }
}

/// Flat magenta for materials whose kind the renderer does not have (development builds).
pub struct ErrorKind;

impl MaterialKind for ErrorKind {
    fn name(&self) -> &'static str {
        "(error)"
    }
    fn shader(&self) -> ShaderDesc {
        builtin::ERROR
    }
    fn queue(&self, _: &Material) -> Queue {
        Queue::Unsupported
    }
    fn state(&self, pass: PassTag, _: &Material) -> Option<PipelineState> {
        (pass == PassTag::Forward).then_some(PipelineState {
            blend: Blend::Opaque,
            cull: Cull::None,
            depth_write: true,
        })
    }
    fn vertex_inputs(&self) -> VertexInputs {
        VertexInputs::PositionOnly
    }
}

/// An index into a [`MaterialRegistry`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct KindId(pub(crate) u32);

/// The kinds a renderer knows, by name.
#[derive(Clone)]
pub struct MaterialRegistry {
    kinds: Vec<Arc<dyn MaterialKind>>,
}

impl std::fmt::Debug for MaterialRegistry {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_list()
            .entries(self.kinds.iter().map(|k| k.name()))
            .finish()
    }
}

impl Default for MaterialRegistry {
    /// The engine's kinds: the error shader, Lit, Unlit, and the source's special shaders
    /// (each a file of its own, registered here as a user's kind would be).
    fn default() -> Self {
        let mut r = MaterialRegistry { kinds: Vec::new() };
        r.kinds.push(Arc::new(ErrorKind));
        r.register(Arc::new(Lit));
        r.register(Arc::new(Unlit));
        r.register(Arc::new(super::generator_energy::GeneratorEnergy));
        r.register(Arc::new(super::ice::Ice));
        r.register(Arc::new(super::emission_gradient::EmissionGradient));
        for v in [
            super::triplanar::Variant::Simple,
            super::triplanar::Variant::Normal,
            super::triplanar::Variant::Vegetation,
            super::triplanar::Variant::Environment,
        ] {
            r.register(Arc::new(super::triplanar::Triplanar(v)));
        }
        r
    }
}

impl MaterialRegistry {
    /// The kind of unknown names.
    pub const ERROR: KindId = KindId(0);

    /// Adds `kind` (a kind of the same name is replaced: the last registration wins).
    pub fn register(&mut self, kind: Arc<dyn MaterialKind>) -> KindId {
        if let Some(i) = self
            .kinds
            .iter()
            .skip(1)
            .position(|k| k.name() == kind.name())
        {
            self.kinds[i + 1] = kind;
            return KindId(i as u32 + 1);
        }
        self.kinds.push(kind);
        KindId(self.kinds.len() as u32 - 1)
    }

    /// The kind `m` asks for: its `extras.shader` name, else Unlit for KHR_materials_unlit,
    /// else Lit. None when no kind has that name.
    pub fn kind_of(&self, m: &Material) -> Option<KindId> {
        let name = m
            .shader
            .as_deref()
            .unwrap_or(if m.unlit { "Unlit" } else { "Lit" });
        self.kinds
            .iter()
            .skip(1)
            .position(|k| k.name() == name)
            .map(|i| KindId(i as u32 + 1))
    }

    pub fn get(&self, id: KindId) -> &dyn MaterialKind {
        self.kinds[id.0 as usize].as_ref()
    }

    /// The registered names (without the error kind).
    pub fn names(&self) -> Vec<&'static str> {
        self.kinds.iter().skip(1).map(|k| k.name()).collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_select_kinds_and_unknown_names_have_none() {
        let r = MaterialRegistry::default();
        let m = |shader: Option<&str>, unlit: bool| Material {
            shader: shader.map(str::to_string),
            unlit,
            ..Default::default()
        };
        assert_eq!(r.get(r.kind_of(&m(None, false)).unwrap()).name(), "Lit");
        assert_eq!(r.get(r.kind_of(&m(None, true)).unwrap()).name(), "Unlit");
        assert_eq!(
            r.get(r.kind_of(&m(Some("Unlit"), false)).unwrap()).name(),
            "Unlit"
        );
        assert_eq!(r.kind_of(&m(Some("NoSuchShader"), false)), None);
        // The error kind is not reachable by name.
        assert_eq!(r.kind_of(&m(Some("(error)"), false)), None);
        assert_eq!(
            r.names(),
            [
                "Lit",
                "Unlit",
                "GeneratorEnergy",
                "Ice",
                "EmissionGradient",
                "Triplanar",
                "TriplanarNormal",
                "TriplanarVegetation",
                "TriplanarEnvironment"
            ]
        );
        let blend = Material {
            alpha_mode: AlphaMode::Blend,
            ..Default::default()
        };
        assert_eq!(Lit.queue(&blend), Queue::Transparent);
        assert_eq!(
            Lit.state(PassTag::Forward, &blend),
            Some(PipelineState::TRANSPARENT)
        );
        assert_eq!(Lit.state(PassTag::ShadowCaster, &blend), None);
    }
}
