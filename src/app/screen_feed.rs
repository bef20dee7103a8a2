//! Pictures of one camera view for the screen, at the camera's own rate.

use std::collections::VecDeque;
use std::time::{Duration, Instant};

use image::RgbImage;
use image::imageops::FilterType;

use super::state::{Picture, next_picture_generation};
use crate::robot::{CameraFrame, FrameImage, PixelRect};

/// The longest side of a picture sent to the screen: a pane shows it in a few dozen
/// cells, so more pixels would only cost the terminal.
pub(crate) const PICTURE_SIZE: u32 = 96;
/// Pictures sent per second of wall time at most: what a terminal redraws smoothly.
/// A camera at 10 Hz in a kitchen at real speed is shown at its own rate; a kitchen
/// run faster than real time is shown at this rate.
pub(crate) const MAX_PICTURES_PER_SECOND: f64 = 30.0;
/// The stretch of frame stamps over which the camera's rate is measured.
const RATE_WINDOW: Duration = Duration::from_secs(2);

/// Which frames of one view go to the screen, and how fast that view's camera runs.
#[derive(Debug)]
pub(crate) struct ScreenFeed {
    view: String,
    /// The part of the frame shown (the gazing area); the whole frame when none.
    area: Option<PixelRect>,
    last_sent: Option<Instant>,
    /// Stamps of the view's frames of the last [`RATE_WINDOW`], oldest first.
    stamps: VecDeque<Duration>,
}

impl ScreenFeed {
    pub fn new(view: &str, area: Option<PixelRect>) -> Self {
        ScreenFeed {
            view: view.to_string(),
            area,
            last_sent: None,
            stamps: VecDeque::new(),
        }
    }

    pub fn view(&self) -> &str {
        &self.view
    }

    /// Counts a frame of the view toward the camera's rate.
    pub fn saw(&mut self, frame: &CameraFrame) {
        if frame.view != self.view {
            return;
        }
        if self.stamps.back().is_some_and(|&last| frame.stamp < last) {
            // A camera whose clock went back (a restarted driver) starts a new window.
            self.stamps.clear();
        }
        self.stamps.push_back(frame.stamp);
        while let (Some(&first), Some(&last)) = (self.stamps.front(), self.stamps.back()) {
            if last - first <= RATE_WINDOW {
                break;
            }
            self.stamps.pop_front();
        }
    }

    /// Frames per second of the camera's own time, over the last frames seen.
    pub(crate) fn camera_fps(&self) -> f64 {
        match (self.stamps.front(), self.stamps.back()) {
            (Some(&first), Some(&last)) if last > first => {
                (self.stamps.len() - 1) as f64 / (last - first).as_secs_f64()
            }
            _ => 0.0,
        }
    }

    /// True when a picture may go to the screen now: not faster than a terminal shows.
    fn due(&mut self) -> bool {
        let now = Instant::now();
        let due = self.last_sent.is_none_or(|last| {
            now.duration_since(last).as_secs_f64() >= 1.0 / MAX_PICTURES_PER_SECOND
        });
        if due {
            self.last_sent = Some(now);
        }
        due
    }

    /// The screen picture of an already decoded crop (the recogniser's), when one is due.
    pub(crate) fn offer_crop(&mut self, crop: &RgbImage) -> Option<Picture> {
        self.due().then(|| screen_picture(crop))
    }

    /// The screen picture of the newest of `frames` that belongs to the view, decoded
    /// and cut to the area, when one is due. Older frames are only counted: the eye
    /// needs the newest.
    pub(crate) fn offer_frames(&mut self, frames: &[CameraFrame]) -> Option<Picture> {
        for frame in frames {
            self.saw(frame);
        }
        let newest = frames.iter().rev().find(|f| f.view == self.view)?;
        if !self.due() {
            return None;
        }
        let image = decoded(&newest.image)?;
        Some(screen_picture(&cut(&image, self.area)))
    }
}

fn decoded(image: &FrameImage) -> Option<RgbImage> {
    match image {
        FrameImage::Rgb(rgb) => Some(rgb.as_ref().clone()),
        // The screen needs no JPEG: the pixels are at hand.
        FrameImage::Rendered(rendered) => Some(rendered.pixels().clone()),
        FrameImage::Jpeg(bytes) | FrameImage::Png(bytes) => {
            crate::vision::frame::decode_image(bytes, "camera frame").ok()
        }
    }
}

