//! Gazing areas: the part of a camera frame that shows one vessel, either its contents
//! only (`content`) or the whole vessel (`entire`), as a rectangle in image pixels with
//! an optional polygon mask. A crop is a borrowed view, never a copy of the pixels.

use std::fmt;
use std::str::FromStr;

use image::RgbImage;
use serde::{Deserialize, Serialize};

use super::VisionError;
use crate::session::directory::ViewConfig;

/// Which part of the vessel a gazing area covers.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum CropKind {
    /// The food only (the paper found this works better).
    Content,
    /// The whole vessel, rim included.
    Entire,
}

impl CropKind {
    /// The name used in files and on the command line.
    pub fn as_str(self) -> &'static str {
        match self {
            CropKind::Content => "content",
            CropKind::Entire => "entire",
        }
    }
}

impl fmt::Display for CropKind {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.as_str())
    }
}

impl FromStr for CropKind {
    type Err = VisionError;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        match s {
            "content" => Ok(CropKind::Content),
            "entire" => Ok(CropKind::Entire),
            other => Err(VisionError::Gaze {
                area: other.to_string(),
                reason: "crop kind must be `content` or `entire`".into(),
            }),
        }
    }
}

/// A gazing area in image coordinates: `rect` is `[x0, y0, x1, y1]` with x1 and y1
/// exclusive; `mask`, when given, is a polygon (image coordinates) outside of which
/// pixels are ignored.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct GazingArea {
    /// Whether this area is the contents or the entire vessel.
    pub kind: CropKind,
    /// `[x0, y0, x1, y1]` in pixels, end exclusive.
    pub rect: [u32; 4],
    /// Optional polygon vertices `[x, y]` in image pixels.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub mask: Option<Vec<[f32; 2]>>,
}

impl GazingArea {
    /// The gazing area a session's view gives for a crop kind, if it gives one.
    pub(crate) fn of_view(view: &ViewConfig, kind: CropKind) -> Option<Self> {
        let region = match kind {
            CropKind::Content => view.content.as_ref(),
            CropKind::Entire => view.entire.as_ref(),
        }?;
        Some(GazingArea {
            kind,
            rect: region.rect,
            mask: region.mask.clone(),
        })
    }

    /// A rectangle without mask.
    pub fn rect(kind: CropKind, rect: [u32; 4]) -> Result<Self, VisionError> {
        let area = GazingArea {
            kind,
            rect,
            mask: None,
        };
        area.validate()?;
        Ok(area)
    }

    /// Parses `X0,Y0,X1,Y1` (pixels) as given to `--gaze`.
    pub fn parse_rect(kind: CropKind, text: &str) -> Result<Self, VisionError> {
        let nums: Result<Vec<u32>, _> = text.split(',').map(|p| p.trim().parse::<u32>()).collect();
        match nums {
            Ok(v) if v.len() == 4 => Self::rect(kind, [v[0], v[1], v[2], v[3]]),
            _ => Err(VisionError::Gaze {
                area: text.to_string(),
                reason: "expected X0,Y0,X1,Y1 in whole pixels".into(),
            }),
        }
    }

    /// Checks that the rectangle is not empty and the mask has at least three vertices.
    pub fn validate(&self) -> Result<(), VisionError> {
        let [x0, y0, x1, y1] = self.rect;
        if x1 <= x0 || y1 <= y0 {
            return Err(self.error("the rectangle is empty (need x0 < x1 and y0 < y1)"));
        }
        if let Some(mask) = &self.mask
            && mask.len() < 3
        {
            return Err(self.error("a polygon mask needs at least three vertices"));
        }
        Ok(())
    }

    fn error(&self, reason: &str) -> VisionError {
        VisionError::Gaze {
            area: self.to_string(),
            reason: reason.to_string(),
        }
    }

    /// A stable string naming this crop, used in cache keys and probe files.
    pub fn identity(&self) -> String {
        let [x0, y0, x1, y1] = self.rect;
        let mut id = format!("{}:{x0},{y0},{x1},{y1}", self.kind);
        if let Some(mask) = &self.mask {
            id.push_str(":mask");
            for [x, y] in mask {
                id.push_str(&format!(";{x},{y}"));
            }
        }
        id
    }

