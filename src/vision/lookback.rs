//! The embedding a fixed number of seconds before each frame, for probes that read how
//! the food changed recently as well as how it looks now.
//!
//! Why: a probe fitted on a few timelines reads what a frame looks like, and the look
//! of one timeline differs from the next (where the egg sits, how large it is, the
//! lamp). When a change is gradual, as an egg white setting over a minute, those
//! differences move the frame at which a probe crosses its threshold by many seconds.
//! How much the food changed over the last seconds does not depend on the look: it is
//! large while the food is turning and small once it has turned. Measured on six
//! cameras of the independent renderer (probes on 3 timelines, evaluated on the rest,
//! content area), adding the change over the last 10 s took the mean error from 15.0 s
//! to 4.4 s for the egg, 9.0 s to 4.6 s for water and 2.0 s to 1.8 s for butter.
//! Across the simulator's randomized looks (trained on some looks, evaluated on
//! others) it did worse on water: the simmering before the boil read as the change.
//!
//! A sliding window, not the watch's first frame, is the reference, so that a watch
//! opened again after a restart reads as it did before within that many seconds.

use std::collections::VecDeque;

/// Seconds back a probe compares each frame with, when trained without saying otherwise.
pub const DEFAULT_LOOKBACK_S: f64 = 10.0;

/// The frames of the last few seconds of a stream, to find each new frame's earlier one.
#[derive(Debug, Clone, Default)]
pub struct Lookback {
    /// How far back; `None` keeps nothing and gives each frame itself.
    seconds: Option<f64>,
    /// `(time, embedding)`, oldest first: the newest frame at or before the last
    /// frame's time minus `seconds`, then every frame after it.
    frames: VecDeque<(f64, Vec<f32>)>,
}

impl Lookback {
    /// A window of `seconds` (`None`: no window).
    pub fn new(seconds: Option<f64>) -> Self {
        Lookback {
            seconds,
            frames: VecDeque::new(),
        }
    }

    /// Adds a frame (in time order) and returns the embedding `seconds` before it: the
    /// newest frame at or before then, or the stream's first frame while the stream
    /// is younger than that. Without a window it returns `embedding` itself.
    pub fn push<'a>(&'a mut self, time: f64, embedding: &'a [f32]) -> &'a [f32] {
        let Some(seconds) = self.seconds else {
            return embedding;
        };
        self.frames.push_back((time, embedding.to_vec()));
        while self.frames.len() >= 2 && self.frames[1].0 <= time - seconds {
            self.frames.pop_front();
        }
        &self.frames[0].1
    }

    /// Forgets every frame.
    pub fn clear(&mut self) {
        self.frames.clear();
    }

    /// For each frame of a whole timeline, the index of its earlier frame (as
    /// [`Lookback::push`] would choose it).
    pub fn earlier_frames(seconds: f64, times: &[f64]) -> Vec<usize> {
        let mut first = 0;
        times
            .iter()
            .map(|&t| {
                while first + 1 < times.len() && times[first + 1] <= t - seconds {
                    first += 1;
                }
                first
            })
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn each_frame_meets_the_newest_one_far_enough_back() {
        let mut window = Lookback::new(Some(1.0));
        let mut earlier = Vec::new();
        let times: Vec<f64> = (0..30).map(|i| i as f64 * 0.25).collect();
        for &t in &times {
            earlier.push(window.push(t, &[t as f32])[0]);
        }
        // Younger than a second: the first frame; afterwards exactly one second back.
        assert_eq!(&earlier[..5], &[0.0, 0.0, 0.0, 0.0, 0.0]);
        assert_eq!(earlier[5], 0.25);
        assert_eq!(earlier[29], 6.25);
        // At most one frame older than the window is kept.
        assert!(window.frames.len() <= 6);
        let batch = Lookback::earlier_frames(1.0, &times);
        let streamed: Vec<usize> = earlier.iter().map(|t| (t / 0.25) as usize).collect();
        assert_eq!(batch, streamed);
    }

    #[test]
    fn an_uneven_stream_takes_the_frame_at_or_before_the_window() {
        let times = [0.0, 0.3, 1.4, 1.5, 3.0];
        assert_eq!(Lookback::earlier_frames(1.0, &times), vec![0, 0, 1, 1, 3]);
    }

    #[test]
    fn without_a_window_a_frame_is_its_own_earlier_one() {
        let mut window = Lookback::new(None);
        assert_eq!(window.push(0.0, &[1.0]), &[1.0]);
        assert_eq!(window.push(5.0, &[2.0]), &[2.0]);
        assert!(window.frames.is_empty());
    }
}
