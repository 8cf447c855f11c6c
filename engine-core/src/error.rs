//! Typed import errors and warnings. Every message names the thing a level designer can find
//! in the file (the mesh, node or image by index and name, the URI) and says what is wrong.

use std::path::PathBuf;

/// Why a file could not be imported. Each cause has its own variant so that tools and tests
/// can match on it.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum ImportError {
    #[error("file not found: {}", path.display())]
    FileNotFound { path: PathBuf },

    #[error("could not read {}: {message}", path.display())]
    Io { path: PathBuf, message: String },

    #[error("the glTF JSON is invalid at line {line}, column {column}: {message}")]
    InvalidJson {
        message: String,
        line: usize,
        column: usize,
    },

    #[error("the GLB container is malformed: {message}")]
    InvalidGlb { message: String },

    #[error("invalid glTF at {path}: {problem}")]
    Validation { path: String, problem: String },

    #[error("the file requires the extension '{name}', which this engine does not support (supported: {supported})")]
    UnsupportedRequiredExtension { name: String, supported: String },

    #[error("buffer {buffer}: URI '{uri}' uses a scheme this engine does not load (only relative file paths and base64 data URIs)")]
    UnsupportedUri { buffer: usize, uri: String },

    /// A relative URI that, once percent-decoded, leaves the asset root (`..`, an absolute
    /// path, a link out of it). Nothing outside was read.
    #[error("{what}: the path '{uri}' leaves the asset root {} (files are read only inside it)", root.display())]
    OutsideAssetRoot {
        what: String,
        uri: String,
        root: PathBuf,
    },

    #[error("buffer {buffer}: the external file '{uri}' was not found (looked for {})", path.display())]
    MissingExternalFile {
        buffer: usize,
        uri: String,
        path: PathBuf,
    },

    #[error("buffer {buffer}: the file refers to the GLB binary chunk, but there is none")]
    MissingBinChunk { buffer: usize },

    #[error("{what}: the data URI is not valid base64 ({message})")]
    InvalidDataUri { what: String, message: String },

    #[error("buffer {buffer}: declares {declared} bytes but only {actual} are available")]
    BufferTooShort {
        buffer: usize,
        declared: u64,
        actual: u64,
    },

    #[error(
        "bufferView {view}: bytes {start}..{end} lie outside buffer {buffer} of {buffer_len} bytes"
    )]
    BufferViewOutOfRange {
        view: usize,
        buffer: usize,
        start: u64,
        end: u64,
        buffer_len: u64,
    },

    #[error("accessor {accessor}: needs bytes up to {needed} of its bufferView, which has only {available}")]
    AccessorOutOfRange {
        accessor: usize,
        needed: u64,
        available: u64,
    },

    #[error("accessor {accessor}: {reason}")]
    InvalidAccessor { accessor: usize, reason: String },

    #[error(
        "accessor {accessor}: reading it would bring the file's decoded geometry to {} MiB, over the budget of {} MiB per file (an accessor shared by several primitives is decoded once for each)", .needed.div_ceil(1 << 20), .budget >> 20
    )]
    GeometryBudget {
        accessor: usize,
        needed: u64,
        budget: u64,
    },

    #[error("accessor {accessor}: contains a NaN or infinite value (element {element})")]
    NonFiniteData { accessor: usize, element: usize },

    #[error("mesh {mesh} ('{name}') primitive {primitive}: {reason}")]
    InvalidPrimitive {
        mesh: usize,
        name: String,
        primitive: usize,
        reason: String,
    },

    #[error("mesh {mesh} ('{name}') primitive {primitive}: index {index} at position {position} is out of range for {vertex_count} vertices")]
    IndexOutOfRange {
        mesh: usize,
        name: String,
        primitive: usize,
        position: usize,
        index: u32,
        vertex_count: usize,
    },

    /// `field` is the glTF property: matrix, translation, rotation or scale.
    #[error("node {node} ('{name}'): its {field} is not finite (a value is beyond the range of 32-bit floats, where the engine keeps transforms)")]
    NonFiniteTransform {
        node: usize,
        name: String,
        field: &'static str,
    },

    #[error("{what}: its extras cannot be read ({message})")]
    InvalidExtras { what: String, message: String },

    /// Every local transform is finite but their product down to this node is not (huge scales
    /// or translations compounding through the hierarchy).
    #[error("node {node} ('{name}'): its world transform overflows (the product of its ancestors' transforms is not finite)")]
    WorldTransformOverflow { node: usize, name: String },

    #[error("node {node} ('{name}') is its own ancestor: the node hierarchy has a cycle")]
    NodeCycle { node: usize, name: String },

    #[error("node {parent} lists node {node} ('{name}') twice in its children; each child may be listed once")]
    DuplicateChild {
        node: usize,
        name: String,
        parent: usize,
    },

    #[error("node {node} ('{name}') has more than one parent (nodes {first} and {second}); glTF requires a tree")]
    NodeHasTwoParents {
        node: usize,
        name: String,
        first: usize,
        second: usize,
    },

    #[error("node {node} ('{name}'): extras.guid {message}")]
    InvalidGuid {
        node: usize,
        name: String,
        message: String,
    },

    #[error(
        "nodes {first} and {second} both have the GUID {guid}; GUIDs must be unique in a file"
    )]
    DuplicateGuid {
        guid: String,
        first: usize,
        second: usize,
    },

    #[error("image {image} ('{uri}'): could not decode: {message}")]
    ImageDecode {
        image: usize,
        uri: String,
        message: String,
    },

    #[error("image {image} ('{uri}'): {message}")]
    ImageSource {
        image: usize,
        uri: String,
        message: String,
    },

    #[error("EXR image {}: {message}", path.display())]
    Exr { path: PathBuf, message: String },
}

