//! `name`: the companion font's names, through write-fonts' typed `Name`.

use read_fonts::{FontRef, TableProvider};
use write_fonts::from_obj::ToOwnedTable;
use write_fonts::tables::name::Name;

/// The source's name table with " Ext" appended to the family names (IDs 1, 4, 16, 18, 21) and
/// "-Ext" to the PostScript name (ID 6) and unique ID (3), so the companion installs beside it.
pub(crate) fn companion(f: &FontRef<'_>) -> Result<Vec<u8>, String> {
    let name = f.name().map_err(|e| format!("bad 'name' table: {e}"))?;
    let mut owned: Name = name.to_owned_table();
    apply_companion_suffixes(&mut owned);
    write_fonts::dump_table(&owned).map_err(|e| format!("name: {e}"))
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
    fn suffixes() {
        let rec = |id: u16, s: &str| NameRecord::new(3, 1, 0x409, NameId::new(id), s.to_string().into());
        let mut name = Name::new([rec(1, "Fam"), rec(2, "Regular"), rec(4, "Fam Regular"), rec(6, "Fam-Regular")].into_iter().collect());
        apply_companion_suffixes(&mut name);
        let got: Vec<&str> = name.name_record.iter().map(|r| r.string.as_str()).collect();
        assert_eq!(got, ["Fam Ext", "Regular", "Fam Regular Ext", "Fam-Regular-Ext"]);
    }
}
