//! Food state recognition: frames and gazing-area crops, image encoders (CLIP through
//! ONNX Runtime, and a built-in feature extractor), the embedding cache, the
//! logistic-regression probe, the streaming change detector and its evaluation.
