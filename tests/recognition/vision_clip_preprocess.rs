//! CLIP preprocessing matches an independent reference: the Python imaging library's
//! bicubic resize, torchvision's centre crop and CLIP's normalisation, computed in
//! Python with numpy. Hand-computed cases live next to the code.

use crate::vision_peers;

use image::RgbImage;
use rand::{Rng, SeedableRng};
use souschef::vision::encoder::preprocess::{clip_preprocess_into, resize_and_crop};
use souschef::vision::{CropKind, CropView, GazingArea};

const SCRIPT: &str = r#"
import sys, numpy as np
from PIL import Image
MEAN = np.array([0.48145466, 0.4578275, 0.40821073], np.float32)
STD = np.array([0.26862954, 0.26130258, 0.27577711], np.float32)
path, x0, y0, x1, y1, size, out_bytes, out_float = sys.argv[1:9]
img = Image.open(path).convert("RGB").crop((int(x0), int(y0), int(x1), int(y1)))
size = int(size)
w, h = img.size
if w <= h:
    nw, nh = size, int(size * h / w)
else:
    nw, nh = int(size * w / h), size
img = img.resize((nw, nh), Image.BICUBIC)
top, left = int(round((nh - size) / 2.0)), int(round((nw - size) / 2.0))
img = img.crop((left, top, left + size, top + size))
arr = np.asarray(img, dtype=np.uint8)
arr.tofile(out_bytes)
x = (arr.astype(np.float32) / 255.0 - MEAN) / STD
np.ascontiguousarray(x.transpose(2, 0, 1)).astype(np.float32).tofile(out_float)
"#;

fn test_image(w: u32, h: u32, seed: u64) -> RgbImage {
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
    RgbImage::from_fn(w, h, |x, y| {
        let n: u8 = rng.random();
        // Smooth ramps, hard edges and noise exercise overshoot and clamping.
        let r = ((x * 255) / w.max(1)) as u8;
        let g = if (x / 7 + y / 5) % 2 == 0 { 250 } else { 5 };
        image::Rgb([r, g, n])
    })
}

#[test]
fn matches_the_python_imaging_reference() {
    if !vision_peers::python_has(&["numpy", "PIL"], "Pillow and numpy") {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let script = dir.path().join("ref.py");
    std::fs::write(&script, SCRIPT).unwrap();
    // (image size, gazing rectangle, output size)
    let cases: [((u32, u32), [u32; 4], u32); 7] = [
        ((640, 480), [0, 0, 640, 480], 224),
        ((640, 480), [200, 150, 470, 330], 224),
        ((300, 100), [0, 0, 300, 100], 224),
        ((100, 300), [0, 0, 100, 300], 224),
        ((224, 224), [0, 0, 224, 224], 224),
        ((61, 47), [0, 0, 61, 47], 224),
        ((233, 251), [3, 4, 232, 249], 224),
    ];
    for (i, ((w, h), rect, size)) in cases.iter().enumerate() {
        let img = test_image(*w, *h, i as u64);
        let png = dir.path().join(format!("{i}.png"));
        img.save(&png).unwrap();
        let (rb, rf) = (
            dir.path().join(format!("{i}.u8")),
            dir.path().join(format!("{i}.f32")),
        );
        let status = std::process::Command::new("python3")
            .arg(&script)
            .arg(&png)
            .args(rect.iter().map(|v| v.to_string()))
            .arg(size.to_string())
            .arg(&rb)
            .arg(&rf)
            .status()
            .unwrap();
        assert!(status.success());
        let area = GazingArea::rect(CropKind::Content, *rect).unwrap();
        let view: CropView<'_> = area.view(&img).unwrap();
        let ours = resize_and_crop(&view, *size, *size);
        let theirs = std::fs::read(&rb).unwrap();
        assert_eq!(ours.len(), theirs.len());
        let differing = ours.iter().zip(&theirs).filter(|(a, b)| a != b).count();
        assert_eq!(
            differing, 0,
            "case {i}: {differing} resized bytes differ from the reference"
        );
        let mut planar = vec![0f32; (3 * size * size) as usize];
        clip_preprocess_into(&view, *size, *size, &mut planar);
        let reference: Vec<f32> = std::fs::read(&rf)
            .unwrap()
            .chunks_exact(4)
            .map(|b| f32::from_le_bytes([b[0], b[1], b[2], b[3]]))
            .collect();
        let worst = planar
            .iter()
            .zip(&reference)
            .map(|(a, b)| (a - b).abs())
            .fold(0f32, f32::max);
        assert!(
            worst < 1e-5,
            "case {i}: normalised values differ by {worst}"
        );
    }
}
