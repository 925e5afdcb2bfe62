//! The active list and the pass schedule of PAPER §5.1, in the safe form of ALGORITHMS §7:
//! `sz = min(active, TMAX / rpp)` tiles a pass, and `rpp` doubles while
//! `active · rpp < TMAX / 2`, so every pass stays within the ray budget of `TMAX · T²` paths.

use alloc::collections::VecDeque;
use alloc::vec::Vec;

use super::TileRecord;

/// Stopping and budget parameters.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ScheduleSettings {
    /// Tiles the device processes at once at one sample per pixel (the paper's TMAX).
    pub tmax: u32,
    /// Error threshold on a tile's `max_diff`.
    pub error: f32,
    /// Samples per pixel before a tile may stop (rounded up to even, at least 2).
    pub min_spp: u32,
    /// Samples per pixel after which a tile stops regardless.
    pub max_spp: u32,
    /// Largest `rays_per_pixel`.
    pub max_rays_per_pixel: u32,
}

impl ScheduleSettings {
    /// Sanitised copy: `min_spp` and `max_spp` even and ≥ 2, `max_spp ≥ min_spp`, `tmax ≥ 1`.
    pub fn sanitised(mut self) -> ScheduleSettings {
        self.min_spp = self.min_spp.max(2).div_ceil(2) * 2;
        self.max_spp = self.max_spp.max(self.min_spp).div_ceil(2) * 2;
        self.tmax = self.tmax.max(1);
        self.max_rays_per_pixel = self.max_rays_per_pixel.clamp(1, 1 << 16);
        self
    }
}

/// The active list.
#[derive(Clone, Debug)]
pub struct Schedule {
    settings: ScheduleSettings,
    active: VecDeque<TileRecord>,
    done: Vec<TileRecord>,
    rays_per_pixel: u32,
    /// While set, `rays_per_pixel` stays at most this and no tile is taken past it in one pass
    /// ([`Schedule::hold_at`]).
    hold: Option<u32>,
}

impl Schedule {
    /// Every tile of a grid with `tile_count` tiles starts active.
    ///
    /// The first pass starts at one ray per pixel, doubled (as after every pass) while the whole
    /// image is less than half the budget, but never past `min_spp`: no tile can stop before it,
    /// so those samples are needed anyway, and a small image does not spend a pass of fixed
    /// costs at 1 spp before the rule would double it.
    pub fn new(tile_count: u32, settings: ScheduleSettings) -> Schedule {
        let settings = settings.sanitised();
        let rays_per_pixel = doubled_rpp(&settings, 1, tile_count as usize, settings.min_spp);
        Schedule {
            settings,
            active: (0..tile_count).map(TileRecord::new).collect(),
            done: Vec::new(),
            rays_per_pixel,
            hold: None,
        }
    }

    /// Holds the passes at `spp` samples per pixel: `rays_per_pixel` at most `spp`, and a
    /// tile below `spp` takes no more than it needs to reach it, until [`Schedule::release`].
    /// The driver holds at two samples to weigh the film's error before it decides how far to
    /// refine the irradiance cache.
    pub fn hold_at(&mut self, spp: u32) {
        let spp = spp.max(1);
        self.hold = Some(spp);
        self.rays_per_pixel = self.rays_per_pixel.min(spp);
    }

    /// Ends [`Schedule::hold_at`]: `rays_per_pixel` doubles again as the budget allows.
    pub fn release(&mut self) {
        if self.hold.take().is_some() {
            self.rays_per_pixel = doubled_rpp(
                &self.settings,
                self.rays_per_pixel,
                self.active.len(),
                u32::MAX,
            );
        }
    }

    /// The settings in force.
    pub fn settings(&self) -> &ScheduleSettings {
        &self.settings
    }
    /// Current `rays_per_pixel`.
    pub fn rays_per_pixel(&self) -> u32 {
        self.rays_per_pixel
    }
    /// Tiles still active.
    pub fn active_len(&self) -> usize {
        self.active.len()
    }
    /// True when every tile has finished.
    pub fn is_finished(&self) -> bool {
        self.active.is_empty()
    }
    /// Every tile, finished and active.
    pub fn all_tiles(&self) -> impl Iterator<Item = &TileRecord> {
        self.done.iter().chain(self.active.iter())
    }

    /// True when a tile may leave the active list.
    pub fn tile_finished(&self, t: &TileRecord) -> bool {
        let s = &self.settings;
        t.counter >= s.max_spp
            || (t.counter >= s.min_spp && t.counter.is_multiple_of(2) && t.max_diff < s.error)
    }

