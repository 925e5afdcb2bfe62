//! Session 23 diagnostic (not part of the workspace): what filling a fresh host buffer of the
//! G-buffer's size (196,608 texels of 32 bytes, 6.3 MB) costs, and how many minor page faults
//! it takes, first alone and then after a render-like burst of large allocations is freed.
//! Build: `rustc -O -o diag_alloc bench-results/h100-session23/diag_alloc.rs`.
use std::hint::black_box;
use std::time::Instant;

fn minflt() -> u64 {
    let s = std::fs::read_to_string("/proc/self/stat").unwrap_or_default();
    // Field 10 (minflt), after the parenthesised command name.
    let rest = s.rsplit(')').next().unwrap_or("");
    rest.split_whitespace().nth(7).and_then(|v| v.parse().ok()).unwrap_or(0)
}

fn fill(label: &str, n: usize) {
    let (f0, t) = (minflt(), Instant::now());
    let v = vec![[u32::MAX; 8]; n];
    black_box(&v);
    let dt = t.elapsed().as_secs_f64() * 1e3;
    println!("{label:<34} {:>7.3} ms {:>6} faults", dt, minflt() - f0);
    drop(v);
}

fn main() {
    let n = 196_608;
    for i in 0..5 {
        fill(&format!("fill 6.3 MB, alone #{i}"), n);
    }
    for i in 0..5 {
        // A render's other large host buffers (film, records, masks, read-backs), then freed.
        let burst: Vec<Vec<u8>> = [3_158_016usize, 867_312, 536_544, 6_291_456, 1_500_000, 800_000]
            .iter()
            .map(|&b| vec![1u8; b])
            .collect();
        black_box(&burst);
        drop(burst);
        fill(&format!("fill 6.3 MB, after a burst #{i}"), n);
    }
    let t = Instant::now();
    let hs: Vec<_> = (0..16).map(|_| std::thread::spawn(|| black_box(1))).collect();
    for h in hs {
        let _ = h.join();
    }
    println!("16 thread spawns + joins          {:>7.3} ms", t.elapsed().as_secs_f64() * 1e3);
}
