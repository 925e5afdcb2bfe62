//! The progress line on stderr and the interrupt flag (Ctrl-C).

use std::io::{IsTerminal, Write};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::Instant;

use candela_core::driver::{CacheReport, Control, Host, Image, PassReport, RefineReport};
use candela_core::parallel::Join;
use candela_cpu::ThreadJoin;

/// The CLI's host: a wall clock, a progress line, Ctrl-C, and threads for the cache phase's
/// host-side steps.
pub struct CliHost {
    start: Instant,
    interrupted: Arc<AtomicBool>,
    quiet: bool,
    tty: bool,
    join: ThreadJoin,
}

impl CliHost {
    /// Installs the Ctrl-C handler (first Ctrl-C: finish the pass and write the image; second:
    /// exit at once). `threads` (0: all cores) run the cache phase's host-side steps.
    pub fn new(quiet: bool, threads: usize) -> CliHost {
        let interrupted = Arc::new(AtomicBool::new(false));
        let flag = interrupted.clone();
        let _ = ctrlc::set_handler(move || {
            if flag.swap(true, Ordering::SeqCst) {
                std::process::exit(130);
            }
            eprintln!("\ncandela: interrupted, writing the image so far (Ctrl-C again to abort)");
        });
        CliHost {
            start: Instant::now(),
            interrupted,
            quiet,
            tty: std::io::stderr().is_terminal(),
            join: ThreadJoin::new(threads),
        }
    }

    /// True when the user pressed Ctrl-C.
    pub fn was_interrupted(&self) -> bool {
        self.interrupted.load(Ordering::SeqCst)
    }

    /// Ends the progress line.
    pub fn finish(&self) {
        if !self.quiet && self.tty {
            eprintln!();
        }
    }
}

impl Host for CliHost {
    fn now(&self) -> f64 {
        self.start.elapsed().as_secs_f64()
    }

    fn join(&self) -> &dyn Join {
        &self.join
    }

    fn on_cache(&mut self, r: &CacheReport, cache_s: f64) {
        if !self.quiet {
            eprintln!("{}", cache_line(r, cache_s));
        }
    }

    fn on_cache_refine(&mut self, r: &RefineReport) {
        if !self.quiet {
            // Its own line, after the pass line it follows.
            if self.tty {
                eprintln!();
            }
            eprintln!("{}", refine_line(r));
        }
    }

    fn on_pass(&mut self, r: &PassReport, _snapshot: &mut dyn FnMut() -> Option<Image>) -> Control {
        if !self.quiet {
            let mrays = r.rays as f64 / r.elapsed_s.max(1e-9) / 1e6;
            let line = format!(
                "pass {:>4} | tiles {:>5}/{:<5} active | {:>4} rays/pixel | {:>7.1} spp | error {:>8.4} | {:>7.2} Mrays/s | {:>6.1} s",
                r.pass, r.active_tiles, r.total_tiles, r.rays_per_pixel, r.spp_mean, r.max_tile_error, mrays, r.elapsed_s
            );
            let mut e = std::io::stderr().lock();
            if self.tty {
                let _ = write!(e, "\r{line}");
            } else {
                let _ = writeln!(e, "{line}");
            }
            let _ = e.flush();
        }
        if self.was_interrupted() {
            Control::Stop
        } else {
            Control::Continue
        }
    }
}

/// The progress line after the cache phase: its records and where its time went.
pub fn cache_line(r: &CacheReport, cache_s: f64) -> String {
    let error = r.record_error().map_or(String::new(), |(first, last)| {
        format!(
            ", record error {:.1} % -> {:.1} % RMS",
            100.0 * first,
            100.0 * last
        )
    });
    let shrunk = if r.probe_shrunk > 0 {
        format!(", {} radii below the probe's", r.probe_shrunk)
    } else {
        String::new()
    };
    format!(
        "cache: {} points ({} from coverage passes{shrunk}, {} gathered again), {:.1} rays per point{error}, {:.3} s: gbuffer {:.3} s, placement {:.3} s, gather {:.3} s, records {:.3} s, coverage {:.3} s, upload {:.3} s",
        r.points,
        r.coverage_points,
        r.refined_points,
        r.gather_rays as f64 / r.points.max(1) as f64,
        cache_s,
        r.gbuffer_s,
        r.placement_s,
        r.gather_s,
        r.records_s,
        r.coverage_s,
        r.upload_s
    )
}

/// The progress line of the balanced refinement: what it weighed and what it gathered.
pub fn refine_line(r: &RefineReport) -> String {
    let head = format!(
        "cache refinement at {:.1} spp (planned {:.0} spp, cache relMSE {:.2e}): {:.2} rounds a record",
        r.at_spp, r.planned_spp, r.cache_relmse, r.factor
    );
    if r.points == 0 {
        format!("{head}, none worth their rays")
    } else {
        format!(
            "{head}; {} records gathered again, {} rays, cache relMSE x{:.2} from here, {:.3} s",
            r.points, r.gather_rays, r.error_ratio, r.seconds
        )
    }
}
