//! Materials: kinds registered by name ([`kind`]), the shader registry and its variants
//! ([`library`], [`variant`], [`shader`]), and their GPU side ([`gpu`], vertex layouts).

pub mod emission_gradient;
pub mod generator_energy;
pub mod gpu;
pub mod ice;
pub mod kind;
pub mod library;
pub mod params;
pub mod shader;
pub mod triplanar;
pub mod variant;
pub(crate) mod vertex;

pub use emission_gradient::{Along, EmissionGradient, GradientParams};
pub use generator_energy::{GeneratorEnergy, GeneratorParams};
pub use gpu::{MaterialData, MaterialEditError};
pub use ice::{Ice, IceParams};
pub use kind::{
    Blend, Cull, KindId, MaterialKind, MaterialRegistry, PassTag, PipelineState, Queue,
    VertexInputs,
};
pub use library::{ShaderDesc, ShaderLibrary};
pub use params::{Params, Switch};
pub use triplanar::{Space, Triplanar, TriplanarParams};
pub use variant::{GlobalAxis, Keyword, Keywords};