/// Something the importer did on the author's behalf, or could not keep. Never silent: the
/// inspect tool prints these.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum ImportWarning {
    /// glTF says flat normals must be computed when NORMAL is absent; the primitive's vertices
    /// were unwelded (3 per triangle) to do so.
    GeneratedFlatNormals { mesh: usize, primitive: usize },
    /// TANGENT was absent on a primitive whose material has a normal map: MikkTSpace tangents
    /// were generated.
    GeneratedTangents { mesh: usize, primitive: usize },
    /// Points and lines are not drawn by this engine; the primitive was not imported.
    SkippedNonTrianglePrimitive {
        mesh: usize,
        primitive: usize,
        mode: String,
    },
    /// A triangle list whose index count is not a multiple of 3: the trailing indices were dropped.
    TruncatedIndices {
        mesh: usize,
        primitive: usize,
        dropped: usize,
    },
    /// A rotation quaternion that was not unit length was normalised (or was zero and became identity).
    NormalisedRotation { node: usize },
    /// A node matrix with shear cannot be decomposed exactly into TRS; the world matrix uses the
    /// authored matrix, the TRS fields are the nearest decomposition.
    MatrixNotTrs { node: usize },
    /// Features this engine does not use yet; the data stays in the file.
    Ignored { what: String, count: usize },
    /// The MOES mask texture samples all its sources with one UV set and transform; a source
    /// with different ones was sampled with the first source's.
    MaskUvMismatch { material: usize, source: String },
    /// The emissive texture was not one hue times a mask; MOES keeps a scalar mask and the
    /// average hue (emission colour).
    EmissiveHueLost { material: usize, max_error: f32 },
    /// An extension used (not required) by the file that this engine ignores.
    UnsupportedExtension { name: String },
    /// A node's `MSFT_lod` came without `extras.MSFT_screencoverage`: its levels switch at
    /// coverages 1/2, 1/4, ... and the last is never culled.
    LodCoverageDefaulted { node: usize },
}

impl std::fmt::Display for ImportWarning {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        use ImportWarning::*;
        match self {
            GeneratedFlatNormals { mesh, primitive } => write!(f, "mesh {mesh} primitive {primitive}: no normals, flat normals generated"),
            GeneratedTangents { mesh, primitive } => write!(f, "mesh {mesh} primitive {primitive}: no tangents for its normal map, MikkTSpace tangents generated"),
            SkippedNonTrianglePrimitive { mesh, primitive, mode } => write!(f, "mesh {mesh} primitive {primitive}: mode {mode} is not drawn, primitive skipped"),
            TruncatedIndices { mesh, primitive, dropped } => write!(f, "mesh {mesh} primitive {primitive}: index count not a multiple of 3, {dropped} trailing indices dropped"),
            NormalisedRotation { node } => write!(f, "node {node}: rotation was not a unit quaternion and was normalised"),
            MatrixNotTrs { node } => write!(f, "node {node}: matrix has shear; TRS is approximate, the world matrix is exact"),
            Ignored { what, count } => write!(f, "{count} {what} ignored (not used by the engine yet)"),
            MaskUvMismatch { material, source } => write!(f, "material {material}: {source} uses other UVs than the mask's first source; sampled with the mask's"),
            EmissiveHueLost { material, max_error } => write!(f, "material {material}: emissive texture has several hues; mask keeps brightness, colour averaged (max error {max_error:.3})"),
            UnsupportedExtension { name } => write!(f, "extension {name} is used by the file but ignored"),
            LodCoverageDefaulted { node } => write!(f, "node {node}: MSFT_lod without extras.MSFT_screencoverage; levels switch at coverage 1/2, 1/4, ... and the last is never culled"),
        }
    }
}
