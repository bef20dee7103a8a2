//! Labels to training data: frames of a labelled timeline before the annotated change
//! are class 0, frames after it class 1, with an optional margin around the change
//! left out. Timelines accumulate: each newly labelled recording extends the set.

use serde::{Deserialize, Serialize};

use super::VisionError;
use super::lookback::Lookback;

/// One training recording of a probe.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TrainingSource {
    /// The recording (path or name) as given.
    pub recording: String,
    /// The annotated change time, seconds from the recording's start.
    pub annotation: f64,
    /// The recording's length in seconds (its last frame's time); absent in probes
    /// trained before lengths were recorded.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub duration: Option<f64>,
}

/// The embeddings of one recording's frames with its annotated change time.
#[derive(Debug, Clone)]
pub struct LabelledTimeline {
    /// The recording's name or path.
    pub name: String,
    /// Frame times in seconds from the recording's start.
    pub times: Vec<f64>,
    /// One embedding per frame.
    pub embeddings: Vec<Vec<f32>>,
    /// When the change happened, seconds from the start.
    pub annotation: f64,
}

/// Samples for training a probe, grouped by recording.
#[derive(Debug, Clone, Default)]
pub struct TrainingSet {
    /// Embedding length.
    pub dim: usize,
    /// The samples.
    pub embeddings: Vec<Vec<f32>>,
    /// `true` for frames after the change.
    pub labels: Vec<bool>,
    /// Which timeline each sample came from (index into `sources`).
    pub group: Vec<usize>,
    /// Each sample's time, seconds from its recording's start.
    pub times: Vec<f64>,
    /// The timelines that were added.
    pub sources: Vec<TrainingSource>,
    /// Seconds back each sample is compared with (see [`super::lookback`]); `None`
    /// when the probe reads the embedding alone.
    pub lookback_s: Option<f64>,
    /// With `lookback_s`, each sample's earlier embedding from its own timeline
    /// (taken over all its frames, also those the margin leaves out); else empty.
    pub earlier: Vec<Vec<f32>>,
}

impl TrainingSet {
    /// An empty set for embeddings of length `dim`.
    pub fn new(dim: usize) -> Self {
        TrainingSet {
            dim,
            ..Default::default()
        }
    }

    /// The same set comparing each sample with its embedding `seconds` earlier.
    pub fn looking_back(mut self, seconds: Option<f64>) -> Self {
        self.lookback_s = seconds;
        self
    }

    /// Number of samples.
    pub fn len(&self) -> usize {
        self.labels.len()
    }

    /// Whether there are no samples.
    pub fn is_empty(&self) -> bool {
        self.labels.is_empty()
    }

    /// Adds a timeline's frames, leaving out those within `margin` seconds of the
    /// change; returns how many samples were added.
    pub fn add(&mut self, timeline: &LabelledTimeline, margin: f64) -> Result<usize, VisionError> {
        if timeline.times.len() != timeline.embeddings.len() {
            return Err(VisionError::Mismatch(format!(
                "{}: {} times but {} embeddings",
                timeline.name,
                timeline.times.len(),
                timeline.embeddings.len()
            )));
        }
        if margin.is_nan() || margin < 0.0 {
            return Err(VisionError::Training(format!(
                "margin {margin} must be 0 or more seconds"
            )));
        }
        if let Some(seconds) = self.lookback_s
            && !(seconds.is_finite() && seconds > 0.0)
        {
            return Err(VisionError::Training(format!(
                "lookback {seconds} must be a positive number of seconds"
            )));
        }
        let earlier = self
            .lookback_s
            .map(|s| Lookback::earlier_frames(s, &timeline.times));
        let group = self.sources.len();
        let mut added = 0;
        for (i, (t, e)) in timeline.times.iter().zip(&timeline.embeddings).enumerate() {
            if e.len() != self.dim {
                return Err(VisionError::Mismatch(format!(
                    "{}: embedding of {} values, expected {}",
                    timeline.name,
                    e.len(),
                    self.dim
                )));
            }
            if (t - timeline.annotation).abs() < margin {
                continue;
            }
            self.embeddings.push(e.clone());
            if let Some(earlier) = &earlier {
                self.earlier.push(timeline.embeddings[earlier[i]].clone());
            }
            self.labels.push(*t >= timeline.annotation);
            self.group.push(group);
            self.times.push(*t);
            added += 1;
        }
        self.sources.push(TrainingSource {
            recording: timeline.name.clone(),
            annotation: timeline.annotation,
            duration: timeline.times.last().copied(),
        });
        Ok(added)
    }

