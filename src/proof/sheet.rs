//! Sheets of image tiles saved as PNG, and HTML escaping: shared by the completion proofs
//! ([`crate::proof`]) and the evaluation proofs (`crate::eval::proofs`).

use std::path::Path;

use crate::error::{Error, Result};
use crate::raster;

/// Escapes `&`, `<` and `>` for HTML text.
pub(crate) fn html_escape(s: &str) -> String {
    s.replace('&', "&amp;").replace('<', "&lt;").replace('>', "&gt;")
}

fn io_error(path: &Path) -> impl Fn(std::io::Error) -> Error + '_ {
    |source| Error::Io { path: path.to_path_buf(), source }
}

/// A grey sheet of `cols × rows` square cells of `cell` pixels, no gap (values in [0, 1],
/// 1 = ink, drawn black).
pub(crate) struct GreySheet {
    cols: usize,
    rows: usize,
    cell: usize,
    img: Vec<f32>,
}

impl GreySheet {
    pub(crate) fn new(cols: usize, rows: usize, cell: usize) -> GreySheet {
        GreySheet { cols, rows, cell, img: vec![0.0; cols * rows * cell * cell] }
    }

    /// Copies a `cell × cell` image into a cell.
    pub(crate) fn put(&mut self, col: usize, row: usize, image: &[f32]) {
        let (w, c) = (self.cols * self.cell, self.cell);
        for y in 0..c {
            let dst = (row * c + y) * w + col * c;
            self.img[dst..dst + c].copy_from_slice(&image[y * c..(y + 1) * c]);
        }
    }

    /// A faint frame around a cell, so empty or clipped glyphs are visible.
    pub(crate) fn frame(&mut self, col: usize, row: usize) {
        let (w, c) = (self.cols * self.cell, self.cell);
        for i in 0..c {
            for (x, y) in [(i, 0), (i, c - 1), (0, i), (c - 1, i)] {
                let idx = (row * c + y) * w + col * c + x;
                self.img[idx] = self.img[idx].max(0.15);
            }
        }
    }

    /// The sheet as a PNG file in memory (`path` names it in an error).
    pub(crate) fn png(&self, path: &Path) -> Result<Vec<u8>> {
        raster::png_bytes(&self.img, self.cols * self.cell, self.rows * self.cell).map_err(io_error(path))
    }
}

/// An RGB sheet of `cols × rows` tiles on a grey background, `gutter` pixels apart: each tile
/// shows a `size × size` image enlarged `scale` times (nearest neighbour).
pub(crate) struct TileSheet {
    w: usize,
    h: usize,
    tile: usize,
    scale: usize,
    gutter: usize,
    px: Vec<[u8; 3]>,
}

impl TileSheet {
    pub(crate) fn new(cols: usize, rows: usize, size: usize, scale: usize, gutter: usize) -> TileSheet {
        let tile = size * scale;
        let w = cols * (tile + gutter) + gutter;
        let h = rows * (tile + gutter) + gutter;
        TileSheet { w, h, tile, scale, gutter, px: vec![[200, 200, 200]; w * h] }
    }

    /// Side of a tile in pixels.
    pub(crate) fn tile(&self) -> usize {
        self.tile
    }

    pub(crate) fn width(&self) -> usize {
        self.w
    }

    pub(crate) fn height(&self) -> usize {
        self.h
    }

    /// Draws a tile: `f` gives the colour of pixel `k` of the `size × size` image.
    pub(crate) fn put(&mut self, col: usize, row: usize, size: usize, f: impl Fn(usize) -> [u8; 3]) {
        let x0 = self.gutter + col * (self.tile + self.gutter);
        let y0 = self.gutter + row * (self.tile + self.gutter);
        for y in 0..self.tile {
            for x in 0..self.tile {
                let k = (y / self.scale) * size + x / self.scale;
                self.px[(y0 + y) * self.w + x0 + x] = f(k);
            }
        }
    }

    pub(crate) fn save(&self, path: &Path) -> Result<()> {
        let io = io_error(path);
        let file = std::fs::File::create(path).map_err(&io)?;
        let mut enc = png::Encoder::new(std::io::BufWriter::new(file), self.w as u32, self.h as u32);
        enc.set_color(png::ColorType::Rgb);
        enc.set_depth(png::BitDepth::Eight);
        let mut w = enc.write_header().map_err(|e| io(std::io::Error::other(e)))?;
        let data: Vec<u8> = self.px.iter().flatten().copied().collect();
        w.write_image_data(&data).map_err(|e| io(std::io::Error::other(e)))?;
        Ok(())
    }
}
