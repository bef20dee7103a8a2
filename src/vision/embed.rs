//! Embedding a whole timeline: decode each frame, take its gazing area, encode in
//! batches of the encoder's size, and keep the result in the embedding cache.

use super::cache::{CacheKey, CachedEmbeddings, EmbeddingCache};
use super::source::Source;
use super::{CropView, Encoder, Frame, GazingArea, VisionError};

/// Embeds decoded frames, each with its gazing area in its own pixels.
fn embed_decoded(
    frames: &[(Frame, Option<GazingArea>)],
    encoder: &mut dyn Encoder,
) -> Result<Vec<Vec<f32>>, VisionError> {
    let mut out = Vec::with_capacity(frames.len());
    for chunk in frames.chunks(encoder.max_batch().max(1)) {
        let views = chunk
            .iter()
            .map(|(f, area)| match area {
                Some(a) => a.view(&f.image),
                None => Ok(CropView::whole(&f.image)),
            })
            .collect::<Result<Vec<_>, _>>()?;
        out.extend(encoder.encode(&views)?);
    }
    Ok(out)
}

/// Embeds every frame of `topic` in `source`, using and filling `cache` when given;
/// `progress` is called with the number of frames done so far.
pub fn embed_source(
    source: &Source,
    topic: &str,
    area: Option<&GazingArea>,
    encoder: &mut dyn Encoder,
    cache: Option<&EmbeddingCache>,
    progress: &mut dyn FnMut(usize),
) -> Result<CachedEmbeddings, VisionError> {
    let need = encoder.crop_side_needed();
    // JPEG frames may be decoded at a reduced size for the area (as live), so embeddings
    // cached from full-size decodes are not reused for an encoder that allows it.
    let crop_id = match (area, need) {
        (Some(a), Some(side)) => format!("{}@decoded-for-{side}", a.identity()),
        (Some(a), None) => a.identity(),
        (None, _) => "whole".to_string(),
    };
    let key = match cache {
        Some(_) => Some(CacheKey::new(
            source.cache_path(),
            topic,
            encoder.identity(),
            &crop_id,
        )?),
        None => None,
    };
    if let (Some(cache), Some(key)) = (cache, &key)
        && let Some(hit) = cache.load(key)
    {
        progress(hit.times.len());
        return Ok(hit);
    }
    let batch = encoder.max_batch().max(1);
    let mut pending: Vec<(Frame, Option<GazingArea>)> = Vec::with_capacity(batch);
    let mut result = CachedEmbeddings {
        times: Vec::new(),
        embeddings: Vec::new(),
    };
    let mut flush = |pending: &mut Vec<(Frame, Option<GazingArea>)>,
                     result: &mut CachedEmbeddings|
     -> Result<(), VisionError> {
        if pending.is_empty() {
            return Ok(());
        }
        let embeddings = embed_decoded(pending, encoder)?;
        result.times.extend(pending.iter().map(|(f, _)| f.time));
        result.embeddings.extend(embeddings);
        pending.clear();
        progress(result.times.len());
        Ok(())
    };
    source.for_each_frame(topic, area, need, &mut |frame, area| {
        pending.push((frame, area));
        if pending.len() >= batch {
            flush(&mut pending, &mut result)?;
        }
        Ok(())
    })?;
    flush(&mut pending, &mut result)?;
    if let (Some(cache), Some(key)) = (cache, &key) {
        cache.store(key, &result)?;
    }
    Ok(result)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::vision::CropKind;
    use crate::vision::bench::synthetic_jpegs;
    use crate::vision::encoder::BuiltinEncoder;
    use crate::vision::frame::decode_for_area;

    /// A probe must be trained on the pixels the live recogniser will see: a JPEG that
    /// the live path decodes at a reduced size for its area is decoded so for training.
    #[test]
    fn timelines_are_embedded_from_the_decode_the_live_path_uses() {
        let dir = tempfile::tempdir().unwrap();
        // More frames than are decoded in one batch, so that batches meet in order.
        let jpegs = synthetic_jpegs(37, 640, 480, 7).unwrap();
        for (i, bytes) in jpegs.iter().enumerate() {
            std::fs::write(dir.path().join(format!("{i}.000.jpg")), bytes).unwrap();
        }
        let area = GazingArea::rect(CropKind::Entire, [0, 0, 640, 480]).unwrap();
        let mut encoder = BuiltinEncoder::new();
        let need = encoder.crop_side_needed();
        let source = Source::Frames {
            dir: dir.path().to_path_buf(),
        };
        let trained =
            embed_source(&source, "", Some(&area), &mut encoder, None, &mut |_| {}).unwrap();
        let times: Vec<f64> = (0..37).map(f64::from).collect();
        assert_eq!(trained.times, times);
        for (bytes, embedded) in jpegs.iter().zip(&trained.embeddings) {
            let live = decode_for_area(bytes, "frame", Some(&area), need).unwrap();
            assert!(
                live.factor > 1,
                "this area is decoded at a reduced size live"
            );
            let expected = encoder.encode(&[live.view().unwrap()]).unwrap();
            assert_eq!(embedded, &expected[0]);
            let full = crate::vision::frame::decode_image(bytes, "frame").unwrap();
            let at_full = encoder.encode(&[area.view(&full).unwrap()]).unwrap();
            assert_ne!(
                embedded, &at_full[0],
                "the full-size decode gives other values"
            );
        }
    }
}
