//! Pictures in the terminal through ratatui-image. Encoding a picture for a protocol is
//! done once per picture and size and kept, so redraws only copy cells.

use std::collections::HashMap;

use image::imageops::FilterType;
use image::{DynamicImage, RgbImage};
use ratatui::Frame;
use ratatui::layout::{Rect, Size};
use ratatui_image::picker::Picker;
use ratatui_image::protocol::Protocol;
use ratatui_image::{FontSize, Image, Resize};

use crate::app::state::Picture;

/// Scales a picture up or down to the largest size that fits `cells` at `font` pixels per
/// cell, keeping its aspect ratio (the protocol itself only ever shrinks pictures).
fn scale_to_fill(image: DynamicImage, font: FontSize, cells: Size) -> DynamicImage {
    let width = u32::from(cells.width) * u32::from(font.width.max(1));
    let height = u32::from(cells.height) * u32::from(font.height.max(1));
    if width == 0 || height == 0 || image.width() == 0 || image.height() == 0 {
        return image;
    }
    image.resize(width, height, FilterType::Triangle)
}

/// The picker (terminal protocol) and the encoded pictures of the last frames.
pub struct Pictures {
    picker: Picker,
    cache: HashMap<(u64, u16, u16), Protocol>,
}

impl Pictures {
    /// Halfblocks only: works in every terminal and in tests.
    pub(crate) fn halfblocks() -> Self {
        Pictures::with_picker(Picker::halfblocks())
    }

    /// Uses the given picker (e.g. one queried from the terminal at start-up).
    pub(crate) fn with_picker(picker: Picker) -> Self {
        Pictures {
            picker,
            cache: HashMap::new(),
        }
    }

    /// Draws `picture` fitted into `area`; returns false when it could not be encoded.
    pub fn draw(&mut self, frame: &mut Frame, picture: &Picture, area: Rect) -> bool {
        if area.width == 0 || area.height == 0 {
            return true;
        }
        let key = (picture.generation, area.width, area.height);
        if !self.cache.contains_key(&key) {
            let Some(rgb) = RgbImage::from_raw(picture.width, picture.height, picture.rgb.clone())
            else {
                return false;
            };
            let size = Size::new(area.width, area.height);
            let image = scale_to_fill(DynamicImage::ImageRgb8(rgb), self.picker.font_size(), size);
            let Ok(protocol) = self.picker.new_protocol(image, size, Resize::Fit(None)) else {
                return false;
            };
            // Keep only the newest few encodings: pictures change at the camera's rate.
            if self.cache.len() >= 8 {
                self.cache.clear();
            }
            self.cache.insert(key, protocol);
        }
        match self.cache.get(&key) {
            Some(protocol) => {
                frame.render_widget(Image::new(protocol), area);
                true
            }
            None => false,
        }
    }
}