/// The part of `image` inside `area`, clipped to the image; the whole image when the
/// area is unknown or empty after clipping.
fn cut(image: &RgbImage, area: Option<PixelRect>) -> RgbImage {
    let (width, height) = image.dimensions();
    match area {
        Some(r) => {
            let (x0, y0) = (r.x0.min(width), r.y0.min(height));
            let (x1, y1) = (r.x1.min(width), r.y1.min(height));
            if x1 > x0 && y1 > y0 {
                image::imageops::crop_imm(image, x0, y0, x1 - x0, y1 - y0).to_image()
            } else {
                image.clone()
            }
        }
        None => image.clone(),
    }
}

/// A picture no larger than [`PICTURE_SIZE`] on its longest side.
pub(crate) fn screen_picture(crop: &RgbImage) -> Picture {
    let (width, height) = crop.dimensions();
    let scale = f64::from(PICTURE_SIZE) / f64::from(width.max(height).max(1));
    let small = if scale < 1.0 {
        image::imageops::resize(
            crop,
            ((f64::from(width) * scale) as u32).max(1),
            ((f64::from(height) * scale) as u32).max(1),
            FilterType::Triangle,
        )
    } else {
        crop.clone()
    };
    Picture {
        width: small.width(),
        height: small.height(),
        rgb: small.into_raw(),
        generation: next_picture_generation(),
    }
}

#[cfg(test)]
mod tests {
    use std::sync::Arc;

    use super::*;

    fn frame(view: &str, ms: u64, width: u32, height: u32) -> CameraFrame {
        CameraFrame {
            view: view.to_string(),
            stamp: Duration::from_millis(ms),
            image: FrameImage::Rgb(Arc::new(RgbImage::from_fn(width, height, |x, _| {
                image::Rgb([(x % 256) as u8, 0, 0])
            }))),
        }
    }

    #[test]
    fn the_camera_rate_comes_from_the_frames_stamps_of_the_view() {
        let mut feed = ScreenFeed::new("pot", None);
        for i in 0..30 {
            feed.saw(&frame("pot", 1_000 + i * 100, 4, 4));
            // Another view's frames do not count.
            feed.saw(&frame("pan", 1_000 + i * 33, 4, 4));
        }
        assert!(
            (feed.camera_fps() - 10.0).abs() < 1e-9,
            "{}",
            feed.camera_fps()
        );
        // A clock that goes back starts over instead of giving a negative rate.
        feed.saw(&frame("pot", 10, 4, 4));
        assert_eq!(feed.camera_fps(), 0.0);
    }

    #[test]
    fn the_newest_frame_of_the_view_is_cut_to_its_area_and_made_small() {
        let mut feed = ScreenFeed::new(
            "pot",
            Some(PixelRect {
                x0: 100,
                y0: 50,
                x1: 300,
                y1: 150,
            }),
        );
        let frames = [frame("pot", 0, 320, 240), frame("pan", 50, 32, 24)];
        let picture = feed
            .offer_frames(&frames)
            .expect("the first picture is due");
        // 200x100 of the area, scaled to 96 on its longest side.
        assert_eq!((picture.width, picture.height), (96, 48));
        // The next one within a thirtieth of a second waits.
        assert!(feed.offer_frames(&frames).is_none());
        // No frame of the view: nothing to show.
        let mut other = ScreenFeed::new("oven", None);
        assert!(other.offer_frames(&frames).is_none());
    }

    #[test]
    fn an_area_outside_the_frame_shows_the_whole_frame() {
        let image = RgbImage::new(40, 30);
        let outside = PixelRect {
            x0: 50,
            y0: 0,
            x1: 60,
            y1: 10,
        };
        assert_eq!(cut(&image, Some(outside)).dimensions(), (40, 30));
        let half = PixelRect {
            x0: 20,
            y0: 0,
            x1: 90,
            y1: 90,
        };
        assert_eq!(cut(&image, Some(half)).dimensions(), (20, 30));
    }
}
