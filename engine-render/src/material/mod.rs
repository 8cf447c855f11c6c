//! Materials: kinds registered by name ([`kind`]), the shader registry and its variants
//! ([`library`], [`variant`], [`shader`]), and their GPU side ([`gpu`], vertex layouts).

pub mod generator_energy;
pub mod gpu;
pub mod kind;
pub mod library;
pub mod shader;
pub mod variant;
pub(crate) mod vertex;

pub use generator_energy::{GeneratorEnergy, GeneratorParams};
pub use gpu::{MaterialData, MaterialEditError};
pub use kind::{
    Blend, Cull, KindId, MaterialKind, MaterialRegistry, PassTag, PipelineState, Queue,
    VertexInputs,
};
pub use library::{ShaderDesc, ShaderLibrary};
pub use variant::{GlobalAxis, Keyword, Keywords};
