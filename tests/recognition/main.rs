//! Recognition: the builtin and CLIP encoders, probes, the live recogniser and model fetching.
//! One test binary per area, so that the suite links a few binaries, not one per file.

#[path = "../vision_peers/mod.rs"]
mod vision_peers;

mod vision_clip_ort;
mod vision_clip_preprocess;
mod vision_fetch;
mod vision_live;
mod vision_pipeline;
mod vision_probe_sklearn;
