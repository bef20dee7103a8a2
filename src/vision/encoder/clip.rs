//! The CLIP encoder: a CLIP image tower exported to ONNX, run by ONNX Runtime through
//! `ort` with its shared library loaded at run time. Input and output names and the
//! input size are read from the model; embeddings are L2-normalised as CLIP does before
//! comparing them.

use std::io::{Read, Seek, SeekFrom};
use std::path::{Path, PathBuf};

use ort::session::Session;
use ort::session::builder::GraphOptimizationLevel;
use ort::value::TensorRef;
use sha2::{Digest, Sha256};

use super::preprocess::clip_preprocess_into;
use super::{CropView, Encoder, VisionError};

/// How to run ONNX Runtime.
#[derive(Debug, Clone)]
pub struct ClipOptions {
    /// The ONNX Runtime shared library; `None` means `ORT_DYLIB_PATH`.
    pub library: Option<PathBuf>,
    /// Threads inside one operator (ONNX Runtime's intra-op pool).
    pub intra_threads: usize,
    /// Largest batch passed to one run.
    pub max_batch: usize,
    /// Let idle pool threads spin; faster on an idle machine, wasteful on a shared one.
    pub spinning: bool,
}

impl Default for ClipOptions {
    fn default() -> Self {
        ClipOptions {
            library: None,
            intra_threads: 1,
            max_batch: 8,
            spinning: false,
        }
    }
}

/// The souschef config file: `SOUSCHEF_CONFIG`, else `souschef/config.toml` in the
/// platform's config directory (`~/.config` on Linux).
pub(crate) fn config_file() -> Option<PathBuf> {
    if let Some(p) = std::env::var_os("SOUSCHEF_CONFIG").filter(|p| !p.is_empty()) {
        return Some(PathBuf::from(p));
    }
    dirs::config_dir().map(|d| d.join("souschef").join("config.toml"))
}

/// The library named by `onnxruntime = "PATH"` under `[vision]` in the config file.
pub(crate) fn configured_library() -> Result<Option<PathBuf>, VisionError> {
    let Some(path) = config_file() else {
        return Ok(None);
    };
    let text = match std::fs::read_to_string(&path) {
        Ok(t) => t,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(None),
        Err(e) => return Err(VisionError::io(path, e)),
    };
    let value: toml::Table = toml::from_str(&text).map_err(|e| VisionError::Format {
        path: path.clone(),
        reason: e.to_string(),
    })?;
    match value.get("vision").and_then(|v| v.get("onnxruntime")) {
        None => Ok(None),
        Some(toml::Value::String(s)) => Ok(Some(PathBuf::from(s))),
        Some(_) => Err(VisionError::Format {
            path,
            reason: "[vision] onnxruntime must be a string (the library's path)".into(),
        }),
    }
}

/// Finds ONNX Runtime's shared library: the explicit path, else `ORT_DYLIB_PATH`, else
/// the config file's `[vision] onnxruntime`.
pub(crate) fn runtime_library(explicit: Option<&Path>) -> Result<PathBuf, VisionError> {
    if let Some(p) = explicit {
        return Ok(p.to_path_buf());
    }
    if let Some(p) = std::env::var_os("ORT_DYLIB_PATH").filter(|p| !p.is_empty()) {
        return Ok(PathBuf::from(p));
    }
    match configured_library()? {
        Some(p) => Ok(p),
        None => Err(VisionError::NoRuntimeLibrary {
            min_minor: ort::MINOR_VERSION,
        }),
    }
}

/// The process's ONNX Runtime environment and the library it was loaded from.
static ENVIRONMENT: std::sync::Mutex<Option<(PathBuf, ort::environment::Environment)>> =
    std::sync::Mutex::new(None);

