//! Evaluation: run a probe and the detector over annotated timelines and report the
//! paper's table (state, annotation time, estimated time, difference), and draw the
//! confidence traces with the threshold, the annotation and the estimate.

use std::path::Path;

use serde::Serialize;

use super::cache::CachedEmbeddings;
use super::detector::{Detector, DetectorConfig, Trace};
use super::{Probe, VisionError};

/// One evaluated timeline.
#[derive(Debug, Clone, Serialize)]
pub struct EvalRow {
    /// The state whose change was detected.
    pub state: String,
    /// The recording.
    pub recording: String,
    /// Which probe variant (for comparisons); empty for a plain evaluation.
    pub variant: String,
    /// The annotated change, seconds from the start.
    pub annotation: f64,
    /// The detected change, if any.
    pub estimate: Option<f64>,
    /// `(time, p)` for every frame.
    #[serde(skip)]
    pub trace: Trace,
}

impl EvalRow {
    /// Estimate minus annotation (negative: detected early).
    pub fn difference(&self) -> Option<f64> {
        self.estimate.map(|e| e - self.annotation)
    }
}

/// Runs the probe and the detector over embedded frames.
pub fn evaluate(
    probe: &Probe,
    recording: &str,
    variant: &str,
    embeddings: &CachedEmbeddings,
    annotation: f64,
    config: DetectorConfig,
) -> Result<EvalRow, VisionError> {
    let mut detector = Detector::new(config)?;
    let mut lookback = probe.lookback();
    for (t, e) in embeddings.times.iter().zip(&embeddings.embeddings) {
        let earlier = lookback.push(*t, e);
        let (p, familiar) = probe.assess(e, earlier)?;
        detector.push_assessed(*t, p, familiar);
    }
    Ok(EvalRow {
        state: probe.state.clone(),
        recording: recording.to_string(),
        variant: variant.to_string(),
        annotation,
        estimate: detector.detection().map(|d| d.time),
        trace: detector.trace().to_vec(),
    })
}

fn seconds(v: Option<f64>) -> String {
    v.map_or_else(|| "none".to_string(), |v| format!("{v:.1}s"))
}

fn signed(v: Option<f64>) -> String {
    v.map_or_else(|| "-".to_string(), |v| format!("{v:+.1}s"))
}

/// The paper's table, one line per timeline.
pub fn format_table(rows: &[EvalRow]) -> String {
    let mut out = String::new();
    let show_variant = rows.iter().any(|r| !r.variant.is_empty());
    let w_state = rows.iter().map(|r| r.state.len()).max().unwrap_or(0).max(5);
    let w_rec = rows
        .iter()
        .map(|r| r.recording.len())
        .max()
        .unwrap_or(0)
        .max(9);
    let w_var = rows
        .iter()
        .map(|r| r.variant.len())
        .max()
        .unwrap_or(0)
        .max(7);
    if show_variant {
        out.push_str(&format!("{:<w_var$}  ", "variant"));
    }
    out.push_str(&format!(
        "{:<w_state$}  {:<w_rec$}  {:>10}  {:>9}  {:>10}\n",
        "state", "recording", "annotation", "estimate", "difference"
    ));
    for r in rows {
        if show_variant {
            out.push_str(&format!("{:<w_var$}  ", r.variant));
        }
        out.push_str(&format!(
            "{:<w_state$}  {:<w_rec$}  {:>9.1}s  {:>9}  {:>10}\n",
            r.state,
            r.recording,
            r.annotation,
            seconds(r.estimate),
            signed(r.difference())
        ));
    }
    out
}

