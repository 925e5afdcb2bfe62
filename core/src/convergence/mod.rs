//! The paper's adaptive work distribution (PAPER §5.1, ALGORITHMS §7–§8): tile records, the
//! odd/even per-pixel error estimate and the active-list schedule with `rays_per_pixel` doubling.

pub mod error;
pub mod schedule;
pub mod tile;

pub use error::{pixel_error, FilmPixel, TileEstimateSums};
pub use schedule::{Schedule, ScheduleSettings};
pub use tile::TileRecord;