    /// This area in a picture `factor` times smaller each way (`width x height`): the
    /// rectangle rounded outwards to whole pixels of the smaller picture and clipped to
    /// it, the mask's vertices scaled.
    pub fn scaled(&self, factor: u32, width: u32, height: u32) -> GazingArea {
        let f = factor.max(1);
        let [x0, y0, x1, y1] = self.rect;
        let (x1, y1) = (x1.div_ceil(f).min(width), y1.div_ceil(f).min(height));
        GazingArea {
            kind: self.kind,
            rect: [x0 / f, y0 / f, x1, y1],
            mask: self.mask.as_ref().map(|m| {
                m.iter()
                    .map(|[x, y]| [x / f as f32, y / f as f32])
                    .collect()
            }),
        }
    }

    /// Borrows the part of `image` inside this area, clipped to the image; an area that
    /// lies wholly outside the image is an error.
    pub fn view<'a>(&'a self, image: &'a RgbImage) -> Result<CropView<'a>, VisionError> {
        let [x0, y0, x1, y1] = self.rect;
        let (w, h) = image.dimensions();
        let (cx1, cy1) = (x1.min(w), y1.min(h));
        if x0 >= cx1 || y0 >= cy1 {
            return Err(VisionError::Gaze {
                area: self.to_string(),
                reason: format!("lies outside the {w}x{h} frame"),
            });
        }
        Ok(CropView {
            image,
            x0,
            y0,
            width: cx1 - x0,
            height: cy1 - y0,
            mask: self.mask.as_deref(),
        })
    }
}

impl fmt::Display for GazingArea {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let [x0, y0, x1, y1] = self.rect;
        write!(f, "{} {x0},{y0},{x1},{y1}", self.kind)?;
        if self.mask.is_some() {
            f.write_str(" (masked)")?;
        }
        Ok(())
    }
}

/// A borrowed rectangular window of a frame, with an optional polygon mask.
#[derive(Debug, Clone, Copy)]
pub struct CropView<'a> {
    image: &'a RgbImage,
    x0: u32,
    y0: u32,
    width: u32,
    height: u32,
    mask: Option<&'a [[f32; 2]]>,
}

impl<'a> CropView<'a> {
    /// The whole image, unmasked.
    pub fn whole(image: &'a RgbImage) -> Self {
        CropView {
            image,
            x0: 0,
            y0: 0,
            width: image.width(),
            height: image.height(),
            mask: None,
        }
    }

    /// Width of the window in pixels.
    pub fn width(&self) -> u32 {
        self.width
    }

    /// Height of the window in pixels.
    pub fn height(&self) -> u32 {
        self.height
    }

