//! `name`: the companion font's names, through write-fonts' typed `Name`.

use read_fonts::{FontRef, TableProvider};
use write_fonts::from_obj::ToOwnedTable;
use write_fonts::tables::name::Name;

/// The source's name table with " Ext" appended to the family names (IDs 1, 4, 16, 18, 21) and
/// "-Ext" to the PostScript name (ID 6) and unique ID (3), so the companion installs beside it;
/// with a warning for each group of records that could not be carried over.
pub(crate) fn companion(f: &FontRef<'_>, warnings: &mut Vec<String>) -> Result<Vec<u8>, String> {
    let name = f.name().map_err(|e| format!("bad 'name' table: {e}"))?;
    let mut owned: Name = name.to_owned_table();
    apply_drop_unencodable(&mut owned, warnings);
    apply_companion_suffixes(&mut owned);
    apply_sort(&mut owned);
    write_fonts::dump_table(&owned).map_err(|e| format!("name: {e}"))
}

/// Whether write-fonts can encode a record's string: Unicode, Windows Unicode (BMP or full) and
/// Macintosh Roman. It panics on any other encoding (LXGW WenKai has Macintosh records in
/// encoding 25, Simplified Chinese), so those records are dropped, with a warning: the Windows
/// records carry the same names, and they are what every current system reads.
fn encodable(platform_id: u16, encoding_id: u16) -> bool {
    match platform_id {
        0 => true,
        1 => encoding_id == 0,
        3 => matches!(encoding_id, 0 | 1 | 10),
        _ => false,
    }
}

fn apply_drop_unencodable(name: &mut Name, warnings: &mut Vec<String>) {
    let mut dropped: std::collections::BTreeMap<(u16, u16), usize> = std::collections::BTreeMap::new();
    name.name_record.retain(|r| {
        let keep = encodable(r.platform_id, r.encoding_id);
        if !keep {
            *dropped.entry((r.platform_id, r.encoding_id)).or_default() += 1;
        }
        keep
    });
    for ((p, e), n) in dropped {
        warnings.push(format!("companion font: {n} 'name' records of platform {p}, encoding {e} not carried over (an encoding the name writer cannot write)"));
    }
}

/// Records in the order the format requires (platform, encoding, language, name ID): the source's
/// order may be any (some fonts are unsorted), and write-fonts refuses an unsorted table.
fn apply_sort(name: &mut Name) {
    let mut v: Vec<_> = std::mem::take(&mut name.name_record).into_iter().collect();
    v.sort_by_key(|r| (r.platform_id, r.encoding_id, r.language_id, r.name_id.to_u16()));
    name.name_record = v.into_iter().collect();
}

fn apply_companion_suffixes(name: &mut Name) {
    for rec in name.name_record.iter_mut() {
        let id = rec.name_id.to_u16();
        let suffix = match id {
            1 | 4 | 16 | 18 | 21 => " Ext",
            3 | 6 => "-Ext",
            _ => continue,
        };
        let s: String = format!("{}{suffix}", rec.string.as_str());
        rec.string = s.into();
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use write_fonts::tables::name::NameRecord;
    use write_fonts::types::NameId;

    #[test]
    fn unencodable_records_are_dropped_and_the_rest_sorted() {
        let rec = |p: u16, e: u16, l: u16, id: u16, s: &str| NameRecord::new(p, e, l, NameId::new(id), s.to_string().into());
        let mut name = Name::new([rec(3, 1, 0x409, 4, "B"), rec(1, 25, 33, 1, "中"), rec(3, 1, 0x409, 1, "A"), rec(1, 0, 0, 1, "M")].into_iter().collect());
        let mut warnings = Vec::new();
        apply_drop_unencodable(&mut name, &mut warnings);
        apply_sort(&mut name);
        let got: Vec<(u16, &str)> = name.name_record.iter().map(|r| (r.platform_id, r.string.as_str())).collect();
        assert_eq!(got, [(1, "M"), (3, "A"), (3, "B")]);
        assert_eq!(warnings.len(), 1);
        assert!(warnings[0].contains("platform 1, encoding 25"), "{warnings:?}");
        assert!(write_fonts::dump_table(&name).is_ok());
    }

    #[test]
    fn suffixes() {
        let rec = |id: u16, s: &str| NameRecord::new(3, 1, 0x409, NameId::new(id), s.to_string().into());
        let mut name = Name::new([rec(1, "Fam"), rec(2, "Regular"), rec(4, "Fam Regular"), rec(6, "Fam-Regular")].into_iter().collect());
        apply_companion_suffixes(&mut name);
        let got: Vec<&str> = name.name_record.iter().map(|r| r.string.as_str()).collect();
        assert_eq!(got, ["Fam Ext", "Regular", "Fam Regular Ext", "Fam-Regular-Ext"]);
    }
}
