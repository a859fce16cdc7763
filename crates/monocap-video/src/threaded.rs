//! Decoding on its own thread, ahead of the consumer, through a bounded queue: on two cores,
//! decode and analysis overlap while memory stays at `capacity` frames.

use crate::VideoError;
use crate::source::{Frame, FrameSource, VideoInfo};
use monocap_core::RgbImage;
use std::sync::mpsc::{Receiver, Sender, SyncSender, channel, sync_channel};
use std::thread::JoinHandle;

/// A source decoding on a background thread; frames arrive in order through a bounded queue.
pub struct DecoderThread {
    info: VideoInfo,
    rx: Option<Receiver<Result<Frame, VideoError>>>,
    recycle: Sender<RgbImage>,
    handle: Option<JoinHandle<()>>,
}

/// Hands images the consumer is done with back to the decoding thread, which converts later
/// frames into them ([`FrameSource::next_frame_reusing`]) instead of allocating new ones.
#[derive(Clone, Debug)]
pub struct Recycler(Sender<RgbImage>);

impl Recycler {
    /// Gives `image` back (dropped if the decoder has stopped).
    pub fn give(&self, image: RgbImage) {
        let _ = self.0.send(image);
    }
}

/// Moves `source` to a new thread that decodes up to `capacity` frames ahead (at least 1).
pub fn spawn_decoder(mut source: Box<dyn FrameSource>, capacity: usize) -> DecoderThread {
    let info = source.info().clone();
    let (tx, rx): (SyncSender<Result<Frame, VideoError>>, _) = sync_channel(capacity.max(1));
    let (recycle, returned) = channel::<RgbImage>();
    let handle = std::thread::Builder::new()
        .name("monocap-decode".into())
        .spawn(move || {
            loop {
                // The consumer gives back at most one image per frame and each frame takes at
                // most one, so returned images do not pile up: use one if there is one.
                let reuse = returned.try_recv().ok();
                match source.next_frame_reusing(reuse) {
                    Ok(Some(f)) => {
                        if tx.send(Ok(f)).is_err() {
                            break; // consumer gone
                        }
                    }
                    Ok(None) => break,
                    Err(e) => {
                        let _ = tx.send(Err(e));
                        break;
                    }
                }
            }
        })
        .ok();
    DecoderThread {
        info,
        rx: Some(rx),
        recycle,
        handle,
    }
}

impl DecoderThread {
    /// What the source said about the video.
    pub fn info(&self) -> &VideoInfo {
        &self.info
    }

    /// A handle for giving finished frames' images back to the decoder.
    pub fn recycler(&self) -> Recycler {
        Recycler(self.recycle.clone())
    }

    /// The next frame in order; `Ok(None)` at the end; the source's error if it failed.
    pub fn next_frame(&mut self) -> Result<Option<Frame>, VideoError> {
        if self.handle.is_none() && self.rx.is_some() {
            // The thread could not be spawned at all.
            self.rx = None;
            return Err(VideoError::Thread(
                "could not start the decoding thread".into(),
            ));
        }
        let Some(rx) = self.rx.as_ref() else {
            return Ok(None);
        };
        match rx.recv() {
            Ok(Ok(f)) => Ok(Some(f)),
            Ok(Err(e)) => {
                self.rx = None;
                Err(e)
            }
            Err(_) => {
                self.rx = None;
                // The sender is gone: either a clean end or a panic in the decoder.
                if let Some(h) = self.handle.take()
                    && h.join().is_err()
                {
                    return Err(VideoError::Thread("the decoder panicked".into()));
                }
                Ok(None)
            }
        }
    }
}

impl Iterator for DecoderThread {
    type Item = Result<Frame, VideoError>;
    fn next(&mut self) -> Option<Self::Item> {
        self.next_frame().transpose()
    }
}

impl Drop for DecoderThread {
    fn drop(&mut self) {
        // Dropping the receiver makes the thread's next send fail, so it stops promptly.
        self.rx = None;
        if let Some(h) = self.handle.take() {
            let _ = h.join();
        }
    }
}