    /// Takes the next batch: at most `TMAX / rpp` tiles from the front of the list, each with
    /// `samples = min(rpp, max_spp − counter)`, and a tile below `min_spp` no more than it
    /// needs to reach it: no tile can stop before `min_spp`, and each is tested there, so a
    /// tile that has converged by then takes nothing past it (the first pass's rule of
    /// [`Schedule::new`], which a [`Schedule::hold_at`] would otherwise break: after the
    /// release the doubled `rpp` would carry every tile past `min_spp` in one pass). Empty when
    /// finished.
    pub fn next_batch(&mut self) -> Vec<TileRecord> {
        let rpp = self.rays_per_pixel;
        let sz = self
            .active
            .len()
            .min((self.settings.tmax / rpp).max(1) as usize);
        let (min_spp, max_spp) = (self.settings.min_spp, self.settings.max_spp);
        let hold = self.hold;
        self.active
            .drain(..sz)
            .map(|mut t| {
                t.samples = rpp.min(max_spp - t.counter);
                // Landing points a tile below them does not pass in one pass: `min_spp`, and
                // the hold while there is one.
                for stop in [Some(min_spp), hold].into_iter().flatten() {
                    if t.counter < stop {
                        t.samples = t.samples.min(stop - t.counter);
                    }
                }
                // Keep the counter even after the pass (equal odd/even halves, so the tile can be
                // tested): a tile left odd by a pass at rpp = 1 takes one sample less.
                if (t.counter + t.samples) % 2 == 1 && t.samples > 1 {
                    t.samples -= 1;
                }
                t
            })
            .collect()
    }

    /// Returns a processed batch (with `counter` advanced and `max_diff` measured by the device):
    /// finished tiles leave, the others go to the back of the list; then `rpp` doubles while the
    /// remaining work is below half the budget.
    pub fn finish_batch(&mut self, batch: &[TileRecord]) {
        for t in batch {
            let mut t = *t;
            t.samples = 0;
            if self.tile_finished(&t) {
                self.done.push(t);
            } else {
                self.active.push_back(t);
            }
        }
        self.rays_per_pixel = doubled_rpp(
            &self.settings,
            self.rays_per_pixel,
            self.active.len(),
            self.hold.unwrap_or(u32::MAX),
        );
    }

    /// Stops every active tile (time limit, interrupt).
    pub fn stop_all(&mut self) {
        self.done.extend(self.active.drain(..));
    }
}

/// The doubling rule: `rpp` doubled while it is below `max_rays_per_pixel`, the doubled value is
/// at most `up_to`, and `tiles` (at least one) at `rpp` are under half the budget.
fn doubled_rpp(s: &ScheduleSettings, mut rpp: u32, tiles: usize, up_to: u32) -> u32 {
    let half = (s.tmax / 2) as usize;
    while rpp < s.max_rays_per_pixel
        && rpp.saturating_mul(2) <= up_to
        && tiles > 0
        && tiles * (rpp as usize) < half
    {
        rpp *= 2;
    }
    rpp
}

#[cfg(test)]
mod tests {
    use super::*;

    fn settings(tmax: u32) -> ScheduleSettings {
        ScheduleSettings {
            tmax,
            error: 0.01,
            min_spp: 16,
            max_spp: 64,
            max_rays_per_pixel: 64,
        }
    }

    /// Runs the schedule with a fake device whose tiles report `err(tile, counter)`.
    fn run(tiles: u32, tmax: u32, err: impl Fn(u32, u32) -> f32) -> (Vec<TileRecord>, Vec<u32>) {
        let mut s = Schedule::new(tiles, settings(tmax));
        let mut rpps = Vec::new();
        while !s.is_finished() {
            let mut b = s.next_batch();
            rpps.push(s.rays_per_pixel());
            assert!(b.len() as u32 * s.rays_per_pixel() <= tmax.max(s.rays_per_pixel()));
            for t in b.iter_mut() {
                t.counter += t.samples;
                t.max_diff = err(t.index, t.counter);
            }
            s.finish_batch(&b);
        }
        (s.all_tiles().copied().collect(), rpps)
    }

    #[test]
    fn noise_free_tiles_stop_at_min_spp() {
        let (tiles, _) = run(40, 16, |_, _| 0.0);
        assert!(tiles.iter().all(|t| t.counter == 16), "{tiles:?}");
    }

    #[test]
    fn noisy_tiles_stop_at_max_spp() {
        let (tiles, _) = run(10, 8, |_, _| 1.0);
        assert!(tiles.iter().all(|t| t.counter == 64));
    }

