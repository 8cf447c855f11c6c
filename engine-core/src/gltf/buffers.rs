//! Buffer sources (GLB binary chunk, base64 data URIs, external files) and bufferView slices.
//! Buffers are loaded on first use: a buffer that no imported accessor or image reads (say,
//! animation data) is never read from disk.

use std::path::{Path, PathBuf};

use base64::Engine as _;
use gltf::json;

use crate::error::ImportError;

pub(crate) struct Buffers<'a> {
    root: &'a json::Root,
    base_dir: Option<&'a Path>,
    /// External files must resolve inside this folder (the asset root).
    pub(crate) asset_root: Option<&'a Path>,
    blob: Option<&'a [u8]>,
    /// The GLB binary chunk is borrowed, not copied.
    loaded: Vec<Option<std::borrow::Cow<'a, [u8]>>>,
    /// Bytes of geometry decoded from accessors so far (charged before each allocation).
    decoded: u64,
    budget: u64,
}

impl<'a> Buffers<'a> {
    pub fn new(
        root: &'a json::Root,
        base_dir: Option<&'a Path>,
        asset_root: Option<&'a Path>,
        blob: Option<&'a [u8]>,
    ) -> Self {
        Self {
            root,
            base_dir,
            asset_root: asset_root.or(base_dir),
            blob,
            loaded: vec![None; root.buffers.len()],
            decoded: 0,
            budget: super::accessor::MAX_DECODED_BYTES,
        }
    }

    /// Charges `bytes` of decoded accessor data to the file's budget, before they are
    /// allocated: one budget per file, so neither one huge accessor nor one accessor shared by
    /// many primitives (each decodes its own copy) can exhaust memory.
    pub fn charge(&mut self, accessor: usize, bytes: u64) -> Result<(), ImportError> {
        let needed = self.decoded.saturating_add(bytes);
        if needed > self.budget {
            return Err(ImportError::GeometryBudget {
                accessor,
                needed,
                budget: self.budget,
            });
        }
        self.decoded = needed;
        Ok(())
    }

    #[cfg(test)]
    pub fn with_budget(mut self, budget: u64) -> Self {
        self.budget = budget;
        self
    }

    fn ensure(&mut self, index: usize) -> Result<(), ImportError> {
        if self.loaded.get(index).is_some_and(|b| b.is_some()) {
            return Ok(());
        }
        let buffer = self
            .root
            .buffers
            .get(index)
            .ok_or_else(|| ImportError::Validation {
                path: "bufferViews[].buffer".into(),
                problem: format!("buffer {index}: there is no such buffer"),
            })?;
        let declared = buffer.byte_length.0;
        let data = match buffer.uri.as_deref() {
            None => match self.blob {
                Some(b) => std::borrow::Cow::Borrowed(b),
                None => return Err(ImportError::MissingBinChunk { buffer: index }),
            },
            Some(uri) => load_uri(uri, self.base_dir, self.asset_root)
                .map(std::borrow::Cow::Owned)
                .map_err(|e| e.into_error(index, uri))?,
        };
        if (data.len() as u64) < declared {
            return Err(ImportError::BufferTooShort {
                buffer: index,
                declared,
                actual: data.len() as u64,
            });
        }
        self.loaded[index] = Some(data);
        Ok(())
    }

    /// The bytes of a bufferView (range-checked) and its stride.
    pub fn view(&mut self, view_index: usize) -> Result<(&[u8], Option<usize>), ImportError> {
        let view =
            self.root
                .buffer_views
                .get(view_index)
                .ok_or_else(|| ImportError::Validation {
                    path: "accessors[].bufferView".into(),
                    problem: format!("bufferView {view_index}: there is no such bufferView"),
                })?;
        let buffer = view.buffer.value();
        self.ensure(buffer)?;
        let data = self.loaded[buffer].as_deref().unwrap_or_default();
        let start = view.byte_offset.map_or(0, |o| o.0);
        let end = start.saturating_add(view.byte_length.0);
        if end > data.len() as u64 {
            return Err(ImportError::BufferViewOutOfRange {
                view: view_index,
                buffer,
                start,
                end,
                buffer_len: data.len() as u64,
            });
        }
        Ok((
            &data[start as usize..end as usize],
            view.byte_stride.map(|s| s.0),
        ))
    }
}

