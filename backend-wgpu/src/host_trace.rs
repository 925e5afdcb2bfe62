//! A timeline of the host's side of a render: how long each submission took to record and
//! submit, and how long each read-back waited for the GPU.
//!
//! The kernel profiler ([`crate::profile`]) says how long the GPU ran; this says what the host
//! did meanwhile. Where a render's wall time is much longer than its kernels' time, the GPU
//! idled, and the timeline shows whether it waited for the host to record commands or the host
//! waited for read-backs. Off by default ([`crate::WgpuDevice::set_host_trace`]); when off it
//! costs one uncontended lock per submission.

use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::time::Instant;

/// What the host was doing.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord)]
pub enum HostEventKind {
    /// Recording and submitting one command buffer (`size` = commands in it).
    Submit,
    /// Waiting for a read-back and copying it out (`size` = bytes).
    Wait,
}

/// One entry of the timeline.
#[derive(Clone, Debug)]
pub struct HostEvent {
    /// Submission or wait.
    pub kind: HostEventKind,
    /// The submission's label (`"readback"` or `"probe"` for waits).
    pub label: String,
    /// Commands submitted, or bytes read back.
    pub size: u64,
    /// When it began, in ms since the trace started.
    pub start_ms: f64,
    /// How long the host spent in it, in ms.
    pub host_ms: f64,
}

/// The recorded timeline.
#[derive(Clone, Debug)]
pub struct HostTrace {
    start: Instant,
    /// The events, in the order they began.
    pub events: Vec<HostEvent>,
}

impl Default for HostTrace {
    fn default() -> Self {
        HostTrace {
            start: Instant::now(),
            events: Vec::new(),
        }
    }
}

impl HostTrace {
    /// Records an event that began at `began` and ends now.
    pub fn record(&mut self, kind: HostEventKind, label: &str, size: u64, began: Instant) {
        let now = Instant::now();
        self.events.push(HostEvent {
            kind,
            label: label.to_owned(),
            size,
            start_ms: began.saturating_duration_since(self.start).as_secs_f64() * 1e3,
            host_ms: now.saturating_duration_since(began).as_secs_f64() * 1e3,
        });
    }

    /// [`HostTrace::summary_between`] over the whole trace.
    pub fn summary(&self) -> String {
        self.summary_between(0.0, f64::INFINITY)
    }

    /// One line per (kind, label) of the events that began in `[from_ms, to_ms)`: events,
    /// commands or bytes, and host ms; then the totals and what is left of the window (the
    /// host's own work: placement, record building, the driver).
    pub fn summary_between(&self, from_ms: f64, to_ms: f64) -> String {
        let mut by: BTreeMap<(HostEventKind, &str), (usize, u64, f64)> = BTreeMap::new();
        let window: Vec<&HostEvent> = self
            .events
            .iter()
            .filter(|e| e.start_ms >= from_ms && e.start_ms < to_ms)
            .collect();
        for e in &window {
            let s = by.entry((e.kind, e.label.as_str())).or_default();
            s.0 += 1;
            s.1 += e.size;
            s.2 += e.host_ms;
        }
        let mut out = String::new();
        let (mut submit, mut wait) = (0.0, 0.0);
        for ((kind, label), (n, size, ms)) in &by {
            let (what, unit) = match kind {
                HostEventKind::Submit => {
                    submit += ms;
                    ("submit", "commands")
                }
                HostEventKind::Wait => {
                    wait += ms;
                    ("wait", "bytes")
                }
            };
            let _ = writeln!(
                out,
                "    {what:<6} {label:<16} {n:>5} x {size:>10} {unit:<8} {ms:>9.2} ms",
            );
        }
        let end = window
            .iter()
            .map(|e| e.start_ms + e.host_ms)
            .fold(from_ms, f64::max);
        let span = end - from_ms;
        let _ = writeln!(
            out,
            "    {span:.2} ms from {from_ms:.2}: recording+submitting {submit:.2} ms, waiting for read-backs {wait:.2} ms, other host work {:.2} ms",
            (span - submit - wait).max(0.0)
        );
        out
    }

    /// The timeline as CSV (`kind,label,size,start_ms,host_ms`).
    pub fn to_csv(&self) -> String {
        let mut out = String::from("kind,label,size,start_ms,host_ms\n");
        for e in &self.events {
            let kind = match e.kind {
                HostEventKind::Submit => "submit",
                HostEventKind::Wait => "wait",
            };
            let _ = writeln!(
                out,
                "{kind},{},{},{:.4},{:.4}",
                e.label, e.size, e.start_ms, e.host_ms
            );
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn summary_groups_by_kind_and_label() {
        let mut t = HostTrace::default();
        let t0 = Instant::now();
        t.record(HostEventKind::Submit, "bounces", 20, t0);
        t.record(HostEventKind::Submit, "bounces", 20, t0);
        t.record(HostEventKind::Wait, "readback", 64, t0);
        let s = t.summary();
        assert!(s.contains("submit bounces"), "{s}");
        assert!(s.contains("2 x         40 commands"), "{s}");
        assert!(s.contains("wait   readback"), "{s}");
        assert!(!t.summary_between(1e9, 2e9).contains("bounces"));
        let csv = t.to_csv();
        assert_eq!(csv.lines().count(), 4);
        assert!(csv.lines().nth(3).unwrap().starts_with("wait,readback,64,"));
    }
}