/// Summary per variant: timelines, detections, mean and largest absolute difference.
pub fn format_summary(rows: &[EvalRow]) -> String {
    let mut variants: Vec<&str> = Vec::new();
    for r in rows {
        if !variants.contains(&r.variant.as_str()) {
            variants.push(&r.variant);
        }
    }
    let mut out = String::new();
    for v in variants {
        let of: Vec<&EvalRow> = rows.iter().filter(|r| r.variant == v).collect();
        let diffs: Vec<f64> = of
            .iter()
            .filter_map(|r| r.difference())
            .map(f64::abs)
            .collect();
        let mean = if diffs.is_empty() {
            f64::NAN
        } else {
            diffs.iter().sum::<f64>() / diffs.len() as f64
        };
        let max = diffs.iter().copied().fold(0.0, f64::max);
        let name = if v.is_empty() { "all" } else { v };
        out.push_str(&format!(
            "{name}: {} of {} detected, mean |difference| {mean:.2} s, largest {max:.2} s\n",
            diffs.len(),
            of.len()
        ));
    }
    out
}

/// Draws each row's confidence over time (one panel per row, blue) with the threshold
/// (black), the annotation (green) and the estimate (red) into a PNG file, on a grid of
/// 0.25 in probability and 10 s in time.
pub fn plot(rows: &[EvalRow], threshold: f64, path: &Path) -> Result<(), VisionError> {
    use plotters::prelude::*;
    if rows.is_empty() {
        return Err(VisionError::Input("nothing to plot".into()));
    }
    let err = |e: String| VisionError::Input(format!("plot {}: {e}", path.display()));
    let panel_h = 220u32;
    let height = panel_h * rows.len() as u32;
    {
        let root = BitMapBackend::new(path, (900, height)).into_drawing_area();
        root.fill(&WHITE).map_err(|e| err(e.to_string()))?;
        let panels = root.split_evenly((rows.len(), 1));
        for (row, area) in rows.iter().zip(&panels) {
            let t_end = row
                .trace
                .last()
                .map_or(1.0, |p| p.0)
                .max(row.annotation)
                .max(1e-3);
            let mut chart = ChartBuilder::on(area)
                .margin(10)
                .build_cartesian_2d(0.0..t_end, 0.0..1.0)
                .map_err(|e| err(e.to_string()))?;
            // The bitmap backend has no fonts here, so the grid is drawn as plain lines:
            // every 0.25 of probability and every 10 s.
            let grey = RGBColor(220, 220, 220);
            for k in 0..=4 {
                let p = k as f64 / 4.0;
                chart
                    .draw_series(LineSeries::new([(0.0, p), (t_end, p)], &grey))
                    .map_err(|e| err(e.to_string()))?;
            }
            let mut s = 0.0;
            while s <= t_end {
                chart
                    .draw_series(LineSeries::new([(s, 0.0), (s, 1.0)], &grey))
                    .map_err(|e| err(e.to_string()))?;
                s += 10.0;
            }
            chart
                .draw_series(LineSeries::new(row.trace.iter().copied(), &BLUE))
                .map_err(|e| err(e.to_string()))?;
            chart
                .draw_series(LineSeries::new(
                    [(0.0, threshold), (t_end, threshold)],
                    &BLACK,
                ))
                .map_err(|e| err(e.to_string()))?;
            chart
                .draw_series(LineSeries::new(
                    [(row.annotation, 0.0), (row.annotation, 1.0)],
                    &GREEN,
                ))
                .map_err(|e| err(e.to_string()))?;
            if let Some(e) = row.estimate {
                chart
                    .draw_series(LineSeries::new([(e, 0.0), (e, 1.0)], &RED))
                    .map_err(|e| err(e.to_string()))?;
            }
        }
        root.present().map_err(|e| err(e.to_string()))?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn row(variant: &str, estimate: Option<f64>) -> EvalRow {
        EvalRow {
            state: "melted-butter".into(),
            recording: "a.mcap".into(),
            variant: variant.into(),
            annotation: 10.0,
            estimate,
            trace: vec![(0.0, 0.1), (10.0, 0.9)],
        }
    }

    #[test]
    fn table_shows_signed_differences() {
        let rows = [row("", Some(8.5)), row("", None)];
        let table = format_table(&rows);
        assert!(table.contains("-1.5s"), "{table}");
        assert!(
            table.contains("none") && !table.contains("nones"),
            "{table}"
        );
        let summary = format_summary(&rows);
        assert!(summary.contains("1 of 2 detected"), "{summary}");
    }
}
