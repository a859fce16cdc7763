//! Decodes every frame of a video and reports frames/s and peak memory, the check behind
//! `monocap inspect --decode-all`: `cargo run --release -p monocap-video --example decode_all -- VIDEO`.

use std::time::Instant;

/// Peak resident memory of this process in KiB (Linux `VmHWM`), if readable.
fn peak_rss_kib() -> Option<u64> {
    let s = std::fs::read_to_string("/proc/self/status").ok()?;
    let line = s.lines().find(|l| l.starts_with("VmHWM:"))?;
    line.split_whitespace().nth(1)?.parse().ok()
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let Some(path) = std::env::args().nth(1) else {
        eprintln!("usage: decode_all VIDEO");
        std::process::exit(2);
    };
    let report = monocap_video::inspect(&path)?;
    println!("{report}");
    let mut src = monocap_video::open(&path)?;
    let start = Instant::now();
    let mut n = 0u64;
    while let Some(f) = src.next_frame()? {
        std::hint::black_box(&f.image);
        n += 1;
        if n.is_multiple_of(500) {
            println!(
                "  {n} frames, {:.1} frames/s, peak RSS {} MiB",
                n as f64 / start.elapsed().as_secs_f64(),
                peak_rss_kib().unwrap_or(0) / 1024
            );
        }
    }
    let secs = start.elapsed().as_secs_f64();
    println!(
        "decoded {n} frames in {secs:.2} s = {:.1} frames/s; peak RSS {} MiB",
        n as f64 / secs,
        peak_rss_kib().unwrap_or(0) / 1024
    );
    Ok(())
}