pub(crate) enum UriError {
    Unsupported,
    /// The decoded path leaves the asset root (`..`, an absolute path): nothing was read.
    OutsideRoot(String, PathBuf),
    NotFound(PathBuf),
    Io(PathBuf, String),
    Base64(String),
}

impl UriError {
    pub fn into_error(self, buffer: usize, uri: &str) -> ImportError {
        match self {
            UriError::Unsupported => ImportError::UnsupportedUri {
                buffer,
                uri: shorten(uri),
            },
            UriError::NotFound(path) => ImportError::MissingExternalFile {
                buffer,
                uri: uri.to_string(),
                path,
            },
            UriError::Io(path, message) => ImportError::Io { path, message },
            UriError::OutsideRoot(decoded, root) => ImportError::OutsideAssetRoot {
                what: format!("buffer {buffer}"),
                uri: decoded,
                root,
            },
            UriError::Base64(message) => ImportError::InvalidDataUri {
                what: format!("buffer {buffer}"),
                message,
            },
        }
    }
}

/// A URI for messages: data URIs are cut after their header.
pub(crate) fn shorten(uri: &str) -> String {
    if uri.starts_with("data:") {
        let head: String = uri.chars().take_while(|&c| c != ',').take(64).collect();
        format!("{head},...")
    } else {
        uri.to_string()
    }
}

/// Reads a data URI (`data:<mime>;base64,<payload>`) or a relative file path.
/// A base64 decoding error in plain words (the decoder says "Invalid symbol 33, offset 0.").
fn base64_words(e: &base64::DecodeError) -> String {
    match e {
        base64::DecodeError::InvalidByte(at, b) => {
            format!("character {:?} at position {at} is not base64", *b as char)
        }
        base64::DecodeError::InvalidLength(n) => {
            format!("{n} base64 characters cannot be a whole number of bytes")
        }
        base64::DecodeError::InvalidLastSymbol(at, b) => {
            format!(
                "the last character, {:?} at position {at}, leaves stray bits",
                *b as char
            )
        }
        base64::DecodeError::InvalidPadding => "its '=' padding is wrong".into(),
    }
}

pub(crate) fn load_uri(
    uri: &str,
    base_dir: Option<&Path>,
    root: Option<&Path>,
) -> Result<Vec<u8>, UriError> {
    if let Some(rest) = uri.strip_prefix("data:") {
        let (header, payload) = rest
            .split_once(',')
            .ok_or_else(|| UriError::Base64("it has no ',' between header and data".into()))?;
        if !header.ends_with(";base64") {
            return Err(UriError::Base64(format!(
                "only base64 data URIs are supported (its header is '{header}')"
            )));
        }
        return base64::engine::general_purpose::STANDARD
            .decode(payload.trim_end())
            .map_err(|e| UriError::Base64(base64_words(&e)));
    }
    // Any other scheme (http:, file:, ...) and absolute paths are refused: a level must be
    // relocatable, and the engine loads nothing from the network.
    let has_scheme = uri.split_once(':').is_some_and(|(s, _)| {
        !s.is_empty()
            && s.chars()
                .all(|c| c.is_ascii_alphanumeric() || "+-.".contains(c))
    });
    if has_scheme || uri.starts_with('/') || uri.starts_with('\\') || uri.is_empty() {
        return Err(UriError::Unsupported);
    }
    // The checks apply to the decoded path: `%2F..%2F` is `/../`.
    let decoded = percent_decode(uri);
    let Some(base) = base_dir else {
        return Err(UriError::NotFound(PathBuf::from(&decoded)));
    };
    let root = root.unwrap_or(base);
    let path = confine(&decoded, base, root)?;
    if !path.is_file() {
        return Err(UriError::NotFound(path));
    }
    // Symbolic links may still lead out: compare the real paths too.
    if let (Ok(real), Ok(real_root)) = (path.canonicalize(), root.canonicalize()) {
        if !real.starts_with(&real_root) {
            return Err(UriError::OutsideRoot(decoded, root.to_path_buf()));
        }
    }
    std::fs::read(&path).map_err(|e| UriError::Io(path, e.to_string()))
}

