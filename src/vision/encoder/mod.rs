//! Image encoders: turn gazing-area crops into fixed-length embeddings. Every encoder has
//! an identity string that is stored with each probe and cache entry, so embeddings of
//! different encoders are never mixed.

pub mod builtin;
pub mod clip;
pub mod colour_stats;
pub mod preprocess;

use std::path::PathBuf;

use super::{CropView, VisionError};

pub use crate::session::directory::EncoderSpec;
pub use builtin::BuiltinEncoder;
pub use clip::{ClipEncoder, ClipOptions};
pub(crate) use colour_stats::ColourStatsEncoder;

/// An image encoder: crops in, one embedding per crop out.
pub trait Encoder: Send {
    /// A stable string naming the encoder and its model, e.g. `builtin-v1`.
    fn identity(&self) -> &str;
    /// Length of each embedding.
    fn dim(&self) -> usize;
    /// The largest number of crops worth passing to one `encode` call.
    fn max_batch(&self) -> usize;
    /// Embeds each crop; the result has one vector of `dim()` values per crop.
    fn encode(&mut self, crops: &[CropView<'_>]) -> Result<Vec<Vec<f32>>, VisionError>;
    /// The shortest side, in pixels, a crop must keep for this encoder to see all it
    /// uses of it: frames may be decoded at a reduced size as long as the gazing area's
    /// crop keeps it. `None` (the default): always decode at full size.
    fn crop_side_needed(&self) -> Option<u32> {
        None
    }
    /// Total time spent inside the model itself (not preprocessing) since the encoder
    /// was opened, for encoders that run one; `None` for the others.
    fn model_time(&self) -> Option<std::time::Duration> {
        None
    }
}

/// The feature groups of embeddings of the encoder named `identity` (index ranges
/// of its `dim` values) that a probe may read on their own; empty when the encoder
/// declares none (a CLIP embedding is one whole).
pub(crate) fn feature_groups(identity: &str, dim: usize) -> Vec<std::ops::Range<usize>> {
    if identity == BuiltinEncoder::IDENTITY && dim == builtin::BUILTIN_DIM {
        builtin::feature_groups()
    } else {
        Vec::new()
    }
}

impl EncoderSpec {
    /// Opens the encoder. `clip:NAME` that is not a file is looked up among the fetched
    /// models (see [`crate::vision::fetch`]).
    pub fn open(&self, options: &ClipOptions) -> Result<Box<dyn Encoder>, VisionError> {
        match self {
            EncoderSpec::Builtin => Ok(Box::new(BuiltinEncoder::new())),
            EncoderSpec::ColourStats => Ok(Box::new(ColourStatsEncoder)),
            EncoderSpec::Clip(name) => {
                let path = resolve_model(name)?;
                Ok(Box::new(ClipEncoder::open(&path, options)?))
            }
        }
    }
}

/// Resolves `clip:NAME`: an existing file path, or a model registered by `model fetch`.
pub(crate) fn resolve_model(name: &str) -> Result<PathBuf, VisionError> {
    let path = PathBuf::from(name);
    if path.is_file() {
        return Ok(path);
    }
    match super::fetch::registered_model(name)? {
        Some(p) => Ok(p),
        None => Err(VisionError::EncoderSpec {
            spec: format!("clip:{name}"),
            reason:
                "no such ONNX file and no fetched model of that name (see `souschef model fetch`)"
                    .into(),
        }),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn specs_parse_and_print() {
        assert_eq!(
            "builtin".parse::<EncoderSpec>().unwrap(),
            EncoderSpec::Builtin
        );
        let clip: EncoderSpec = "clip:models/vit.onnx".parse().unwrap();
        assert_eq!(clip, EncoderSpec::Clip("models/vit.onnx".into()));
        assert_eq!(clip.to_string(), "clip:models/vit.onnx");
        let stats: EncoderSpec = "colour-stats".parse().unwrap();
        assert_eq!(stats.to_string(), "colour-stats");
        assert!("clip:".parse::<EncoderSpec>().is_err());
        assert!("resnet".parse::<EncoderSpec>().is_err());
    }
}
