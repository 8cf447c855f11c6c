//! Accessor reading with every range checked before anything is allocated: the element count
//! declared in the JSON is trusted only once the bytes it needs are known to exist.

use gltf::json;
use gltf::json::accessor::{ComponentType, Type};
use gltf::json::validation::Checked;

use super::buffers::Buffers;
use crate::error::ImportError;

/// Largest element count accepted for an accessor that has no bufferView (its elements are
/// zeros, optionally patched by sparse values), so that a declared count cannot make us
/// allocate without bound.
pub const MAX_DATALESS_ELEMENTS: u64 = 1 << 24;

/// Largest total of decoded accessor data (positions, attributes, indices as `f32` / `u32`)
/// one file may produce: 1 GiB, ~20 million fully attributed vertices. Checked before each
/// accessor is allocated, summed over the file.
pub const MAX_DECODED_BYTES: u64 = 1 << 30;

fn component_size(c: ComponentType) -> usize {
    match c {
        ComponentType::I8 | ComponentType::U8 => 1,
        ComponentType::I16 | ComponentType::U16 => 2,
        ComponentType::U32 | ComponentType::F32 => 4,
    }
}

fn dimensions(t: Type) -> Option<usize> {
    match t {
        Type::Scalar => Some(1),
        Type::Vec2 => Some(2),
        Type::Vec3 => Some(3),
        Type::Vec4 => Some(4),
        // Matrices are not a vertex attribute or index type we read.
        _ => None,
    }
}

fn decode(c: ComponentType, normalized: bool, b: &[u8]) -> f32 {
    match (c, normalized) {
        (ComponentType::F32, _) => f32::from_le_bytes([b[0], b[1], b[2], b[3]]),
        (ComponentType::U8, false) => b[0] as f32,
        (ComponentType::U8, true) => b[0] as f32 / 255.0,
        (ComponentType::I8, false) => b[0] as i8 as f32,
        (ComponentType::I8, true) => (b[0] as i8 as f32 / 127.0).max(-1.0),
        (ComponentType::U16, false) => u16::from_le_bytes([b[0], b[1]]) as f32,
        (ComponentType::U16, true) => u16::from_le_bytes([b[0], b[1]]) as f32 / 65535.0,
        (ComponentType::I16, false) => i16::from_le_bytes([b[0], b[1]]) as f32,
        (ComponentType::I16, true) => (i16::from_le_bytes([b[0], b[1]]) as f32 / 32767.0).max(-1.0),
        (ComponentType::U32, false) => u32::from_le_bytes([b[0], b[1], b[2], b[3]]) as f32,
        (ComponentType::U32, true) => {
            u32::from_le_bytes([b[0], b[1], b[2], b[3]]) as f32 / u32::MAX as f32
        }
    }
}

fn decode_uint(c: ComponentType, b: &[u8]) -> Option<u32> {
    match c {
        ComponentType::U8 => Some(b[0] as u32),
        ComponentType::U16 => Some(u16::from_le_bytes([b[0], b[1]]) as u32),
        ComponentType::U32 => Some(u32::from_le_bytes([b[0], b[1], b[2], b[3]])),
        _ => None,
    }
}

fn invalid(accessor: usize, reason: impl Into<String>) -> ImportError {
    ImportError::InvalidAccessor {
        accessor,
        reason: reason.into(),
    }
}

/// Layout of an accessor once checked against the JSON.
struct Layout<'j> {
    acc: &'j json::Accessor,
    component: ComponentType,
    dims: usize,
    count: usize,
}

