//! Writing charset and FDSelect in their smallest formats.

/// charset in the smallest of formats 0, 1 and 2 (`ids[0]`, .notdef, is implied).
pub(super) fn encode_charset(ids: &[u16]) -> Vec<u8> {
    let rest = &ids[1.min(ids.len())..];
    let ranges = |max_left: u32| -> Vec<(u16, u32)> {
        let mut ranges: Vec<(u16, u32)> = Vec::new();
        for &id in rest {
            match ranges.last_mut() {
                Some((first, left)) if *left < max_left && *first as u32 + *left + 1 == id as u32 => *left += 1,
                _ => ranges.push((id, 0)),
            }
        }
        ranges
    };
    let r1 = ranges(255);
    let r2 = ranges(65535);
    let (len0, len1, len2) = (2 * rest.len(), 3 * r1.len(), 4 * r2.len());
    let mut out = Vec::new();
    if len0 <= len1 && len0 <= len2 {
        out.push(0);
        for id in rest {
            out.extend_from_slice(&id.to_be_bytes());
        }
    } else if len1 <= len2 {
        out.push(1);
        for (first, left) in r1 {
            out.extend_from_slice(&first.to_be_bytes());
            out.push(left as u8);
        }
    } else {
        out.push(2);
        for (first, left) in r2 {
            out.extend_from_slice(&first.to_be_bytes());
            out.extend_from_slice(&(left as u16).to_be_bytes());
        }
    }
    out
}

/// FDSelect in format 3, or format 0 if that is smaller.
pub(super) fn encode_fd_select(fds: &[u8]) -> Vec<u8> {
    let mut ranges: Vec<(u16, u8)> = Vec::new();
    for (gid, &fd) in fds.iter().enumerate() {
        if ranges.last().is_none_or(|r| r.1 != fd) {
            ranges.push((gid as u16, fd));
        }
    }
    let mut out = Vec::new();
    if 1 + fds.len() < 5 + 3 * ranges.len() {
        out.push(0);
        out.extend_from_slice(fds);
    } else {
        out.push(3);
        out.extend_from_slice(&(ranges.len() as u16).to_be_bytes());
        for (first, fd) in ranges {
            out.extend_from_slice(&first.to_be_bytes());
            out.push(fd);
        }
        out.extend_from_slice(&(fds.len() as u16).to_be_bytes());
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::font::cff::{read_charset, read_fd_select};

    #[test]
    fn charset_and_fd_select_encodings() {
        let cases: Vec<Vec<u16>> = vec![
            vec![0],
            vec![0, 5],
            (0..300).collect(),                          // one range: format 1 or 2
            (0..2000).map(|i| (i * 2) as u16).collect(), // no runs: format 0
            (0..70).chain(1000..1200).chain([7, 9, 65535]).collect(),
        ];
        for ids in cases {
            let enc = encode_charset(&ids);
            assert_eq!(read_charset(&enc, 0, ids.len()).unwrap(), ids);
        }
        assert_eq!(encode_charset(&(0..300).collect::<Vec<_>>())[0], 2);
        assert_eq!(encode_charset(&(0..2000).map(|i| (i * 2) as u16).collect::<Vec<_>>())[0], 0);
        for fds in [vec![0u8], vec![0, 0, 1, 1, 1, 0], (0..100).map(|i| (i % 3) as u8).collect(), vec![2; 1000]] {
            let enc = encode_fd_select(&fds);
            assert_eq!(read_fd_select(&enc, 0, fds.len(), 3).unwrap(), fds);
        }
        assert_eq!(encode_fd_select(&[2; 1000])[0], 3);
        assert_eq!(encode_fd_select(&(0..100).map(|i| (i % 3) as u8).collect::<Vec<_>>())[0], 0);
        assert!(read_fd_select(&[0, 0, 5], 0, 2, 3).is_err()); // FD out of range
        assert!(read_fd_select(&[3, 0, 1, 0, 0, 0, 0, 9], 0, 2, 3).is_err()); // bad sentinel
    }
}
