//! `VORG`: the vertical origin of the new glyphs (CFF fonts).
//!
//! Read and written by hand: write-fonts 0.55 generates a `Vorg` type but does not export a
//! `tables::vorg` module, so there is no typed table to go through. The table is small (a header
//! and sorted 4-byte records); a malformed one is reported with the offset that is missing.

use std::collections::BTreeMap;


/// Why a `VORG` table could not be extended.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum VorgError {
    #[error("VORG: truncated (need {need} bytes at offset {pos}, table has {len})")]
    Truncated { need: usize, pos: usize, len: usize },
    #[error("VORG: unsupported version {major}.{minor}")]
    Version { major: u16, minor: u16 },
}

/// The source's default origin and per-glyph records.
struct Origins {
    default: i16,
    records: BTreeMap<u16, i16>,
}

fn read(vorg: &[u8]) -> Result<Origins, VorgError> {
    let mut pos = 0;
    let mut u16_at = || -> Result<u16, VorgError> {
        let b = vorg.get(pos..pos + 2).ok_or(VorgError::Truncated { need: 2, pos, len: vorg.len() })?;
        pos += 2;
        Ok(u16::from_be_bytes([b[0], b[1]]))
    };
    let major = u16_at()?;
    let minor = u16_at()?;
    if major != 1 {
        return Err(VorgError::Version { major, minor });
    }
    let default = u16_at()? as i16;
    let count = u16_at()? as usize;
    let mut records = BTreeMap::new();
    for _ in 0..count {
        let gid = u16_at()?;
        let y = u16_at()? as i16;
        records.insert(gid, y);
    }
    Ok(Origins { default, records })
}

/// Sets the origin of each `(gid, y)`: values equal to the default need no record (an existing
/// record for that glyph is removed).
fn apply_origins(origins: &mut Origins, new_origins: &[(u16, i16)]) {
    for &(gid, y) in new_origins {
        if y == origins.default {
            origins.records.remove(&gid);
        } else {
            origins.records.insert(gid, y);
        }
    }
}

/// Returns a new `VORG` table: `vorg` with a vertOriginY for each `(gid, y)` of `new_origins`.
/// Values equal to defaultVertOriginY need no record (an existing record for that glyph is
/// removed); records stay sorted by glyph id.
pub fn extend_vorg(vorg: &[u8], new_origins: &[(u16, i16)]) -> Result<Vec<u8>, VorgError> {
    let mut origins = read(vorg)?;
    apply_origins(&mut origins, new_origins);
    Ok(write(&origins))
}

/// Version 1.0, the default origin, the records in glyph order.
fn write(origins: &Origins) -> Vec<u8> {
    let mut out = Vec::with_capacity(8 + 4 * origins.records.len());
    for v in [1u16, 0, origins.default as u16, origins.records.len() as u16] {
        out.extend_from_slice(&v.to_be_bytes());
    }
    for (gid, y) in &origins.records {
        out.extend_from_slice(&gid.to_be_bytes());
        out.extend_from_slice(&y.to_be_bytes());
    }
    out
}

/// The companion font's `VORG`: version 1.0 and the source's default origin, no records.
pub(crate) fn companion_base(vorg: &[u8]) -> Vec<u8> {
    let mut v = vorg.get(..6).unwrap_or(&[0, 1, 0, 0, 0, 0]).to_vec();
    v.extend_from_slice(&[0, 0]);
    v
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn vorg() {
        // default 880, records for glyphs 3 and 9.
        let v = [0, 1, 0, 0, 3, 112, 0, 2, 0, 3, 3, 100, 0, 9, 3, 120];
        let out = extend_vorg(&v, &[(12, 900), (10, 880), (9, 880), (5, -3)]).unwrap();
        assert_eq!(out, [0, 1, 0, 0, 3, 112, 0, 3, 0, 3, 3, 100, 0, 5, 0xff, 0xfd, 0, 12, 3, 132]);
        assert!(extend_vorg(&v[..10], &[]).is_err());
        assert!(extend_vorg(&[0, 2, 0, 0, 0, 0, 0, 0], &[]).is_err());
    }

    #[test]
    fn messages_and_identity() {
        let v = [0, 1, 0, 0, 3, 112, 0, 2, 0, 3, 3, 100, 0, 9, 3, 120];
        assert_eq!(extend_vorg(&v, &[]).unwrap(), v);
        assert_eq!(extend_vorg(&v[..10], &[]).unwrap_err().to_string(), "VORG: truncated (need 2 bytes at offset 10, table has 10)");
        assert_eq!(extend_vorg(&[0, 2, 0, 1], &[]).unwrap_err().to_string(), "VORG: unsupported version 2.1");
        assert_eq!(companion_base(&v), [0, 1, 0, 0, 3, 112, 0, 0]);
        assert_eq!(extend_vorg(&companion_base(&v), &[(1, 900)]).unwrap(), [0, 1, 0, 0, 3, 112, 0, 1, 0, 1, 3, 132]);
    }
}