    #[test]
    fn rays_per_pixel_doubles_only_when_work_drops_below_half() {
        // Tile 0 never converges, the rest converge at min spp.
        let (tiles, rpps) = run(32, 16, |i, _| if i == 0 { 1.0 } else { 0.0 });
        assert_eq!(tiles.iter().find(|t| t.index == 0).unwrap().counter, 64);
        // While ≥ 8 tiles remain, rpp stays 1; once only tile 0 remains it grows.
        assert_eq!(rpps[0], 1);
        assert!(rpps.windows(2).all(|w| w[1] >= w[0]));
        assert!(*rpps.last().unwrap() > 1);
    }

    #[test]
    fn counters_stay_even_after_rpp_doubles() {
        // 4 tiles and TMAX 16: rpp is 2 from the first pass (4 · 1 < 16 / 2), and the tiles
        // must still reach an even counter and stop at min spp.
        let (tiles, rpps) = run(4, 16, |_, _| 0.0);
        assert!(rpps.iter().any(|&r| r > 1));
        assert!(tiles.iter().all(|t| t.counter == 16), "{tiles:?}");
    }

    #[test]
    fn the_first_pass_fills_the_budget_up_to_min_spp() {
        // 4 tiles, TMAX 64: the image is 4 tiles at 1 spp, so the first pass doubles while
        // 4·rpp < 32, to 8, and below min spp (16).
        let (tiles, rpps) = run(4, 64, |_, _| 0.0);
        assert_eq!(rpps[0], 8);
        assert!(tiles.iter().all(|t| t.counter == 16), "{tiles:?}");
        // min spp caps it: the first pass never takes more than a tile needs before it may stop.
        let mut s = Schedule::new(
            4,
            ScheduleSettings {
                min_spp: 4,
                ..settings(1024)
            },
        );
        assert_eq!(s.rays_per_pixel(), 4);
        assert!(s.next_batch().iter().all(|t| t.samples == 4));
        // A large image (8 tiles at TMAX 16) starts at one ray per pixel.
        assert_eq!(Schedule::new(8, settings(16)).rays_per_pixel(), 1);
    }

    #[test]
    fn a_hold_stops_every_tile_at_its_samples_then_lets_go() {
        // 4 tiles, TMAX 64: unheld, the first pass would be 8 spp.
        let mut s = Schedule::new(4, settings(64));
        s.hold_at(2);
        assert_eq!(s.rays_per_pixel(), 2);
        // One pass whose tiles all measure `max_diff` (1: noisy, 0: converged).
        let pass = |s: &mut Schedule, max_diff: f32| {
            let mut b = s.next_batch();
            for t in b.iter_mut() {
                t.counter += t.samples;
                t.max_diff = max_diff;
            }
            s.finish_batch(&b);
            b
        };
        let b = pass(&mut s, 1.0);
        assert!(b.iter().all(|t| t.counter == 2), "{b:?}");
        // Still held: the doubling rule stops at the hold.
        assert_eq!(s.rays_per_pixel(), 2);
        s.release();
        assert_eq!(s.rays_per_pixel(), 8);
        let b = pass(&mut s, 1.0);
        assert!(b.iter().all(|t| t.counter == 10), "{b:?}");
        // The release lets rpp grow past what a tile needs to reach min spp (16 here): the tiles
        // still land on it, where they are tested, and noise-free ones stop there.
        let mut s = Schedule::new(4, settings(1024));
        s.hold_at(2);
        pass(&mut s, 0.0);
        s.release();
        assert_eq!(s.rays_per_pixel(), 64);
        let b = pass(&mut s, 0.0);
        assert!(b.iter().all(|t| t.counter == 16), "{b:?}");
        assert!(s.is_finished());
        // A large image at one ray per pixel reaches the hold in two passes, never past it.
        let mut s = Schedule::new(8, settings(16));
        s.hold_at(2);
        for _ in 0..2 {
            pass(&mut s, 1.0);
        }
        assert!(s.all_tiles().all(|t| t.counter == 2));
    }

    #[test]
    fn odd_counters_never_stop_early() {
        let mut s = Schedule::new(1, settings(4));
        let t = TileRecord {
            index: 0,
            counter: 17,
            max_diff: 0.0,
            samples: 0,
        };
        assert!(!s.tile_finished(&t));
        let mut b = s.next_batch();
        b[0].counter = 18;
        b[0].max_diff = 0.0;
        s.finish_batch(&b);
        assert!(s.is_finished());
    }
}
