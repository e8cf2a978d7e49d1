//! Writing INDEXes with the smallest offSize that fits.

use super::CffError;

fn off_size_for(max_offset: usize) -> u8 {
    match max_offset {
        0..=0xff => 1,
        0x100..=0xffff => 2,
        0x1_0000..=0xff_ffff => 3,
        _ => 4,
    }
}

/// Byte length of an INDEX whose items have lengths `lens`.
pub(super) fn index_len(lens: &[usize]) -> Result<usize, CffError> {
    if lens.len() > 65535 {
        return Err(CffError::IndexTooManyItems(lens.len()));
    }
    if lens.is_empty() {
        return Ok(2);
    }
    let data: usize = lens.iter().sum();
    if data >= u32::MAX as usize {
        return Err(CffError::IndexDataTooLarge);
    }
    Ok(3 + off_size_for(data + 1) as usize * (lens.len() + 1) + data)
}

pub(super) fn index_len_items(items: &[&[u8]]) -> Result<usize, CffError> {
    let lens: Vec<usize> = items.iter().map(|i| i.len()).collect();
    index_len(&lens)
}

/// Appends an INDEX of `items` to `out`, with the smallest offSize that fits.
pub(super) fn write_index(out: &mut Vec<u8>, items: &[&[u8]]) -> Result<(), CffError> {
    let total = index_len_items(items)?;
    out.reserve(total);
    out.extend_from_slice(&(items.len() as u16).to_be_bytes());
    if items.is_empty() {
        return Ok(());
    }
    let data: usize = items.iter().map(|i| i.len()).sum();
    let off_size = off_size_for(data + 1);
    out.push(off_size);
    let mut offset = 1usize;
    let push = |out: &mut Vec<u8>, v: usize| out.extend_from_slice(&(v as u32).to_be_bytes()[4 - off_size as usize..]);
    push(out, offset);
    for item in items {
        offset += item.len();
        push(out, offset);
    }
    for item in items {
        out.extend_from_slice(item);
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::font::cff::read_index;

    #[test]
    fn index_off_sizes() {
        for (lens, off_size) in [
            (vec![0usize], 1u8),
            (vec![100, 154], 1),
            (vec![100, 155], 2),
            (vec![0xfffe], 2),
            (vec![0xffff], 3),
            (vec![70_000, 3], 3),
            (vec![0xff_fffe], 3),
            (vec![0xff_ffff], 4),
            (vec![10, 17_000_000, 5], 4),
        ] {
            let data: Vec<Vec<u8>> = lens.iter().enumerate().map(|(i, &n)| vec![i as u8 + 1; n]).collect();
            let items: Vec<&[u8]> = data.iter().map(|d| d.as_slice()).collect();
            let mut out = vec![0xaa]; // not at offset 0
            write_index(&mut out, &items).unwrap();
            assert_eq!(out.len() - 1, index_len(&lens).unwrap());
            assert_eq!(out[3], off_size, "{lens:?}");
            let back = read_index(&out, 1, "test").unwrap();
            assert_eq!(back.raw.len(), out.len() - 1);
            assert_eq!(back.items, items);
            // read-fonts agrees.
            let rf = read_fonts::ps::cff::index::Index::new(&out[1..], false).unwrap();
            assert_eq!(rf.count() as usize, items.len());
            assert_eq!(rf.get(items.len() - 1).unwrap(), *items.last().unwrap());
        }
        let mut out = Vec::new();
        write_index(&mut out, &[]).unwrap();
        assert_eq!(out, [0, 0]);
        assert_eq!(read_index(&out, 0, "t").unwrap().items.len(), 0);
        let too_many = vec![&[][..]; 65536];
        assert!(write_index(&mut Vec::new(), &too_many).is_err());
    }
}
