//! Efficiency and bounded allocation, measured with a counting allocator (deterministic, unlike
//! wall-clock time): parsing the 4511-frame CMU file allocates a few blocks per frame, never
//! one per token, and an absurd `Frames:` count reserves nothing beyond what the text holds.

mod common;

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;

/// Counts allocations and bytes made by the current thread (tests run on their own threads,
/// so the harness's own allocations are not counted).
struct Counting;

thread_local! {
    static BLOCKS: Cell<usize> = const { Cell::new(0) };
    static BYTES: Cell<usize> = const { Cell::new(0) };
}

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        let _ = BLOCKS.try_with(|c| c.set(c.get() + 1));
        let _ = BYTES.try_with(|c| c.set(c.get() + layout.size()));
        // SAFETY: forwarded unchanged to the system allocator.
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        // SAFETY: `ptr` came from `alloc` above with this layout.
        unsafe { System.dealloc(ptr, layout) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

fn counted<T>(f: impl FnOnce() -> T) -> (T, usize, usize) {
    let (b0, y0) = (BLOCKS.with(Cell::get), BYTES.with(Cell::get));
    let out = f();
    (out, BLOCKS.with(Cell::get) - b0, BYTES.with(Cell::get) - y0)
}

#[test]
fn parsing_cmu_01_03_allocates_per_frame_not_per_token() {
    let Some(dir) = monocap_testkit::shared_data("bvh") else {
        return;
    };
    let text = std::fs::read_to_string(dir.join("cmu_01_03.bvh")).expect("read cmu_01_03.bvh");
    let start = std::time::Instant::now();
    let (motion, blocks, bytes) = counted(|| monocap_bvh::parse(&text, "cmu_01_03.bvh"));
    let elapsed = start.elapsed();
    let motion = motion.unwrap_or_else(|e| panic!("{e}"));
    let frames = motion.frames.len();
    assert_eq!(frames, 4511);
    // Two vectors per pose (translations, rotations) plus a fixed amount for the hierarchy;
    // a String per token would be 96 per frame.
    const BLOCKS_PER_FRAME: usize = 2;
    const HIERARCHY_BLOCKS: usize = 500;
    eprintln!(
        "parsed {frames} frames x {} joints in {elapsed:?} ({blocks} allocations, {bytes} bytes)",
        motion.skeleton.len()
    );
    assert!(
        blocks <= BLOCKS_PER_FRAME * frames + HIERARCHY_BLOCKS,
        "{blocks} allocations for {frames} frames"
    );
}

#[test]
fn absurd_frame_count_reserves_nothing_big() {
    let text = "HIERARCHY\nROOT r\n{\nOFFSET 0 0 0\nCHANNELS 3 Zrotation Xrotation Yrotation\n}\n\
                MOTION\nFrames: 18446744073709551615\nFrame Time: 0.1\n1 2 3\n";
    let (result, _, bytes) = counted(|| monocap_bvh::parse(text, "huge.bvh"));
    let err = result.unwrap_err();
    assert_eq!(
        err.to_string(),
        "huge.bvh:11:1: file ends after 1 of 18446744073709551615 frames (declared at 8:9)"
    );
    /// Generous: the hierarchy, one pose and the message take a few hundred bytes.
    const MAX_BYTES: usize = 16 * 1024;
    assert!(bytes < MAX_BYTES, "{bytes} bytes allocated");
}