/// Loads ONNX Runtime once per process and returns its environment; the library must
/// exist and be at least the version `ort` was built for. Asking for a different
/// library once one is loaded is an error (a process can hold only one).
fn environment(library: &Path) -> Result<ort::environment::Environment, VisionError> {
    let lib_err = |reason: String| VisionError::RuntimeLibrary {
        path: library.display().to_string(),
        reason,
        min_minor: ort::MINOR_VERSION,
    };
    if !library.is_file() {
        return Err(lib_err("no such file".into()));
    }
    let mut slot = ENVIRONMENT.lock().unwrap_or_else(|p| p.into_inner());
    if let Some((loaded, env)) = slot.as_ref() {
        if loaded == library {
            return Ok(env.clone());
        }
        return Err(lib_err(format!(
            "ONNX Runtime is already loaded from `{}` in this process",
            loaded.display()
        )));
    }
    let builder = ort::init_from(library).map_err(|e| lib_err(e.to_string()))?;
    let env = builder
        .with_name("souschef")
        .build()
        .map_err(|e| VisionError::Runtime(e.to_string()))?;
    *slot = Some((library.to_path_buf(), env.clone()));
    Ok(env)
}

/// A CLIP image tower in ONNX behind the [`Encoder`] trait.
pub struct ClipEncoder {
    session: Session,
    input: String,
    output: String,
    width: u32,
    height: u32,
    dim: usize,
    max_batch: usize,
    identity: String,
    pixels: Vec<f32>,
    /// Time spent in `Session::run` so far.
    model_time: std::time::Duration,
}

fn ort_err(e: impl std::fmt::Display) -> VisionError {
    VisionError::Runtime(e.to_string())
}

/// A short fingerprint of a model file: its size and a hash of its first and last MiB.
fn fingerprint(path: &Path) -> Result<String, VisionError> {
    let mut file = std::fs::File::open(path).map_err(|e| VisionError::io(path, e))?;
    let len = file.metadata().map_err(|e| VisionError::io(path, e))?.len();
    let mut hasher = Sha256::new();
    hasher.update(len.to_le_bytes());
    let mut buf = vec![0u8; 1 << 20];
    let n = file.read(&mut buf).map_err(|e| VisionError::io(path, e))?;
    hasher.update(&buf[..n]);
    if len > (2 << 20) {
        file.seek(SeekFrom::End(-(1 << 20)))
            .map_err(|e| VisionError::io(path, e))?;
        file.read_exact(&mut buf)
            .map_err(|e| VisionError::io(path, e))?;
        hasher.update(&buf);
    }
    Ok(hex::encode(&hasher.finalize()[..6]))
}

impl ClipEncoder {
    /// Opens an ONNX CLIP image tower: one float input `[N, 3, H, W]`, one output
    /// `[N, D]` (the first such output if there are several, preferring `image_embeds`).
    pub fn open(path: &Path, options: &ClipOptions) -> Result<Self, VisionError> {
        let library = runtime_library(options.library.as_deref())?;
        let env = environment(&library)?;
        let model_err = |reason: String| VisionError::Model {
            path: path.to_path_buf(),
            reason,
        };
        let mut builder = Session::builder(&env).map_err(ort_err)?;
        builder = builder
            .with_optimization_level(GraphOptimizationLevel::All)
            .map_err(ort_err)?
            .with_intra_threads(options.intra_threads.max(1))
            .map_err(ort_err)?
            .with_intra_op_spinning(options.spinning)
            .map_err(ort_err)?
            .with_inter_op_spinning(options.spinning)
            .map_err(ort_err)?;
        let session = builder
            .commit_from_file(path)
            .map_err(|e| model_err(e.to_string()))?;

        let [input] = session.inputs() else {
            return Err(model_err(format!(
                "expected one image input, found {}",
                session.inputs().len()
            )));
        };
        let shape: Vec<i64> = input
            .dtype()
            .tensor_shape()
            .map(|s| s.iter().copied().collect())
            .unwrap_or_default();
        if shape.len() != 4 || shape[1] != 3 || shape[2] <= 0 || shape[3] <= 0 {
            return Err(model_err(format!(
                "input `{}` has shape {shape:?}; expected [N, 3, H, W] with fixed H and W",
                input.name()
            )));
        }
        let outputs: Vec<(String, Vec<i64>)> = session
            .outputs()
            .iter()
            .map(|o| {
                let s = o
                    .dtype()
                    .tensor_shape()
                    .map(|s| s.iter().copied().collect())
                    .unwrap_or_default();
                (o.name().to_string(), s)
            })
            .collect();
        let candidates: Vec<&(String, Vec<i64>)> = outputs
            .iter()
            .filter(|(_, s)| s.len() == 2 && s[1] > 0)
            .collect();
        let chosen = candidates
            .iter()
            .find(|(n, _)| n == "image_embeds")
            .or_else(|| candidates.first())
            .ok_or_else(|| {
                model_err(format!(
                    "no output of shape [N, D]; outputs are {:?}",
                    outputs
                ))
            })?;
        let identity = format!(
            "clip:{}:{}",
            path.file_stem()
                .map(|s| s.to_string_lossy().into_owned())
                .unwrap_or_default(),
            fingerprint(path)?
        );
        Ok(ClipEncoder {
            input: input.name().to_string(),
            output: chosen.0.clone(),
            width: shape[3] as u32,
            height: shape[2] as u32,
            dim: chosen.1[1] as usize,
            max_batch: options.max_batch.max(1),
            identity,
            session,
            pixels: Vec::new(),
            model_time: std::time::Duration::ZERO,
        })
    }