fn layout(root: &json::Root, index: usize) -> Result<Layout<'_>, ImportError> {
    let acc = root
        .accessors
        .get(index)
        .ok_or_else(|| invalid(index, "there is no such accessor"))?;
    let component = match acc.component_type {
        Checked::Valid(c) => c.0,
        Checked::Invalid => return Err(invalid(index, "unknown componentType")),
    };
    let dims = match acc.type_ {
        Checked::Valid(t) => dimensions(t).ok_or_else(|| {
            let name = serde_json::to_value(t)
                .ok()
                .and_then(|v| v.as_str().map(str::to_owned))
                .unwrap_or_default();
            invalid(
                index,
                format!("is {name}, but vertex attributes and indices are SCALAR or VEC2..VEC4"),
            )
        })?,
        Checked::Invalid => return Err(invalid(index, "unknown type")),
    };
    let count = acc.count.0;
    if acc.buffer_view.is_none() && count > MAX_DATALESS_ELEMENTS {
        return Err(invalid(
            index,
            format!(
                "{count} elements without a bufferView exceed the limit of {MAX_DATALESS_ELEMENTS}"
            ),
        ));
    }
    Ok(Layout {
        acc,
        component,
        dims,
        count: usize::try_from(count).map_err(|_| invalid(index, "count too large"))?,
    })
}

/// Bytes an accessor decodes to (`f32` or `u32` components).
fn decoded_bytes(l: &Layout) -> u64 {
    (l.count as u64).saturating_mul(l.dims as u64 * 4)
}

/// Checks that `count` elements of `elem` bytes at `offset` with `stride` fit in `len` bytes.
fn check_range(
    accessor: usize,
    offset: u64,
    stride: u64,
    elem: u64,
    count: u64,
    len: u64,
) -> Result<(), ImportError> {
    if count == 0 {
        return Ok(());
    }
    let needed = (count - 1)
        .checked_mul(stride)
        .and_then(|v| v.checked_add(offset))
        .and_then(|v| v.checked_add(elem))
        .unwrap_or(u64::MAX);
    if needed > len {
        return Err(ImportError::AccessorOutOfRange {
            accessor,
            needed,
            available: len,
        });
    }
    Ok(())
}

/// Reads the raw element bytes of an accessor (dense part, then sparse substitution), calling
/// `put(element, bytes_of_that_element)` in order. Once the declared range is known to exist,
/// the decoded size (4 bytes a component) is charged to the file's budget before the first
/// `put` (the callers allocate on it).
fn for_each_element(
    buffers: &mut Buffers,
    index: usize,
    l: &Layout,
    put: &mut dyn FnMut(usize, &[u8]),
) -> Result<(), ImportError> {
    let csize = component_size(l.component);
    let elem = csize * l.dims;
    if let Some(view) = &l.acc.buffer_view {
        let (data, stride) = buffers.view(view.value())?;
        let stride = stride.unwrap_or(elem);
        if stride < elem {
            return Err(invalid(
                index,
                format!("byteStride {stride} is smaller than an element ({elem} bytes)"),
            ));
        }
        let offset = l.acc.byte_offset.map_or(0, |o| o.0);
        check_range(
            index,
            offset,
            stride as u64,
            elem as u64,
            l.count as u64,
            data.len() as u64,
        )?;
        buffers.charge(index, decoded_bytes(l))?;
        let (data, _) = buffers.view(view.value())?;
        for i in 0..l.count {
            let s = offset as usize + i * stride;
            put(i, &data[s..s + elem]);
        }
    } else {
        buffers.charge(index, decoded_bytes(l))?;
        let zeros = vec![0u8; elem];
        for i in 0..l.count {
            put(i, &zeros);
        }
    }
    if let Some(sparse) = &l.acc.sparse {
        let n = sparse.count.0 as usize;
        if n as u64 > l.count as u64 {
            return Err(invalid(
                index,
                format!("sparse count {n} exceeds the accessor's count {}", l.count),
            ));
        }
        let icomp = match sparse.indices.component_type {
            Checked::Valid(c) => c.0,
            Checked::Invalid => return Err(invalid(index, "unknown sparse index componentType")),
        };
        let isize = component_size(icomp);
        let (idata, _) = buffers.view(sparse.indices.buffer_view.value())?;
        let ioff = sparse.indices.byte_offset.0;
        check_range(
            index,
            ioff,
            isize as u64,
            isize as u64,
            n as u64,
            idata.len() as u64,
        )?;
        let mut targets = Vec::with_capacity(n);
        let mut previous: Option<u32> = None;
        for k in 0..n {
            let s = ioff as usize + k * isize;
            let t = decode_uint(icomp, &idata[s..s + isize])
                .ok_or_else(|| invalid(index, "sparse indices must be unsigned"))?;
            if t as usize >= l.count {
                return Err(invalid(
                    index,
                    format!("sparse index {t} is out of range for {} elements", l.count),
                ));
            }
            if previous.is_some_and(|p| t <= p) {
                return Err(invalid(index, "sparse indices must strictly increase"));
            }
            previous = Some(t);
            targets.push(t as usize);
        }
        let (vdata, _) = buffers.view(sparse.values.buffer_view.value())?;
        let voff = sparse.values.byte_offset.0;
        check_range(
            index,
            voff,
            elem as u64,
            elem as u64,
            n as u64,
            vdata.len() as u64,
        )?;
        for (k, &t) in targets.iter().enumerate() {
            let s = voff as usize + k * elem;
            put(t, &vdata[s..s + elem]);
        }
    }
    Ok(())
}

