//! Screen tiles and Morton (Z-order) numbering of pixels inside a tile (PAPER §5.1).
//!
//! All per-pixel data (film sums, path slots) is indexed by `tile_index · T² + morton(x, y)`, so a
//! tile's pixels are contiguous and a warp covers a compact 8×4 block.

pub mod morton;

pub use morton::{morton_decode, morton_encode};

/// Tile edge length: 16 (the paper's default) or 8.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum TileSize {
    /// 8×8 pixels.
    Eight,
    /// 16×16 pixels.
    Sixteen,
}

impl TileSize {
    /// Edge length in pixels.
    pub const fn edge(self) -> u32 {
        match self {
            TileSize::Eight => 8,
            TileSize::Sixteen => 16,
        }
    }
    /// Pixels per tile.
    pub const fn pixels(self) -> u32 {
        self.edge() * self.edge()
    }
}

/// How an image is cut into tiles. Partial tiles at the right and bottom border are padded; their
/// outside pixels are masked everywhere.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct TileGrid {
    /// Image width.
    pub width: u32,
    /// Image height.
    pub height: u32,
    /// Tile size.
    pub size: TileSize,
    /// Tiles per row.
    pub tiles_x: u32,
    /// Tile rows.
    pub tiles_y: u32,
}

impl TileGrid {
    /// The grid for a `width`×`height` image.
    pub fn new(width: u32, height: u32, size: TileSize) -> TileGrid {
        let e = size.edge();
        TileGrid {
            width,
            height,
            size,
            tiles_x: width.div_ceil(e),
            tiles_y: height.div_ceil(e),
        }
    }
    /// Number of tiles.
    pub fn tile_count(&self) -> u32 {
        self.tiles_x * self.tiles_y
    }
    /// Number of film slots (tiles × pixels per tile, padding included).
    pub fn slot_count(&self) -> usize {
        self.tile_count() as usize * self.size.pixels() as usize
    }
    /// The pixel `(x, y)` of Morton slot `m` in tile `tile`, or `None` if it lies outside the image.
    #[inline]
    pub fn pixel_of(&self, tile: u32, m: u32) -> Option<(u32, u32)> {
        let e = self.size.edge();
        let (lx, ly) = morton_decode(m);
        let x = (tile % self.tiles_x) * e + lx;
        let y = (tile / self.tiles_x) * e + ly;
        (x < self.width && y < self.height).then_some((x, y))
    }
    /// Film slot of pixel `(x, y)`.
    #[inline]
    pub fn slot_of(&self, x: u32, y: u32) -> usize {
        let e = self.size.edge();
        let tile = (y / e) * self.tiles_x + x / e;
        tile as usize * self.size.pixels() as usize + morton_encode(x % e, y % e) as usize
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use alloc::vec;

    #[test]
    fn every_pixel_has_exactly_one_slot() {
        for size in [TileSize::Eight, TileSize::Sixteen] {
            let g = TileGrid::new(37, 21, size);
            let mut seen = vec![0u8; (g.width * g.height) as usize];
            let mut inside = 0;
            for t in 0..g.tile_count() {
                for m in 0..size.pixels() {
                    if let Some((x, y)) = g.pixel_of(t, m) {
                        seen[(y * g.width + x) as usize] += 1;
                        inside += 1;
                        let slot = g.slot_of(x, y);
                        assert_eq!(slot, (t * size.pixels() + m) as usize);
                    }
                }
            }
            assert_eq!(inside, 37 * 21);
            assert!(
                seen.iter().all(|&c| c == 1),
                "a pixel was written twice or never"
            );
        }
    }
}