    /// Splits sample indices into training and validation: within each timeline,
    /// consecutive blocks of `block` samples, one block out of every `every` going to
    /// validation (the middle one of each run, so no timeline loses its start or end).
    pub(crate) fn validation_split(&self, block: usize, every: usize) -> (Vec<usize>, Vec<usize>) {
        let block = block.max(1);
        let every = every.max(2);
        let mut train = Vec::new();
        let mut val = Vec::new();
        let mut position = vec![0usize; self.sources.len().max(1)];
        for (i, &g) in self.group.iter().enumerate() {
            let k = position[g] / block;
            position[g] += 1;
            if k % every == every / 2 {
                val.push(i);
            } else {
                train.push(i);
            }
        }
        (train, val)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn timeline(n: usize, annotation: f64) -> LabelledTimeline {
        LabelledTimeline {
            name: "t".into(),
            times: (0..n).map(|i| i as f64 * 0.1).collect(),
            embeddings: (0..n).map(|i| vec![i as f32]).collect(),
            annotation,
        }
    }

    #[test]
    fn labels_follow_the_annotation_and_margin() {
        let mut set = TrainingSet::new(1);
        assert_eq!(set.add(&timeline(100, 5.0), 0.0).unwrap(), 100);
        assert_eq!(set.labels.iter().filter(|v| **v).count(), 50);
        assert!(!set.labels[49] && set.labels[50]);
        // A 1 s margin drops frames from 4.05 s to 5.95 s: 4.1 .. 5.9 (19 frames).
        let added = set.add(&timeline(100, 5.0), 1.0).unwrap();
        assert_eq!(added, 100 - 19);
        assert_eq!(set.sources.len(), 2);
        assert!(set.add(&timeline(3, 0.1), -1.0).is_err());
    }

    #[test]
    fn a_looking_back_set_pairs_each_sample_with_its_own_timelines_earlier_frame() {
        let mut set = TrainingSet::new(1).looking_back(Some(2.0));
        set.add(&timeline(100, 5.0), 1.0).unwrap();
        assert_eq!(set.earlier.len(), set.len());
        for (e, past) in set.embeddings.iter().zip(&set.earlier) {
            // Frame i is at 0.1 i s: its earlier frame is 20 frames back, or the first.
            let expected = (e[0] - 20.0).max(0.0);
            assert!((past[0] - expected).abs() < 1.5, "{e:?} {past:?}");
        }
        // The frames the margin leaves out still serve as earlier frames.
        let after = set.times.iter().position(|t| *t > 5.9).unwrap();
        assert!((set.earlier[after][0] - 40.0).abs() < 1.5);
        let mut bad = TrainingSet::new(1).looking_back(Some(0.0));
        assert!(bad.add(&timeline(3, 0.1), 0.0).is_err());
    }

    #[test]
    fn validation_blocks_come_from_every_timeline() {
        let mut set = TrainingSet::new(1);
        set.add(&timeline(100, 5.0), 0.0).unwrap();
        set.add(&timeline(100, 5.0), 0.0).unwrap();
        let (train, val) = set.validation_split(10, 5);
        assert_eq!(train.len() + val.len(), 200);
        assert_eq!(val.len(), 40);
        assert!(val.iter().any(|&i| set.group[i] == 0) && val.iter().any(|&i| set.group[i] == 1));
        assert!(val.contains(&20) && !val.contains(&19));
    }
}