/// `base/decoded`, lexically normalised, if it stays inside `root` (both normalised the same
/// way): no absolute path, no drive or root component, no NUL, and no `..` that climbs out.
fn confine(decoded: &str, base: &Path, root: &Path) -> Result<PathBuf, UriError> {
    use std::path::Component;
    let outside = || UriError::OutsideRoot(decoded.to_string(), root.to_path_buf());
    if decoded.contains('\0') || decoded.starts_with('/') || decoded.starts_with('\\') {
        return Err(outside());
    }
    let normal = |p: &Path| -> Option<Vec<std::ffi::OsString>> {
        let mut out: Vec<std::ffi::OsString> = Vec::new();
        for c in p.components() {
            match c {
                Component::Normal(n) => out.push(n.to_os_string()),
                Component::CurDir => {}
                Component::ParentDir => {
                    out.pop()?;
                }
                Component::RootDir => out.push("/".into()),
                Component::Prefix(_) => return None,
            }
        }
        Some(out)
    };
    let rel = Path::new(decoded);
    if rel.is_absolute()
        || rel
            .components()
            .any(|c| matches!(c, Component::RootDir | Component::Prefix(_)))
    {
        return Err(outside());
    }
    let absolute = |p: &Path| {
        if p.is_absolute() {
            p.to_path_buf()
        } else {
            std::env::current_dir().unwrap_or_default().join(p)
        }
    };
    let full = normal(&absolute(&base.join(rel))).ok_or_else(outside)?;
    let root_n = normal(&absolute(root)).ok_or_else(outside)?;
    if full.len() < root_n.len() || full[..root_n.len()] != root_n[..] {
        return Err(outside());
    }
    Ok(base.join(rel))
}

/// Decodes `%XX` escapes (URIs in glTF are RFC 3986; spaces arrive as `%20`). Invalid escapes
/// are kept literally.
pub(crate) fn percent_decode(s: &str) -> String {
    let bytes = s.as_bytes();
    let mut out = Vec::with_capacity(bytes.len());
    let mut i = 0;
    while i < bytes.len() {
        if bytes[i] == b'%' && i + 2 < bytes.len() {
            let hex = |b: u8| (b as char).to_digit(16);
            if let (Some(h), Some(l)) = (hex(bytes[i + 1]), hex(bytes[i + 2])) {
                out.push((h * 16 + l) as u8);
                i += 3;
                continue;
            }
        }
        out.push(bytes[i]);
        i += 1;
    }
    String::from_utf8_lossy(&out).into_owned()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn percent_decoding() {
        assert_eq!(percent_decode("my%20file.bin"), "my file.bin");
        assert_eq!(percent_decode("a%2"), "a%2");
        assert_eq!(percent_decode("%zz%41"), "%zzA");
        assert_eq!(percent_decode("%"), "%");
        assert_eq!(percent_decode("x%41"), "xA");
    }

    #[test]
    fn data_uris() {
        assert_eq!(
            load_uri("data:application/octet-stream;base64,AAEC", None, None).ok(),
            Some(vec![0, 1, 2])
        );
        assert!(matches!(
            load_uri("data:application/octet-stream;base64,@@@", None, None),
            Err(UriError::Base64(_))
        ));
        assert!(matches!(
            load_uri("data:text/plain,hello", None, None),
            Err(UriError::Base64(_))
        ));
        assert!(matches!(
            load_uri("data:nocomma", None, None),
            Err(UriError::Base64(_))
        ));
        assert!(matches!(
            load_uri("http://example.com/a.bin", None, None),
            Err(UriError::Unsupported)
        ));
        assert!(matches!(
            load_uri("/etc/passwd", None, None),
            Err(UriError::Unsupported)
        ));
        assert!(matches!(
            load_uri("a.bin", Some(Path::new("/nonexistent-dir")), None),
            Err(UriError::NotFound(_))
        ));
        assert_eq!(
            shorten("data:application/octet-stream;base64,AAAAAAAA"),
            "data:application/octet-stream;base64,..."
        );
    }
}