    /// The model's input size `(width, height)`.
    pub fn input_size(&self) -> (u32, u32) {
        (self.width, self.height)
    }

    /// The input and output tensor names the model declares.
    pub fn io_names(&self) -> (&str, &str) {
        (&self.input, &self.output)
    }

    /// Runs the model on already preprocessed planar pixels of `n` images.
    pub fn run_preprocessed(
        &mut self,
        pixels: &[f32],
        n: usize,
    ) -> Result<Vec<Vec<f32>>, VisionError> {
        let shape = [n, 3, self.height as usize, self.width as usize];
        let tensor = TensorRef::from_array_view((shape, pixels)).map_err(ort_err)?;
        let started = std::time::Instant::now();
        let outputs = self
            .session
            .run(ort::inputs![self.input.as_str() => tensor])
            .map_err(ort_err)?;
        self.model_time += started.elapsed();
        let value = outputs
            .get(&self.output)
            .ok_or_else(|| VisionError::Runtime(format!("model gave no `{}`", self.output)))?;
        let (out_shape, data) = value.try_extract_tensor::<f32>().map_err(ort_err)?;
        if out_shape.len() != 2 || out_shape[0] as usize != n || out_shape[1] as usize != self.dim {
            return Err(VisionError::Runtime(format!(
                "output `{}` has shape {out_shape:?}, expected [{n}, {}]",
                self.output, self.dim
            )));
        }
        Ok(data
            .chunks_exact(self.dim)
            .map(|row| {
                let norm = row.iter().map(|v| v * v).sum::<f32>().sqrt().max(1e-12);
                row.iter().map(|v| v / norm).collect()
            })
            .collect())
    }

    /// Preprocesses crops into the encoder's reusable input buffer.
    pub fn preprocess(&mut self, crops: &[CropView<'_>]) -> Vec<f32> {
        let per = 3 * (self.width * self.height) as usize;
        let mut pixels = std::mem::take(&mut self.pixels);
        pixels.resize(per * crops.len(), 0.0);
        for (crop, dst) in crops.iter().zip(pixels.chunks_exact_mut(per)) {
            clip_preprocess_into(crop, self.width, self.height, dst);
        }
        pixels
    }
}

impl Encoder for ClipEncoder {
    fn identity(&self) -> &str {
        &self.identity
    }
    fn dim(&self) -> usize {
        self.dim
    }
    fn max_batch(&self) -> usize {
        self.max_batch
    }
    fn model_time(&self) -> Option<std::time::Duration> {
        Some(self.model_time)
    }
    /// The model's input size: the crop's short side is resized to it.
    fn crop_side_needed(&self) -> Option<u32> {
        Some(self.width.min(self.height))
    }
    fn encode(&mut self, crops: &[CropView<'_>]) -> Result<Vec<Vec<f32>>, VisionError> {
        let mut out = Vec::with_capacity(crops.len());
        for chunk in crops.chunks(self.max_batch) {
            let pixels = self.preprocess(chunk);
            let result = self.run_preprocessed(&pixels, chunk.len());
            self.pixels = pixels;
            out.extend(result?);
        }
        Ok(out)
    }
}