    /// The whole frame the window lies in.
    pub fn frame(&self) -> &'a RgbImage {
        self.image
    }

    /// Whether a polygon mask applies.
    pub(crate) fn is_masked(&self) -> bool {
        self.mask.is_some()
    }

    /// One row of the window as packed RGB bytes (`3 * width` long).
    pub fn row(&self, y: u32) -> &'a [u8] {
        let stride = self.image.width() as usize * 3;
        let start = (self.y0 + y) as usize * stride + self.x0 as usize * 3;
        &self.image.as_raw()[start..start + self.width as usize * 3]
    }

    /// The pixel at window coordinates `(x, y)`.
    pub(crate) fn pixel(&self, x: u32, y: u32) -> [u8; 3] {
        let row = self.row(y);
        let i = x as usize * 3;
        [row[i], row[i + 1], row[i + 2]]
    }

    /// Whether the window pixel `(x, y)` lies inside the mask (always true without one).
    /// The pixel's centre is tested with the even-odd rule.
    pub fn inside(&self, x: u32, y: u32) -> bool {
        let Some(poly) = self.mask else {
            return true;
        };
        let px = (self.x0 + x) as f32 + 0.5;
        let py = (self.y0 + y) as f32 + 0.5;
        let mut inside = false;
        let mut j = poly.len() - 1;
        for i in 0..poly.len() {
            let [xi, yi] = poly[i];
            let [xj, yj] = poly[j];
            if (yi > py) != (yj > py) && px < (xj - xi) * (py - yi) / (yj - yi) + xi {
                inside = !inside;
            }
            j = i;
        }
        inside
    }

    /// Copies the window into an owned image, masked-out pixels set to black.
    pub fn to_image(&self) -> RgbImage {
        if self.mask.is_none() {
            let mut bytes = Vec::with_capacity(self.width as usize * self.height as usize * 3);
            for y in 0..self.height {
                bytes.extend_from_slice(self.row(y));
            }
            if let Some(image) = RgbImage::from_raw(self.width, self.height, bytes) {
                return image;
            }
        }
        let mut out = RgbImage::new(self.width, self.height);
        for y in 0..self.height {
            for x in 0..self.width {
                if self.inside(x, y) {
                    out.put_pixel(x, y, image::Rgb(self.pixel(x, y)));
                }
            }
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_views_regions_become_its_gazing_areas() {
        use crate::session::directory::GazeRegion;
        let view = ViewConfig {
            name: "pan".into(),
            vessel: "frying-pan".into(),
            topic: "/kitchen/pan/image/compressed".into(),
            width: 320,
            height: 240,
            content: Some(GazeRegion {
                rect: [98, 58, 222, 182],
                mask: None,
            }),
            entire: Some(GazeRegion {
                rect: [60, 20, 260, 220],
                mask: Some(vec![
                    [60.0, 120.0],
                    [160.0, 20.0],
                    [260.0, 120.0],
                    [160.0, 220.0],
                ]),
            }),
        };
        let content = GazingArea::of_view(&view, CropKind::Content).unwrap();
        assert_eq!(
            (content.kind, content.rect),
            (CropKind::Content, [98, 58, 222, 182])
        );
        content.validate().unwrap();
        let entire = GazingArea::of_view(&view, CropKind::Entire).unwrap();
        assert_eq!(entire.mask.map(|m| m.len()), Some(4));
        let bare = ViewConfig {
            entire: None,
            ..view
        };
        assert!(GazingArea::of_view(&bare, CropKind::Entire).is_none());
    }

    #[test]
    fn view_borrows_the_right_pixels_and_clips() {
        let img = RgbImage::from_fn(10, 8, |x, y| image::Rgb([x as u8, y as u8, 0]));
        let area = GazingArea::parse_rect(CropKind::Content, "2,3,6,20").unwrap();
        let view = area.view(&img).unwrap();
        assert_eq!((view.width(), view.height()), (4, 5));
        assert_eq!(view.pixel(0, 0), [2, 3, 0]);
        assert_eq!(view.pixel(3, 4), [5, 7, 0]);
        let outside = GazingArea::rect(CropKind::Entire, [20, 0, 30, 5]).unwrap();
        assert!(outside.view(&img).is_err());
        assert!(GazingArea::parse_rect(CropKind::Content, "5,5,5,9").is_err());
        assert!(GazingArea::parse_rect(CropKind::Content, "1,2,3").is_err());
    }

    #[test]
    fn a_scaled_area_rounds_outwards_and_scales_its_mask() {
        let area = GazingArea {
            kind: CropKind::Entire,
            rect: [185, 150, 455, 330],
            mask: Some(vec![[200.0, 160.0], [440.0, 160.0], [320.0, 320.0]]),
        };
        let half = area.scaled(2, 320, 240);
        assert_eq!(half.rect, [92, 75, 228, 165]);
        assert_eq!(
            half.mask.as_deref(),
            Some(&[[100.0, 80.0], [220.0, 80.0], [160.0, 160.0]][..])
        );
        let eighth = area.scaled(8, 80, 60);
        assert_eq!(eighth.rect, [23, 18, 57, 42]);
        // Clipped to the smaller picture.
        let edge = GazingArea::rect(CropKind::Content, [600, 400, 650, 500]).unwrap();
        assert_eq!(edge.scaled(8, 80, 60).rect, [75, 50, 80, 60]);
        assert_eq!(area.scaled(1, 640, 480), area);
    }

    #[test]
    fn polygon_mask_selects_pixel_centres() {
        let img = RgbImage::new(10, 10);
        let area = GazingArea {
            kind: CropKind::Content,
            rect: [0, 0, 10, 10],
            mask: Some(vec![[0.0, 0.0], [10.0, 0.0], [0.0, 10.0]]),
        };
        let view = area.view(&img).unwrap();
        assert!(view.inside(0, 0));
        assert!(view.inside(3, 5));
        assert!(!view.inside(9, 9));
        assert!(!view.inside(5, 5));
        assert_ne!(
            area.identity(),
            GazingArea::rect(CropKind::Content, [0, 0, 10, 10])
                .unwrap()
                .identity()
        );
    }
}