/// Reads a float-valued accessor (float or normalised/plain integers) with `dims` components,
/// checking that every value is finite.
pub(crate) fn read_floats(
    root: &json::Root,
    buffers: &mut Buffers,
    index: usize,
    allowed_dims: &[usize],
) -> Result<(Vec<f32>, usize), ImportError> {
    let l = layout(root, index)?;
    if !allowed_dims.contains(&l.dims) {
        return Err(invalid(
            index,
            format!(
                "has {} components, expected one of {allowed_dims:?}",
                l.dims
            ),
        ));
    }
    let csize = component_size(l.component);
    let (component, normalized, dims) = (l.component, l.acc.normalized, l.dims);
    // Sized from the checked element count: the range check ran before the first element.
    let mut out: Vec<f32> = Vec::new();
    let mut bad: Option<usize> = None;
    let mut put = |i: usize, bytes: &[u8]| {
        if out.is_empty() {
            out.resize(l.count * dims, 0.0);
        }
        for c in 0..dims {
            let v = decode(component, normalized, &bytes[c * csize..(c + 1) * csize]);
            if !v.is_finite() && bad.is_none() {
                bad = Some(i);
            }
            out[i * dims + c] = v;
        }
    };
    for_each_element(buffers, index, &l, &mut put)?;
    if let Some(element) = bad {
        return Err(ImportError::NonFiniteData {
            accessor: index,
            element,
        });
    }
    out.resize(l.count * dims, 0.0);
    Ok((out, dims))
}

/// Reads an index accessor (scalar u8/u16/u32).
pub(crate) fn read_indices(
    root: &json::Root,
    buffers: &mut Buffers,
    index: usize,
) -> Result<Vec<u32>, ImportError> {
    let l = layout(root, index)?;
    if l.dims != 1
        || !matches!(
            l.component,
            ComponentType::U8 | ComponentType::U16 | ComponentType::U32
        )
    {
        return Err(invalid(
            index,
            "indices must be SCALAR unsigned byte, short or int",
        ));
    }
    let component = l.component;
    let mut out: Vec<u32> = Vec::new();
    let mut put = |i: usize, bytes: &[u8]| {
        if out.is_empty() {
            out.resize(l.count, 0);
        }
        out[i] = decode_uint(component, bytes).unwrap_or(0);
    };
    for_each_element(buffers, index, &l, &mut put)?;
    out.resize(l.count, 0);
    Ok(out)
}

