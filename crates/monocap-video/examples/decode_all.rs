//! Decodes every frame of a video and reports frames/s and peak memory, the check behind
//! `monocap inspect --decode-all`: `cargo run --release -p monocap-video --example decode_all -- VIDEO`.
//! With `--planes` first, an MP4 is read through `Mp4Reader::next_planes` (the decoder's 4:2:0
//! planes, no RGB conversion). Build with `--features fast-alloc` to time what the `monocap`
//! binary does.

use std::time::Instant;

/// Peak resident memory of this process in KiB (Linux `VmHWM`), if readable.
fn peak_rss_kib() -> Option<u64> {
    let s = std::fs::read_to_string("/proc/self/status").ok()?;
    let line = s.lines().find(|l| l.starts_with("VmHWM:"))?;
    line.split_whitespace().nth(1)?.parse().ok()
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let mut args: Vec<String> = std::env::args().skip(1).collect();
    let planes = args.first().is_some_and(|a| a == "--planes");
    if planes {
        args.remove(0);
    }
    let Some(path) = args.first().cloned() else {
        eprintln!("usage: decode_all [--planes] VIDEO");
        std::process::exit(2);
    };
    let report = monocap_video::inspect(&path)?;
    println!("{report}");
    let mut src = monocap_video::open(&path)?;
    let mut mp4 = if planes {
        match monocap_video::Mp4Reader::open(&path)? {
            monocap_video::mp4::Mp4Open::Reader(r) => Some(r),
            monocap_video::mp4::Mp4Open::NeedsFfmpeg(why) => {
                return Err(format!("--planes needs the built-in MP4 decoder: {why}").into());
            }
        }
    } else {
        None
    };
    let start = Instant::now();
    let mut n = 0u64;
    loop {
        if let Some(r) = mp4.as_mut() {
            let Some(p) = r.next_planes()? else { break };
            std::hint::black_box(&p);
        } else {
            let Some(f) = src.next_frame()? else { break };
            std::hint::black_box(&f.image);
        }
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
