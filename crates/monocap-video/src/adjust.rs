//! A source read the way [`OpenOptions`] says: at another frame rate, and with interlaced
//! pictures rebuilt from their first field (or not) whatever the file's flags. Every reader
//! delivers frames as stored and only reports the field order it found, so this is the one
//! place that rebuilds them.

use crate::OpenOptions;
use crate::error::VideoError;
use crate::field::{FieldOrder, keep_first_field};
use crate::source::{Frame, FrameSource, VideoInfo};
use monocap_core::RgbImage;

/// A reader's frames with the options applied.
pub struct Adjusted {
    inner: Box<dyn FrameSource>,
    info: VideoInfo,
    /// The field every frame is rebuilt from.
    rebuild: Option<FieldOrder>,
    /// Frame times from the given rate instead of the reader's.
    retime: bool,
}

impl Adjusted {
    /// Wraps `inner`; `sequence` says it is an image sequence, which took its rate from the
    /// options when it was opened.
    pub fn new(inner: Box<dyn FrameSource>, opts: &OpenOptions, sequence: bool) -> Adjusted {
        let mut info = inner.info().clone();
        let mut retime = false;
        match opts.fps {
            Some(fps) if !sequence && fps.reduced() != info.fps.reduced() => {
                info.notes.push(format!(
                    "read at {fps} fps, as asked (the file says {} fps)",
                    info.fps
                ));
                info.fps = fps;
                retime = true;
            }
            None if sequence && info.frame_count.is_some_and(|n| n > 1) => {
                info.notes.push(format!(
                    "images carry no frame rate: read at {} fps (--fps sets it)",
                    info.fps
                ));
            }
            _ => {}
        }
        if let Some(note) = opts.fields.note(info.field_order) {
            info.notes.push(note);
        }
        let rebuild = opts.fields.rebuild(info.field_order);
        Adjusted {
            inner,
            info,
            rebuild,
            retime,
        }
    }

    fn adjust(&self, frame: Option<Frame>) -> Option<Frame> {
        let mut f = frame?;
        if let Some(order) = self.rebuild {
            keep_first_field(&mut f.image, order);
            if let Some(luma) = f.luma.as_mut() {
                keep_first_field(luma, order);
            }
        }
        if self.retime {
            f.time_s = self.info.time_of(f.index);
        }
        Some(f)
    }
}

impl FrameSource for Adjusted {
    fn info(&self) -> &VideoInfo {
        &self.info
    }

    fn next_frame(&mut self) -> Result<Option<Frame>, VideoError> {
        let f = self.inner.next_frame()?;
        Ok(self.adjust(f))
    }

    fn next_frame_reusing(&mut self, reuse: Option<RgbImage>) -> Result<Option<Frame>, VideoError> {
        let f = self.inner.next_frame_reusing(reuse)?;
        Ok(self.adjust(f))
    }

    fn seek(&mut self, index: u64) -> Result<(), VideoError> {
        self.inner.seek(index)
    }
}
