//! WGSL shaders compiled to SPIR-V with naga, for raw Vulkan: the WebGPU Y flip is off
//! (vulkan-notes.md), errors carry file:line:column.

use naga::back::spv;
use naga::valid::{Capabilities, ValidationFlags, Validator};

#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{file}:{line}:{column}: {message}")]
pub struct ShaderError {
    pub file: String,
    /// 1-based; 0 when the error has no location.
    pub line: u32,
    pub column: u32,
    pub message: String,
}

/// A compiled module: SPIR-V words and the entry points it has.
#[derive(Debug, Clone)]
pub struct CompiledShader {
    pub spirv: Vec<u32>,
    pub entry_points: Vec<(naga::ShaderStage, String)>,
}

fn error(file: &str, loc: Option<naga::SourceLocation>, message: String) -> ShaderError {
    let (line, column) = loc.map_or((0, 0), |l| (l.line_number, l.line_position));
    ShaderError {
        file: file.to_string(),
        line,
        column,
        message,
    }
}

/// Every index a shader computes stays inside what it indexes, whatever the data says: an
/// array, vector or matrix index (local, uniform or storage; runtime-sized arrays against
/// their bound length) is clamped to the last element, and an image load outside the image
/// (or its mips, layers, samples) reads zero. Vulkan leaves an out-of-range access undefined
/// unless the device enables robust buffer access, and lavapipe reads whatever memory lies
/// there (a crash, not a wrong pixel); a bad light index or a stale count in a buffer must
/// cost at most a wrong pixel on every driver. The cost is a clamp per dynamic index.
pub const BOUNDS_CHECKS: naga::proc::BoundsCheckPolicies = naga::proc::BoundsCheckPolicies {
    index: naga::proc::BoundsCheckPolicy::Restrict,
    buffer: naga::proc::BoundsCheckPolicy::Restrict,
    image_load: naga::proc::BoundsCheckPolicy::ReadZeroSkipWrite,
    binding_array: naga::proc::BoundsCheckPolicy::Restrict,
};

/// Parses, validates and writes `source` (named `file` in errors) as SPIR-V 1.3.
pub fn compile(file: &str, source: &str) -> Result<CompiledShader, ShaderError> {
    let module = naga::front::wgsl::parse_str(source)
        .map_err(|e| error(file, e.location(source), e.message().to_string()))?;
    let info = Validator::new(
        ValidationFlags::all(),
        Capabilities::IMMEDIATES | Capabilities::MULTISAMPLED_SHADING,
    )
    .validate(&module)
    .map_err(|e| {
        // The innermost span (the offending expression, not the enclosing function), and
        // the whole chain of causes.
        let loc = e.spans().last().map(|(span, _)| span.location(source));
        let mut message = e.as_inner().to_string();
        let mut cause = std::error::Error::source(e.as_inner());
        while let Some(c) = cause {
            message.push_str(": ");
            message.push_str(&c.to_string());
            cause = c.source();
        }
        error(file, loc, message)
    })?;
    let mut options = spv::Options {
        lang_version: (1, 3),
        bounds_check_policies: BOUNDS_CHECKS,
        ..Default::default()
    };
    // Raw Vulkan: no WebGPU coordinate flip.
    options
        .flags
        .remove(spv::WriterFlags::ADJUST_COORDINATE_SPACE);
    let spirv = spv::write_vec(&module, &info, &options, None)
        .map_err(|e| error(file, None, e.to_string()))?;
    let entry_points = module
        .entry_points
        .iter()
        .map(|e| (e.stage, e.name.clone()))
        .collect();
    Ok(CompiledShader {
        spirv,
        entry_points,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn compiles_and_reports_errors_with_locations() {
        let ok = compile(
            "t.wgsl",
            "@vertex fn vs(@builtin(vertex_index) i: u32) -> @builtin(position) vec4<f32> { return vec4<f32>(f32(i), 0.0, 0.0, 1.0); }",
        )
        .unwrap();
        assert_eq!(ok.spirv[0], 0x0723_0203, "SPIR-V magic");
        assert_eq!(
            ok.entry_points,
            vec![(naga::ShaderStage::Vertex, "vs".to_string())]
        );
        let e = compile("bad.wgsl", "fn f() -> f32 {\n  return 1.0 +;\n}").unwrap_err();
        assert_eq!((e.file.as_str(), e.line), ("bad.wgsl", 2), "{e}");
        assert!(e.column > 0);
        let e = compile("types.wgsl", "fn f() -> f32 {\n  return 1u;\n}").unwrap_err();
        assert_eq!(e.line, 2, "{e}");
        assert!(e.to_string().starts_with("types.wgsl:2:"), "{e}");
    }
}
