//! Stable 128-bit identifiers for everything a scene can reference.
//!
//! A node's GUID comes from its glTF `extras.guid` when the author wrote one (the usual
//! `8-4-4-4-12` hexadecimal form); otherwise it is derived with [`Guid::derive`] from the
//! file's identity (its file name) and the node's path of names, so that re-importing the same
//! file gives the same GUIDs. The hash is FNV-1a with 128 bits, written here so that it never
//! changes with a compiler or a dependency.

use std::fmt;
use std::str::FromStr;

#[derive(Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Default)]
pub struct Guid(pub u128);

const FNV_OFFSET: u128 = 0x6c62272e07bb014262b821756295c58d;
const FNV_PRIME: u128 = 0x0000000001000000000000000000013B;

impl Guid {
    pub const NIL: Guid = Guid(0);

    /// FNV-1a 128 of the parts, each followed by a 0 byte so that ("ab","c") != ("a","bc").
    pub fn derive(parts: &[&str]) -> Guid {
        let mut h = GuidHasher::new();
        for part in parts {
            h.update(part.as_bytes());
            h.end_part();
        }
        Guid(h.0)
    }
}

/// [`Guid::derive`] fed piece by piece: a state can be cloned and continued, so that the GUIDs
/// of a deep hierarchy's paths are derived in time linear in the names, each child continuing
/// its parent's state (`GuidHasher::new()` has already absorbed the "alone-guid-v1" prefix).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct GuidHasher(u128);

impl Default for GuidHasher {
    fn default() -> Self {
        Self::new()
    }
}

impl GuidHasher {
    pub fn new() -> GuidHasher {
        let mut h = GuidHasher(FNV_OFFSET);
        h.update(b"alone-guid-v1");
        h.end_part();
        h
    }

    pub fn update(&mut self, bytes: &[u8]) {
        for &b in bytes {
            self.0 ^= b as u128;
            self.0 = self.0.wrapping_mul(FNV_PRIME);
        }
    }

    /// The zero byte that ends a part.
    pub fn end_part(&mut self) {
        self.update(&[0]);
    }

    /// The GUID of what was fed, with the current part ended.
    pub fn finish(mut self) -> Guid {
        self.end_part();
        Guid(self.0)
    }
}

impl fmt::Display for Guid {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let v = self.0;
        write!(
            f,
            "{:08x}-{:04x}-{:04x}-{:04x}-{:012x}",
            (v >> 96) as u32,
            (v >> 80) as u16,
            (v >> 64) as u16,
            (v >> 48) as u16,
            (v & 0xffff_ffff_ffff) as u64
        )
    }
}

impl fmt::Debug for Guid {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "Guid({self})")
    }
}

/// Why a string is not a GUID.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("'{0}' is not a GUID: expected 32 hexadecimal digits as 8-4-4-4-12, e.g. 67e55044-10b1-426f-9247-bb680e5fe0c8")]
pub struct ParseGuidError(pub String);

impl FromStr for Guid {
    type Err = ParseGuidError;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        let err = || ParseGuidError(s.to_string());
        let groups: Vec<&str> = s.split('-').collect();
        let lens = [8, 4, 4, 4, 12];
        if groups.len() != 5 || groups.iter().zip(lens).any(|(g, l)| g.len() != l) {
            return Err(err());
        }
        let mut v: u128 = 0;
        for c in groups.concat().chars() {
            let d = c.to_digit(16).ok_or_else(err)?;
            v = (v << 4) | d as u128;
        }
        Ok(Guid(v))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_incremental_hasher_derives_the_same_guids() {
        let mut h = GuidHasher::new();
        h.update(b"level.gltf");
        h.end_part();
        let mut child = h;
        child.update(b"root");
        child.update(b"/");
        child.update(b"leaf");
        assert_eq!(child.finish(), Guid::derive(&["level.gltf", "root/leaf"]));
        assert_ne!(Guid::derive(&["ab", "c"]), Guid::derive(&["a", "bc"]));
    }

    #[test]
    fn display_parse_round_trip() {
        let g: Guid = "67e55044-10b1-426f-9247-bb680e5fe0c8".parse().unwrap();
        assert_eq!(g.0, 0x67e5504410b1426f9247bb680e5fe0c8);
        assert_eq!(g.to_string(), "67e55044-10b1-426f-9247-bb680e5fe0c8");
        assert_eq!(
            "67E55044-10B1-426F-9247-BB680E5FE0C8"
                .parse::<Guid>()
                .unwrap(),
            g
        );
    }

    #[test]
    fn rejects_malformed() {
        for s in [
            "",
            "67e55044",
            "67e55044-10b1-426f-9247-bb680e5fe0c",
            "67e55044-10b1-426f-9247-bb680e5fe0c8-",
            "g7e55044-10b1-426f-9247-bb680e5fe0c8",
            "67e5504410b1426f9247bb680e5fe0c8",
            "+7e55044-10b1-426f-9247-bb680e5fe0c8",
        ] {
            assert!(s.parse::<Guid>().is_err(), "{s}");
        }
    }

    #[test]
    fn fnv1a_128_matches_published_vector() {
        // FNV-1a 128 of the empty string is the offset basis; of "a" it is the published
        // value d228cb696f1a8caf78912b704e4a8964 (www.isthe.com/chongo/tech/comp/fnv).
        let mut h = FNV_OFFSET;
        h ^= b'a' as u128;
        h = h.wrapping_mul(FNV_PRIME);
        assert_eq!(h, 0xd228cb696f1a8caf78912b704e4a8964);
    }

    #[test]
    fn derive_is_stable_and_separates_parts() {
        let a = Guid::derive(&["level.gltf", "Root/Door"]);
        assert_eq!(a, Guid::derive(&["level.gltf", "Root/Door"]));
        assert_ne!(a, Guid::derive(&["level.gltf", "Root/Door2"]));
        assert_ne!(Guid::derive(&["ab", "c"]), Guid::derive(&["a", "bc"]));
    }
}