/// The element count an accessor declares (for attribute count checks before reading).
pub(crate) fn count(root: &json::Root, index: usize) -> Option<u64> {
    root.accessors.get(index).map(|a| a.count.0)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn normalised_integers_follow_the_spec() {
        // glTF 2.0 3.11: f = max(c / 127, -1) for signed bytes, c / 255 for unsigned.
        assert_eq!(decode(ComponentType::I8, true, &[0x81]), -1.0); // -127
        assert_eq!(decode(ComponentType::I8, true, &[0x80]), -1.0); // -128 clamps
        assert_eq!(decode(ComponentType::I8, true, &[127]), 1.0);
        assert_eq!(decode(ComponentType::U8, true, &[255]), 1.0);
        assert_eq!(decode(ComponentType::U8, true, &[51]), 0.2);
        assert_eq!(decode(ComponentType::U16, true, &[0xff, 0xff]), 1.0);
        assert_eq!(decode(ComponentType::I16, true, &[0x00, 0x80]), -1.0);
        assert_eq!(decode(ComponentType::U16, false, &[0x34, 0x12]), 4660.0);
        assert_eq!(
            decode(ComponentType::F32, false, &1.5f32.to_le_bytes()),
            1.5
        );
    }

    #[test]
    fn range_check_overflow_is_an_error_not_a_wrap() {
        assert!(check_range(0, 0, u64::MAX / 2, 12, 4, 100).is_err());
        assert!(check_range(0, u64::MAX, 12, 12, 1, 100).is_err());
        assert!(check_range(0, 0, 12, 12, 3, 36).is_ok());
        assert!(check_range(0, 4, 12, 12, 3, 36).is_err());
        assert!(check_range(0, 1000, 12, 12, 0, 36).is_ok());
    }

    /// One budget per file: an accessor read again and again (shared by many primitives)
    /// is charged each time, and the read that would pass the budget fails before it
    /// allocates; an out-of-range accessor is still reported as out of range.
    #[test]
    fn decoded_geometry_is_charged_to_one_budget_per_file() {
        let root: json::Root = serde_json::from_value(serde_json::json!({
            "asset": {"version": "2.0"},
            "buffers": [{"byteLength": 12}],
            "bufferViews": [{"buffer": 0, "byteLength": 12}],
            "accessors": [
                {"componentType": 5126, "count": 1000, "type": "VEC3"},
                {"componentType": 5126, "count": 1000, "type": "VEC3", "bufferView": 0}
            ]
        }))
        .unwrap();
        let blob = [0u8; 12];
        let mut b = Buffers::new(&root, None, None, Some(&blob)).with_budget(50_000);
        // 1000 × 3 × 4 = 12,000 bytes a read: four fit, the fifth does not.
        for _ in 0..4 {
            let (v, dims) = read_floats(&root, &mut b, 0, &[3]).unwrap();
            assert_eq!((v.len(), dims), (3000, 3));
            assert!(v.iter().all(|&x| x == 0.0));
        }
        match read_floats(&root, &mut b, 0, &[3]) {
            Err(ImportError::GeometryBudget {
                accessor,
                needed,
                budget,
            }) => {
                assert_eq!((accessor, needed, budget), (0, 60_000, 50_000))
            }
            other => panic!("{other:?}"),
        }
        // The message at the real budget (sizes in MiB, rounded up).
        let e = ImportError::GeometryBudget {
            accessor: 4,
            needed: (1100 << 20) + 1,
            budget: MAX_DECODED_BYTES,
        };
        assert_eq!(
            e.to_string(),
            "accessor 4: reading it would bring the file's decoded geometry to 1101 MiB, over the budget of 1024 MiB per file (an accessor shared by several primitives is decoded once for each)"
        );
        // Declared beyond the data: out of range, whatever the budget.
        let mut fresh = Buffers::new(&root, None, None, Some(&blob));
        assert!(matches!(
            read_floats(&root, &mut fresh, 1, &[3]),
            Err(ImportError::AccessorOutOfRange { .. })
        ));
        // Indices are charged too.
        let idx: json::Root = serde_json::from_value(serde_json::json!({
            "asset": {"version": "2.0"},
            "accessors": [{"componentType": 5125, "count": 26, "type": "SCALAR"}]
        }))
        .unwrap();
        let mut tb = Buffers::new(&idx, None, None, None).with_budget(100);
        assert!(matches!(
            read_indices(&idx, &mut tb, 0),
            Err(ImportError::GeometryBudget { needed: 104, .. })
        ));
        let mut ok = Buffers::new(&idx, None, None, None).with_budget(104);
        assert_eq!(read_indices(&idx, &mut ok, 0).unwrap(), vec![0; 26]);
    }
}
