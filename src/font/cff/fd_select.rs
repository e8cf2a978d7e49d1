//! FDSelect: the Font DICT of every glyph of a CID-keyed font.

use super::reader::Reader;
use super::error::{CffReadError, Result};

/// Reads an FDSelect in format 0 or 3 at `offset`: the FD of all `num_glyphs` glyphs, each
/// checked against the `num_fds` Font DICTs.
pub(crate) fn read_fd_select(data: &[u8], offset: usize, num_glyphs: usize, num_fds: usize) -> Result<Vec<u8>> {
    let mut r = Reader::new(data, offset, "CFF FDSelect");
    let format = r.u8()?;
    let fds = match format {
        0 => r.bytes(num_glyphs)?.to_vec(),
        3 => {
            let n_ranges = r.u16()? as usize;
            if n_ranges == 0 {
                return Err(CffReadError::FdSelectNoRanges);
            }
            let mut ranges = Vec::with_capacity(n_ranges);
            for _ in 0..n_ranges {
                ranges.push((r.u16()? as usize, r.u8()?));
            }
            let sentinel = r.u16()? as usize;
            if ranges[0].0 != 0 || sentinel != num_glyphs {
                return Err(CffReadError::FdSelectCoverage { first: ranges[0].0, sentinel, num_glyphs });
            }
            let mut fds = Vec::with_capacity(num_glyphs);
            for (k, &(first, fd)) in ranges.iter().enumerate() {
                let end = ranges.get(k + 1).map_or(sentinel, |r| r.0);
                if end < first {
                    return Err(CffReadError::FdSelectOrder);
                }
                fds.extend(std::iter::repeat_n(fd, end - first));
            }
            fds
        }
        _ => return Err(CffReadError::FdSelectFormat(format)),
    };
    if let Some(&fd) = fds.iter().find(|&&fd| fd as usize >= num_fds) {
        return Err(CffReadError::FdOutOfRange { fd, num_fds });
    }
    Ok(fds)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn formats_and_errors() {
        assert_eq!(read_fd_select(&[0, 0, 2, 1], 0, 3, 3).unwrap(), [0, 2, 1]);
        assert_eq!(read_fd_select(&[3, 0, 2, 0, 0, 1, 0, 2, 2, 0, 3], 0, 3, 3).unwrap(), [1, 1, 2]);
        assert_eq!(read_fd_select(&[0, 0, 5], 0, 2, 3).unwrap_err().to_string(), "CFF FDSelect: FD 5 out of range (FDArray has 3)");
        assert_eq!(read_fd_select(&[3, 0, 1, 0, 0, 0, 0, 9], 0, 2, 3).unwrap_err().to_string(), "CFF FDSelect: ranges cover 0..9, the font has 2 glyphs");
        assert_eq!(read_fd_select(&[3, 0, 0], 0, 2, 3).unwrap_err(), CffReadError::FdSelectNoRanges);
        assert_eq!(read_fd_select(&[1], 0, 2, 3).unwrap_err(), CffReadError::FdSelectFormat(1));
    }
}
