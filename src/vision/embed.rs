//! Embedding a whole timeline: decode each frame, take its gazing area, encode in
//! batches of the encoder's size, and keep the result in the embedding cache.

use super::cache::{CacheKey, CachedEmbeddings, EmbeddingCache};
use super::source::Source;
use super::{CropView, Encoder, Frame, GazingArea, VisionError};

/// Embeds in-memory frames (times in seconds) with an optional gazing area.
pub(crate) fn embed_frames(
    frames: &[Frame],
    area: Option<&GazingArea>,
    encoder: &mut dyn Encoder,
) -> Result<Vec<Vec<f32>>, VisionError> {
    let mut out = Vec::with_capacity(frames.len());
    for chunk in frames.chunks(encoder.max_batch().max(1)) {
        let views = chunk
            .iter()
            .map(|f| match area {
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
    let crop_id = area.map_or_else(|| "whole".to_string(), GazingArea::identity);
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
    let mut pending: Vec<Frame> = Vec::with_capacity(batch);
    let mut result = CachedEmbeddings {
        times: Vec::new(),
        embeddings: Vec::new(),
    };
    let mut flush =
        |pending: &mut Vec<Frame>, result: &mut CachedEmbeddings| -> Result<(), VisionError> {
            if pending.is_empty() {
                return Ok(());
            }
            let embeddings = embed_frames(pending, area, encoder)?;
            result.times.extend(pending.iter().map(|f| f.time));
            result.embeddings.extend(embeddings);
            pending.clear();
            progress(result.times.len());
            Ok(())
        };
    source.for_each_frame(topic, &mut |frame| {
        pending.push(frame);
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
