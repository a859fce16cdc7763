//! A damaged MP4 ends in a typed error, and the panics the container parser or a decoder raise
//! on the way (caught inside monocap-video) print nothing: the user sees one clear error, not a
//! Rust backtrace notice. Its own test binary, because it installs a panic hook.

use monocap_video::{FfmpegLocation, OpenOptions, open_with};
use std::path::Path;
use std::sync::Mutex;

/// Messages of the panics that reached the test's hook.
static REPORTED: Mutex<Vec<String>> = Mutex::new(Vec::new());

#[test]
fn caught_decoder_panics_print_nothing_and_others_still_do() {
    std::panic::set_hook(Box::new(|info| {
        REPORTED.lock().unwrap().push(info.to_string());
    }));
    let dir = tempfile::tempdir().unwrap();
    let opts = OpenOptions {
        ffmpeg: FfmpegLocation::Disabled,
        ..Default::default()
    };
    let fixtures = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures");
    let mut errors = 0;
    for name in [
        "h264_high_bframes.mp4",
        "h264_faststart.mp4",
        "hevc_main.mp4",
    ] {
        let original = std::fs::read(fixtures.join(name)).unwrap();
        // Every 0xFF run over the first 2 KB (box sizes and the sample tables) and truncations.
        for i in (0..original.len().min(2048)).step_by(7) {
            let mut bytes = original.clone();
            for b in bytes.iter_mut().skip(i).take(4) {
                *b = 0xFF;
            }
            if i % 3 == 0 {
                bytes.truncate(i.max(1) * 3);
            }
            let p = dir.path().join(format!("{i}_{name}"));
            std::fs::write(&p, &bytes).unwrap();
            match open_with(&p, &opts) {
                Ok(mut src) => {
                    for _ in 0..8 {
                        match src.next_frame() {
                            Ok(Some(_)) => {}
                            Ok(None) => break,
                            Err(_) => {
                                errors += 1;
                                break;
                            }
                        }
                    }
                }
                Err(_) => errors += 1,
            }
        }
    }
    // A panic outside the decoders still reaches the hook that was there before.
    let _ = std::panic::catch_unwind(|| panic!("not a decoder"));
    // The default hook again, so a failing assertion below prints.
    drop(std::panic::take_hook());
    let reported = REPORTED.lock().unwrap().clone();
    assert!(
        errors > 50,
        "{errors} errors: the mutations should break most files"
    );
    assert_eq!(reported.len(), 1, "{reported:#?}");
    assert!(reported[0].contains("not a decoder"), "{reported:#?}");
}
