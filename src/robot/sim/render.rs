//! The top-down camera of the frying pan and of the pot.
//!
//! A frame is drawn in layers over a background computed once per view (cooktop glass,
//! vessel, vignetting): the burner's glow, the contents in their physical state (a
//! butter block shrinking into a glossy pool, egg white turning from clear to opaque
//! around the yolk, water with bubbles growing in number and size and steam over it,
//! broccoli's colour), then a tool or arm that sometimes crosses the view, and last the
//! camera itself: slight shake, slow lighting drift and per-pixel sensor noise. Every
//! random choice comes from the run's seed and the frame time, so a run renders the
//! same frames each time. Only bounding boxes of shapes are visited, which keeps a
//! 320x240 frame well under a millisecond or two on one core.

use image::RgbImage;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use super::physics::{Food, Level, Portion, VesselKind, VesselState};
use crate::robot::PixelRect;

/// Default frame width.
pub const WIDTH: u32 = 320;
/// Default frame height.
pub const HEIGHT: u32 = 240;

type Rgb = [f32; 3];

/// Where each piece of food sits and how the camera misbehaves in one run.
#[derive(Debug, Clone)]
struct Layout {
    butter: (f32, f32, f32),
    egg: (f32, f32),
    egg_phase: (f32, f32),
    broccoli: Vec<(f32, f32, f32)>,
    nucleation: Vec<(f32, f32)>,
    occlusions: Vec<Occlusion>,
    drift_phase: (f32, f32),
    seed: u64,
}

/// A tool or arm crossing the view during `[start, end)` seconds.
#[derive(Debug, Clone, Copy)]
struct Occlusion {
    start: f32,
    end: f32,
    angle: f32,
    reach: f32,
    arm: bool,
}

/// Renders one vessel view.
pub struct Renderer {
    kind: VesselKind,
    width: usize,
    height: usize,
    centre: (f32, f32),
    radius: f32,
    background: Vec<Rgb>,
    glow: Vec<f32>,
    steam_weight: Vec<f32>,
    steam_noise: Vec<f32>,
    buffer: Vec<Rgb>,
    layout: Layout,
    surfaces: Surfaces,
}

/// Colours of the worktop and the vessel relative to the default black glass and
/// dark pan or steel pot: the worktop's colour times `worktop_tint` plus
/// `worktop_lift`, the vessel's times `vessel_tint`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Surfaces {
    pub worktop_tint: Rgb,
    pub worktop_lift: Rgb,
    pub vessel_tint: Rgb,
}

impl Default for Surfaces {
    fn default() -> Self {
        Surfaces {
            worktop_tint: [1.0; 3],
            worktop_lift: [0.0; 3],
            vessel_tint: [1.0; 3],
        }
    }
}

/// Longest run for which occlusions are scheduled (s); later frames have none.
const OCCLUSION_HORIZON_S: f32 = 3600.0;
/// Mean radius of the egg white and radius of the yolk at 320x240 (pixels).
const EGG_RADIUS: f32 = 46.0;
const YOLK_RADIUS: f32 = 16.0;
const NOISE_W: usize = 34;
const NOISE_H: usize = 26;

impl Renderer {
    /// A renderer of the given vessel's view at `width` x `height`, seeded per run.
    pub fn new(kind: VesselKind, width: u32, height: u32, seed: u64) -> Self {
        let width = width.max(16) as usize;
        let height = height.max(16) as usize;
        let salt = match kind {
            VesselKind::FryingPan => 0x9a11,
            VesselKind::Pot => 0x9077,
        };
        let mut rng = ChaCha8Rng::seed_from_u64(seed ^ salt);
        let scale = width.min(height * 4 / 3) as f32 / WIDTH as f32;
        let centre = (width as f32 / 2.0, height as f32 / 2.0);
        let radius = 100.0 * scale;
        let layout = Layout::random(&mut rng, centre, radius, seed);
        let steam_noise = (0..NOISE_W * NOISE_H)
            .map(|_| rng.random::<f32>())
            .collect();
        let mut renderer = Renderer {
            kind,
            width,
            height,
            centre,
            radius,
            background: vec![[0.0; 3]; width * height],
            glow: vec![0.0; width * height],
            steam_weight: vec![0.0; width * height],
            steam_noise,
            buffer: vec![[0.0; 3]; width * height],
            layout,
            surfaces: Surfaces::default(),
        };
        renderer.paint_background();
        renderer
    }

    /// Repaints the worktop and the vessel in other colours.
    pub(crate) fn set_surfaces(&mut self, surfaces: Surfaces) {
        self.surfaces = surfaces;
        self.paint_background();
    }

    /// The food-only gazing area (the paper's better crop).
    pub fn content_rect(&self) -> PixelRect {
        self.rect(0.62)
    }

    /// The whole-vessel gazing area.
    pub fn entire_rect(&self) -> PixelRect {
        self.rect(1.0)
    }

    fn rect(&self, fraction: f32) -> PixelRect {
        let r = self.radius * fraction;
        let clampx = |v: f32| v.clamp(0.0, self.width as f32) as u32;
        let clampy = |v: f32| v.clamp(0.0, self.height as f32) as u32;
        PixelRect {
            x0: clampx(self.centre.0 - r),
            y0: clampy(self.centre.1 - r),
            x1: clampx(self.centre.0 + r),
            y1: clampy(self.centre.1 + r),
        }
    }

    /// True when a tool or arm is in the view at time `t` (s).
    pub fn occluded_at(&self, t: f64) -> bool {
        self.layout.occlusion_at(t as f32).is_some()
    }

    /// Draws the vessel at simulation time `t` (s) into `out` (resized if needed).
    pub fn render(&mut self, vessel: &VesselState, t: f64, out: &mut RgbImage) {
        let t = t as f32;
        let (dx, dy) = self.layout.shake(t);
        self.copy_background(dx, dy);
        let centre = (self.centre.0 + dx as f32, self.centre.1 + dy as f32);
        if let Some(level) = vessel.burner {
            self.add_glow(level, dx, dy);
        }
        let frame_seed =
            self.layout.seed ^ ((t * 1000.0) as u64).wrapping_mul(0x9e37_79b9_7f4a_7c15);
        match self.kind {
            VesselKind::FryingPan => self.draw_pan_contents(vessel, centre, t),
            VesselKind::Pot => self.draw_pot_contents(vessel, centre, t, frame_seed),
        }
        if let Some(occlusion) = self.layout.occlusion_at(t) {
            self.draw_occluder(occlusion, centre, t);
        }
        self.finish(out, t, frame_seed);
    }

    fn paint_background(&mut self) {
        let (cx, cy) = self.centre;
        let r = self.radius;
        let (w, h) = (self.width, self.height);
        for y in 0..h {
            for x in 0..w {
                let fx = x as f32 + 0.5;
                let fy = y as f32 + 0.5;
                let d = ((fx - cx).powi(2) + (fy - cy).powi(2)).sqrt();
                // Black ceramic glass with a faint reflection band.
                let band = 0.03 * (-(((fx + fy * 0.6) / w as f32 - 0.7) * 6.0).powi(2)).exp();
                let mut c = [0.075 + band, 0.075 + band, 0.085 + band];
                // Burner ring printed on the glass.
                let ring = (d - r * 1.13).abs();
                if ring < 1.5 {
                    c = mix(c, [0.35, 0.35, 0.37], 0.6 * (1.0 - ring / 1.5));
                }
                match self.kind {
                    VesselKind::FryingPan => {
                        // Handle towards the right.
                        if fx > cx + r * 0.9 && (fy - cy).abs() < r * 0.11 {
                            c = [0.1, 0.09, 0.08];
                        }
                        if d < r {
                            let base = 0.16 + 0.05 * (d / r);
                            c = [base, base, base * 1.05];
                        }
                        if d < r && d > r * 0.9 {
                            let rim = 1.0 - ((d - r * 0.95) / (r * 0.05)).abs();
                            c = mix(c, [0.42, 0.42, 0.44], rim.max(0.0) * 0.7);
                        }
                    }
                    VesselKind::Pot => {
                        if (fx - cx).abs() > r * 0.9
                            && (fx - cx).abs() < r * 1.22
                            && (fy - cy).abs() < r * 0.09
                        {
                            c = [0.55, 0.55, 0.57];
                        }
                        if d < r {
                            // Brushed steel bottom with concentric marks.
                            let marks = 0.025 * (d * 0.9).sin();
                            let base = 0.5 + 0.08 * (1.0 - d / r) + marks;
                            c = [base, base * 1.01, base * 1.04];
                        }
                        if d < r && d > r * 0.9 {
                            let rim = 1.0 - ((d - r * 0.95) / (r * 0.05)).abs();
                            c = mix(c, [0.82, 0.83, 0.85], rim.max(0.0) * 0.85);
                        }
                    }
                }
                let s = &self.surfaces;
                if d < r {
                    c = [0, 1, 2].map(|k| c[k] * s.vessel_tint[k]);
                } else {
                    c = [0, 1, 2].map(|k| c[k] * s.worktop_tint[k] + s.worktop_lift[k]);
                }
                let vignette = 1.0
                    - 0.25
                        * (((fx - w as f32 / 2.0) / w as f32).powi(2)
                            + ((fy - h as f32 / 2.0) / h as f32).powi(2))
                        * 2.0;
                self.background[y * w + x] = scale(c, vignette);
                self.steam_weight[y * w + x] = (-(d / (r * 1.25)).powi(2)).exp();
                let glow_d = d - r;
                self.glow[y * w + x] = if glow_d > 0.0 && glow_d < r * 0.16 {
                    (1.0 - glow_d / (r * 0.16)).powi(2)
                } else {
                    0.0
                };
            }
        }
    }

    fn copy_background(&mut self, dx: i32, dy: i32) {
        let (w, h) = (self.width as i32, self.height as i32);
        for y in 0..h {
            let sy = (y - dy).clamp(0, h - 1) as usize;
            let row = &self.background[sy * w as usize..(sy + 1) * w as usize];
            let out = &mut self.buffer[y as usize * w as usize..(y as usize + 1) * w as usize];
            if dx >= 0 {
                let d = dx as usize;
                out[d..].copy_from_slice(&row[..w as usize - d]);
                let first = row[0];
                out[..d].fill(first);
            } else {
                let d = (-dx) as usize;
                out[..w as usize - d].copy_from_slice(&row[d..]);
                let last = row[w as usize - 1];
                out[w as usize - d..].fill(last);
            }
        }
    }

    fn add_glow(&mut self, level: Level, dx: i32, dy: i32) {
        let strength = match level {
            Level::Low => 0.25,
            Level::Middle => 0.45,
            Level::High => 0.7,
        };
        let (w, h) = (self.width as i32, self.height as i32);
        for y in 0..h {
            let sy = (y - dy).clamp(0, h - 1);
            for x in 0..w {
                let sx = (x - dx).clamp(0, w - 1);
                let g = self.glow[(sy * w + sx) as usize];
                if g > 0.0 {
                    let px = &mut self.buffer[(y * w + x) as usize];
                    px[0] += 0.6 * g * strength;
                    px[1] += 0.08 * g * strength;
                }
            }
        }
    }

    fn draw_pan_contents(&mut self, vessel: &VesselState, centre: (f32, f32), t: f32) {
        let (ox, oy) = (centre.0 - self.centre.0, centre.1 - self.centre.1);
        let s = self.radius / 100.0;
        for portion in &vessel.contents {
            match portion.food {
                Food::Oil => {
                    let c = (centre.0, centre.1);
                    self.disc(c, 72.0 * s, |px, d, r| {
                        let edge = ((r - d) / 2.0).clamp(0.0, 1.0);
                        *px = mix(*px, [0.75, 0.62, 0.2], 0.18 * edge);
                    });
                    self.highlight((c.0 - 25.0 * s, c.1 - 25.0 * s), 18.0 * s, 0.25);
                }
                Food::Butter => {
                    let (bx, by, angle) = self.layout.butter;
                    let c = (bx + ox, by + oy);
                    self.draw_butter(c, angle, portion, s);
                }
                Food::Egg => {
                    let c = (self.layout.egg.0 + ox, self.layout.egg.1 + oy);
                    self.draw_egg(c, portion, s, false);
                }
                Food::Broccoli => self.draw_broccoli(portion, (ox, oy), s, false),
                Food::Water => {
                    self.disc(centre, 88.0 * s, |px, _, _| {
                        *px = mix(*px, [0.4, 0.45, 0.5], 0.3)
                    });
                }
                Food::Other => self.draw_other(portion, centre, s),
            }
        }
        let _ = t;
    }

    fn draw_pot_contents(
        &mut self,
        vessel: &VesselState,
        centre: (f32, f32),
        t: f32,
        frame_seed: u64,
    ) {
        let (ox, oy) = (centre.0 - self.centre.0, centre.1 - self.centre.1);
        let s = self.radius / 100.0;
        let water = vessel.portion(Food::Water).is_some();
        if water {
            let heat = ((vessel.temp_c - 20.0) / 80.0).clamp(0.0, 1.0) as f32;
            self.disc(centre, 89.0 * s, |px, d, r| {
                let edge = ((r - d) / 3.0).clamp(0.0, 1.0);
                *px = mix(*px, [0.36, 0.43, 0.5], 0.45 * edge);
                // The surface trembles more as the water heats.
                let ripple = (d * 0.35 - t * 6.0).sin() * 0.03 * heat * heat;
                px[0] += ripple;
                px[1] += ripple;
                px[2] += ripple;
            });
        }
        for portion in &vessel.contents {
            match portion.food {
                Food::Egg => {
                    let c = (self.layout.egg.0 + ox, self.layout.egg.1 + oy);
                    self.draw_egg(c, portion, s, water);
                }
                Food::Broccoli => self.draw_broccoli(portion, (ox, oy), s, water),
                Food::Butter => {
                    let (bx, by, angle) = self.layout.butter;
                    self.draw_butter((bx + ox, by + oy), angle, portion, s);
                }
                Food::Other => self.draw_other(portion, centre, s),
                Food::Water | Food::Oil => {}
            }
        }
        if water {
            self.draw_bubbles(vessel.temp_c as f32, (ox, oy), s, frame_seed);
            self.draw_steam(vessel.temp_c as f32, t);
        }
    }

    fn draw_butter(&mut self, c: (f32, f32), angle: f32, portion: &Portion, s: f32) {
        let m = portion.progress as f32;
        // The pool grows as the block shrinks; it is glossy and golden.
        let pool = (14.0 + 46.0 * m.sqrt()) * s;
        if m > 0.01 {
            self.disc(c, pool, |px, d, r| {
                let edge = ((r - d) / 2.5).clamp(0.0, 1.0);
                *px = mix(*px, [0.86, 0.68, 0.24], (0.35 + 0.3 * m) * edge);
            });
            self.highlight(
                (c.0 - pool * 0.35, c.1 - pool * 0.35),
                pool * 0.35,
                0.35 + 0.25 * m,
            );
        }
        let half = 22.0 * s * (1.0 - m).max(0.0).powf(0.6);
        if half < 0.6 {
            return;
        }
        let corner = half * (0.15 + 0.85 * m).min(1.0);
        let (sin, cos) = angle.sin_cos();
        let reach = half * 1.5 + 2.0;
        self.visit(c, reach, |px, x, y| {
            let rx = (x - c.0) * cos + (y - c.1) * sin;
            let ry = -(x - c.0) * sin + (y - c.1) * cos;
            let qx = rx.abs() - (half - corner);
            let qy = ry.abs() - (half - corner);
            let outside =
                (qx.max(0.0).powi(2) + qy.max(0.0).powi(2)).sqrt() + qx.max(qy).min(0.0) - corner;
            if outside < 1.0 {
                let a = (1.0 - outside).clamp(0.0, 1.0);
                // The top face is lit, the edges darker.
                let shade = 1.0 - 0.25 * ((rx.abs().max(ry.abs())) / half).powi(4);
                *px = mix(*px, scale([0.98, 0.9, 0.58], shade), a);
            }
        });
    }

    fn draw_egg(&mut self, c: (f32, f32), portion: &Portion, s: f32, in_water: bool) {
        let set = portion.progress as f32;
        let base = EGG_RADIUS * s;
        let (p1, p2) = self.layout.egg_phase;
        let clear = if in_water {
            [0.7, 0.75, 0.78]
        } else {
            [0.82, 0.82, 0.78]
        };
        // The white sets from its edge inwards, and the opaque share of its area equals
        // the set fraction: the set part is the band outside the normalised radius
        // `front`, whose share of the white (the area outside the yolk) is `set`. So the
        // picture follows the very quantity whose threshold crossing is the label.
        let inner = YOLK_RADIUS / EGG_RADIUS;
        let front = (1.0 - set.clamp(0.0, 1.0) * (1.0 - inner * inner)).sqrt();
        // A soft front a couple of pixels wide, absent before any of the white has set.
        let soft = 2.0 / base;
        let started = (set / 0.02).clamp(0.0, 1.0);
        self.visit(c, base * 1.25, |px, x, y| {
            let (vx, vy) = (x - c.0, y - c.1);
            let d = (vx * vx + vy * vy).sqrt();
            let theta = vy.atan2(vx);
            let r =
                base * (1.0 + 0.12 * (3.0 * theta + p1).sin() + 0.07 * (5.0 * theta + p2).sin());
            if d < r + 1.0 {
                let edge = (r + 1.0 - d).clamp(0.0, 1.0);
                let u = d / r;
                let local = ((u - front) / soft + 0.5).clamp(0.0, 1.0) * started;
                let opaque = mix(*px, [0.96, 0.95, 0.91], 0.96);
                let raw = mix(*px, clear, 0.2);
                *px = mix(*px, mix(raw, opaque, local), edge);
            }
        });
        // Raw white is glossy.
        self.highlight(
            (c.0 - base * 0.4, c.1 - base * 0.45),
            base * 0.3,
            0.3 * (1.0 - set),
        );
        let yolk = YOLK_RADIUS * s;
        self.disc(c, yolk, |px, d, r| {
            let edge = ((r - d) / 1.2).clamp(0.0, 1.0);
            let shade = 1.0 - 0.2 * (d / r).powi(2);
            let colour = mix([0.98, 0.6, 0.08], [1.0, 0.86, 0.62], 0.35 * set);
            *px = mix(*px, scale(colour, shade), edge);
        });
        self.highlight(
            (c.0 - yolk * 0.35, c.1 - yolk * 0.4),
            yolk * 0.35,
            0.45 * (1.0 - 0.6 * set),
        );
    }

    fn draw_broccoli(&mut self, portion: &Portion, offset: (f32, f32), s: f32, in_water: bool) {
        let b = portion.progress as f32;
        let brown = portion.browning as f32;
        let mut colour = mix([0.3, 0.42, 0.17], [0.13, 0.6, 0.17], b);
        colour = mix(colour, [0.36, 0.29, 0.1], 0.85 * brown);
        if in_water {
            colour = mix(colour, [0.3, 0.45, 0.5], 0.25);
        }
        let florets = self.layout.broccoli.clone();
        for (i, &(fx, fy, fr)) in florets.iter().enumerate() {
            let c = (fx + offset.0, fy + offset.1);
            for k in 0..5 {
                let a = k as f32 * 1.2566 + i as f32;
                let bump = (c.0 + a.cos() * fr * 0.55 * s, c.1 + a.sin() * fr * 0.55 * s);
                let seed = (i * 7 + k) as u32;
                self.disc(bump, fr * 0.6 * s, |px, d, r| {
                    let edge = ((r - d) / 1.2).clamp(0.0, 1.0);
                    let grain = 0.82 + 0.18 * hash01(seed.wrapping_mul(977) ^ (d * 3.0) as u32);
                    let shade = 1.0 - 0.3 * (d / r);
                    *px = mix(*px, scale(colour, grain * shade), edge);
                });
            }
        }
    }

    fn draw_other(&mut self, portion: &Portion, centre: (f32, f32), s: f32) {
        let h = portion
            .name
            .bytes()
            .fold(7u32, |a, b| a.wrapping_mul(31).wrapping_add(b as u32));
        let c = (
            centre.0 + (hash01(h) - 0.5) * 60.0 * s,
            centre.1 + (hash01(h ^ 91) - 0.5) * 60.0 * s,
        );
        let colour = [
            0.4 + 0.5 * hash01(h ^ 3),
            0.4 + 0.5 * hash01(h ^ 5),
            0.3 + 0.4 * hash01(h ^ 11),
        ];
        self.disc(c, 20.0 * s, |px, d, r| {
            let edge = ((r - d) / 1.2).clamp(0.0, 1.0);
            *px = mix(*px, colour, 0.9 * edge);
        });
    }

    fn draw_bubbles(&mut self, temp: f32, offset: (f32, f32), s: f32, frame_seed: u64) {
        // Small bubbles cling to the bottom from about 40 °C.
        let cling = ((temp - 40.0) / 30.0).clamp(0.0, 1.0);
        let clinging = (self.layout.nucleation.len() as f32 * cling) as usize;
        let spots = self.layout.nucleation[..clinging].to_vec();
        for (x, y) in spots {
            self.bubble((x + offset.0, y + offset.1), 1.3 * s);
        }
        // Rising bubbles: more and larger as the water nears the boil; at the boil they
        // churn the whole surface.
        let heat = ((temp - 62.0) / 38.0).clamp(0.0, 1.0);
        if heat <= 0.0 {
            return;
        }
        let boiling = temp >= 99.4;
        let count = (3.0 + 90.0 * heat * heat + if boiling { 60.0 } else { 0.0 }) as u32;
        let size = 1.2 + 4.0 * heat.powf(1.5) + if boiling { 2.0 } else { 0.0 };
        let mut state = (frame_seed as u32) | 1;
        let (cx, cy) = (self.centre.0 + offset.0, self.centre.1 + offset.1);
        for _ in 0..count {
            let u = next01(&mut state);
            let v = next01(&mut state);
            let k = next01(&mut state);
            let rr = 84.0 * s * u.sqrt();
            let a = v * std::f32::consts::TAU;
            let r = size * (0.5 + k) * s;
            self.bubble((cx + a.cos() * rr, cy + a.sin() * rr), r);
        }
    }

    fn bubble(&mut self, c: (f32, f32), r: f32) {
        self.disc(c, r + 0.8, |px, d, rr| {
            let inner = rr - 0.8;
            let rim = 1.0 - ((d - inner * 0.85) / (inner * 0.3 + 0.6)).abs().min(1.0);
            *px = mix(*px, [0.93, 0.95, 0.97], 0.55 * rim);
            if d < inner * 0.6 {
                *px = scale(*px, 0.92);
            }
        });
    }

    fn draw_steam(&mut self, temp: f32, t: f32) {
        let strength = ((temp - 72.0) / 28.0).clamp(0.0, 1.0) * 0.38;
        if strength <= 0.0 {
            return;
        }
        let (w, h) = (self.width, self.height);
        // About 20 pixels per noise cell, smoothly interpolated.
        let fx_scale = 0.05 * self.radius / 100.0;
        let fy_scale = 0.05 * self.radius / 100.0;
        // The haze drifts up and sideways over time.
        let scroll_y = t * 0.9;
        let scroll_x = (t * 0.13).sin() * 2.0;
        for y in 0..h {
            let ny = y as f32 * fy_scale + scroll_y;
            let y0 = ny.floor();
            let ty = smooth(ny - y0);
            let row0 = (y0 as usize) % (NOISE_H - 1);
            let row1 = (row0 + 1) % (NOISE_H - 1);
            for x in 0..w {
                let nx = x as f32 * fx_scale + scroll_x + 4.0;
                let x0 = nx.floor();
                let tx = smooth(nx - x0);
                let col0 = (x0.rem_euclid((NOISE_W - 1) as f32)) as usize;
                let col1 = (col0 + 1) % (NOISE_W - 1);
                let n = &self.steam_noise;
                let a = n[row0 * NOISE_W + col0] * (1.0 - tx) + n[row0 * NOISE_W + col1] * tx;
                let b = n[row1 * NOISE_W + col0] * (1.0 - tx) + n[row1 * NOISE_W + col1] * tx;
                let value = a * (1.0 - ty) + b * ty;
                let alpha = strength * self.steam_weight_at(x, y) * (value * 1.3).min(1.0);
                let px = &mut self.buffer[y * w + x];
                *px = mix(*px, [0.9, 0.91, 0.93], alpha);
            }
        }
    }

    fn draw_occluder(&mut self, o: Occlusion, centre: (f32, f32), t: f32) {
        let span = (o.end - o.start).max(0.1);
        // The arm reaches in, pauses, and withdraws.
        let phase = ((t - o.start) / span).clamp(0.0, 1.0);
        let extent = (phase * std::f32::consts::PI).sin().min(0.8) / 0.8;
        let (sin, cos) = o.angle.sin_cos();
        let far = self.width.max(self.height) as f32;
        let start = (centre.0 + cos * far, centre.1 + sin * far);
        let reach = self.radius * (1.6 - o.reach * extent);
        let tip = (centre.0 + cos * reach, centre.1 + sin * reach);
        let half_width = if o.arm { 17.0 } else { 7.0 } * self.radius / 100.0;
        let colour = if o.arm {
            [0.78, 0.79, 0.82]
        } else {
            [0.62, 0.45, 0.28]
        };
        let (w, h) = (self.width as i32, self.height as i32);
        let minx = (start.0.min(tip.0) - half_width).max(0.0) as i32;
        let maxx = ((start.0.max(tip.0) + half_width) as i32).min(w - 1);
        let miny = (start.1.min(tip.1) - half_width).max(0.0) as i32;
        let maxy = ((start.1.max(tip.1) + half_width) as i32).min(h - 1);
        let (vx, vy) = (start.0 - tip.0, start.1 - tip.1);
        let len2 = (vx * vx + vy * vy).max(1e-3);
        for y in miny..=maxy {
            for x in minx..=maxx {
                let (px_, py_) = (x as f32 + 0.5 - tip.0, y as f32 + 0.5 - tip.1);
                let along = ((px_ * vx + py_ * vy) / len2).clamp(0.0, 1.0);
                let (qx, qy) = (px_ - vx * along, py_ - vy * along);
                let d = (qx * qx + qy * qy).sqrt();
                if d < half_width + 1.0 {
                    let a = (half_width + 1.0 - d).clamp(0.0, 1.0);
                    // Round in cross-section: brightest along the middle.
                    let shade = 0.65 + 0.35 * (1.0 - (d / half_width).powi(2)).max(0.0).sqrt();
                    let px = &mut self.buffer[(y * w + x) as usize];
                    *px = mix(*px, scale(colour, shade), a);
                }
            }
        }
    }

    fn finish(&mut self, out: &mut RgbImage, t: f32, frame_seed: u64) {
        if out.width() as usize != self.width || out.height() as usize != self.height {
            *out = RgbImage::new(self.width as u32, self.height as u32);
        }
        let (p1, p2) = self.layout.drift_phase;
        let gain = 1.0 + 0.06 * (t * 0.17 + p1).sin() + 0.03 * (t * 0.57 + p2).sin();
        let warm = 0.025 * (t * 0.05 + p2).sin();
        let factors = [gain * (1.0 + warm), gain, gain * (1.0 - warm)];
        let mut state = (frame_seed >> 17) as u32 | 1;
        let raw: &mut [u8] = out;
        for (px, dst) in self.buffer.iter().zip(raw.chunks_exact_mut(3)) {
            state ^= state << 13;
            state ^= state >> 17;
            state ^= state << 5;
            // Triangular noise of about 2.5 levels standard deviation per channel.
            let n0 = ((state & 0xff) as f32 + ((state >> 8) & 0xff) as f32 - 255.0) * 0.024;
            let n1 =
                (((state >> 16) & 0xff) as f32 + ((state >> 24) & 0xff) as f32 - 255.0) * 0.024;
            let n2 = (n0 - n1) * 0.7;
            dst[0] = to_u8(px[0] * factors[0] * 255.0 + n0);
            dst[1] = to_u8(px[1] * factors[1] * 255.0 + n1);
            dst[2] = to_u8(px[2] * factors[2] * 255.0 + n2);
        }
    }

    /// Calls `paint(pixel, distance, radius)` for every pixel within `r` of `c`.
    fn disc(&mut self, c: (f32, f32), r: f32, mut paint: impl FnMut(&mut Rgb, f32, f32)) {
        self.visit(c, r + 1.0, |px, x, y| {
            let d = ((x - c.0).powi(2) + (y - c.1).powi(2)).sqrt();
            if d < r {
                paint(px, d, r);
            }
        });
    }

    /// Calls `paint(pixel, x, y)` for every pixel of the square of half-side `reach`
    /// around `c`, clipped to the image; x and y are pixel centres.
    fn visit(&mut self, c: (f32, f32), reach: f32, mut paint: impl FnMut(&mut Rgb, f32, f32)) {
        let w = self.width as i32;
        let h = self.height as i32;
        let x0 = ((c.0 - reach).floor() as i32).max(0);
        let x1 = ((c.0 + reach).ceil() as i32).min(w - 1);
        let y0 = ((c.1 - reach).floor() as i32).max(0);
        let y1 = ((c.1 + reach).ceil() as i32).min(h - 1);
        for y in y0..=y1 {
            let row = y as usize * self.width;
            for x in x0..=x1 {
                paint(
                    &mut self.buffer[row + x as usize],
                    x as f32 + 0.5,
                    y as f32 + 0.5,
                );
            }
        }
    }

    /// Steam is thickest over the pot and thins out away from it.
    fn steam_weight_at(&self, x: usize, y: usize) -> f32 {
        self.steam_weight[y * self.width + x]
    }

    /// A soft specular spot.
    fn highlight(&mut self, c: (f32, f32), r: f32, strength: f32) {
        if strength <= 0.0 || r <= 0.5 {
            return;
        }
        self.disc(c, r, |px, d, rr| {
            let a = strength * (1.0 - (d / rr).powi(2));
            *px = mix(*px, [1.0, 1.0, 0.97], a);
        });
    }
}

impl Layout {
    fn random(rng: &mut ChaCha8Rng, centre: (f32, f32), radius: f32, seed: u64) -> Layout {
        let s = radius / 100.0;
        let jitter = |rng: &mut ChaCha8Rng, amount: f32| rng.random_range(-amount..amount) * s;
        let butter = (
            centre.0 + jitter(rng, 12.0),
            centre.1 + jitter(rng, 12.0),
            rng.random_range(0.0..std::f32::consts::FRAC_PI_2),
        );
        let egg = (centre.0 + jitter(rng, 10.0), centre.1 + jitter(rng, 10.0));
        let egg_phase = (
            rng.random_range(0.0..std::f32::consts::TAU),
            rng.random_range(0.0..std::f32::consts::TAU),
        );
        let broccoli = (0..6)
            .map(|i| {
                let a = i as f32 * 1.047 + rng.random_range(-0.3..0.3);
                let rr = if i == 0 {
                    0.0
                } else {
                    rng.random_range(28.0..46.0) * s
                };
                let (cx, cy) = if i == 0 {
                    centre
                } else {
                    (centre.0 + a.cos() * rr, centre.1 + a.sin() * rr)
                };
                (cx, cy, rng.random_range(13.0..18.0))
            })
            .collect();
        let nucleation = (0..40)
            .map(|_| {
                let rr = rng.random_range(0.0f32..1.0).sqrt() * 82.0 * s;
                let a = rng.random_range(0.0..std::f32::consts::TAU);
                (centre.0 + a.cos() * rr, centre.1 + a.sin() * rr)
            })
            .collect();
        let mut occlusions = Vec::new();
        let mut t = rng.random_range(8.0..30.0);
        while t < OCCLUSION_HORIZON_S {
            let span = rng.random_range(0.8..2.2);
            occlusions.push(Occlusion {
                start: t,
                end: t + span,
                angle: rng.random_range(-2.6..-0.5),
                reach: rng.random_range(0.4..1.0),
                arm: rng.random_bool(0.5),
            });
            t += span + rng.random_range(20.0..45.0);
        }
        Layout {
            butter,
            egg,
            egg_phase,
            broccoli,
            nucleation,
            occlusions,
            drift_phase: (
                rng.random_range(0.0..std::f32::consts::TAU),
                rng.random_range(0.0..std::f32::consts::TAU),
            ),
            seed,
        }
    }

    fn occlusion_at(&self, t: f32) -> Option<Occlusion> {
        let index = self.occlusions.partition_point(|o| o.end <= t);
        self.occlusions.get(index).copied().filter(|o| o.start <= t)
    }

    /// Camera shake in whole pixels: a slow sway plus a small tremor.
    fn shake(&self, t: f32) -> (i32, i32) {
        let (p1, p2) = self.drift_phase;
        let dx = 1.2 * (t * 1.3 + p1).sin() + 0.6 * (t * 7.1 + p2).sin();
        let dy = 1.0 * (t * 1.7 + p2).sin() + 0.5 * (t * 5.3 + p1).sin();
        (dx.round() as i32, dy.round() as i32)
    }
}

fn smooth(t: f32) -> f32 {
    t * t * (3.0 - 2.0 * t)
}

fn mix(a: Rgb, b: Rgb, t: f32) -> Rgb {
    [
        a[0] + (b[0] - a[0]) * t,
        a[1] + (b[1] - a[1]) * t,
        a[2] + (b[2] - a[2]) * t,
    ]
}

fn scale(a: Rgb, k: f32) -> Rgb {
    [a[0] * k, a[1] * k, a[2] * k]
}

fn to_u8(v: f32) -> u8 {
    v.clamp(0.0, 255.0) as u8
}

fn hash01(mut x: u32) -> f32 {
    x ^= x >> 16;
    x = x.wrapping_mul(0x7feb_352d);
    x ^= x >> 15;
    x = x.wrapping_mul(0x846c_a68b);
    x ^= x >> 16;
    (x & 0xffff) as f32 / 65535.0
}

fn next01(state: &mut u32) -> f32 {
    *state ^= *state << 13;
    *state ^= *state >> 17;
    *state ^= *state << 5;
    (*state >> 8) as f32 / (1u32 << 24) as f32
}

#[cfg(test)]
mod tests {
    use super::super::physics::Physics;
    use super::*;
    use rand::SeedableRng;

    fn mean_in(image: &RgbImage, rect: PixelRect) -> [f64; 3] {
        let mut sum = [0.0; 3];
        let mut n = 0.0;
        for y in rect.y0..rect.y1 {
            for x in rect.x0..rect.x1 {
                let p = image.get_pixel(x, y);
                for c in 0..3 {
                    sum[c] += p[c] as f64;
                }
                n += 1.0;
            }
        }
        sum.map(|s| s / n)
    }

    fn pan_with(name: &str, progress: f64) -> VesselState {
        let mut physics = Physics::new(ChaCha8Rng::seed_from_u64(1));
        physics.add(VesselKind::FryingPan, name);
        let mut pan = physics.pan.clone();
        pan.contents[0].progress = progress;
        pan
    }

    #[test]
    fn butter_block_shrinks_into_a_pool() {
        let mut renderer = Renderer::new(VesselKind::FryingPan, WIDTH, HEIGHT, 7);
        let rect = renderer.content_rect();
        let mut solid = RgbImage::new(1, 1);
        let mut melted = RgbImage::new(1, 1);
        renderer.render(&pan_with("butter", 0.0), 1.0, &mut solid);
        renderer.render(&pan_with("butter", 1.0), 1.0, &mut melted);
        assert_eq!((solid.width(), solid.height()), (WIDTH, HEIGHT));
        // Count pale (block) pixels: many before, none after.
        let pale = |img: &RgbImage| {
            img.pixels()
                .filter(|p| p[0] > 215 && p[1] > 195 && p[2] > 110)
                .count()
        };
        assert!(pale(&solid) > 900, "block pixels {}", pale(&solid));
        assert!(
            pale(&melted) < pale(&solid) / 4,
            "{} vs {}",
            pale(&melted),
            pale(&solid)
        );
        // The pool tints a wider area golden: red over blue rises in the content area.
        let (a, b) = (mean_in(&solid, rect), mean_in(&melted, rect));
        assert!(b[0] - b[2] > a[0] - a[2] + 10.0, "{a:?} vs {b:?}");
    }

    #[test]
    fn egg_white_turns_opaque_and_water_gets_bubbles_and_steam() {
        let mut pan = Renderer::new(VesselKind::FryingPan, WIDTH, HEIGHT, 3);
        let rect = pan.content_rect();
        let (mut raw, mut set) = (RgbImage::new(1, 1), RgbImage::new(1, 1));
        pan.render(&pan_with("egg", 0.0), 2.0, &mut raw);
        pan.render(&pan_with("egg", 1.0), 2.0, &mut set);
        let brightness = |m: [f64; 3]| m.iter().sum::<f64>() / 3.0;
        assert!(brightness(mean_in(&set, rect)) > brightness(mean_in(&raw, rect)) + 40.0);

        let mut pot = Renderer::new(VesselKind::Pot, WIDTH, HEIGHT, 3);
        let mut physics = Physics::new(ChaCha8Rng::seed_from_u64(2));
        physics.add(VesselKind::Pot, "water");
        let (mut cold, mut hot) = (RgbImage::new(1, 1), RgbImage::new(1, 1));
        let mut vessel = physics.pot.clone();
        vessel.temp_c = 25.0;
        pot.render(&vessel, 2.0, &mut cold);
        vessel.temp_c = 100.0;
        pot.render(&vessel, 2.0, &mut hot);
        let rect = pot.content_rect();
        let bright_pixels =
            |img: &RgbImage| img.pixels().filter(|p| p[0] > 175 && p[2] > 180).count();
        assert!(
            bright_pixels(&hot) > bright_pixels(&cold) + 2000,
            "{} vs {}",
            bright_pixels(&hot),
            bright_pixels(&cold)
        );
        assert!(brightness(mean_in(&hot, rect)) > brightness(mean_in(&cold, rect)) + 15.0);
    }

    #[test]
    fn the_opaque_share_of_the_egg_white_is_its_set_fraction() {
        let mut pan = Renderer::new(VesselKind::FryingPan, WIDTH, HEIGHT, 8);
        let opaque = |pan: &mut Renderer, set: f64| {
            let mut image = RgbImage::new(1, 1);
            pan.render(&pan_with("egg", set), 3.0, &mut image);
            image.pixels().filter(|p| p[0] > 200 && p[2] > 185).count() as f64
        };
        let all = opaque(&mut pan, 1.0);
        assert!(all > 4000.0, "opaque white pixels {all}");
        assert!(opaque(&mut pan, 0.0) < 20.0);
        for set in [0.25, 0.5, 0.85] {
            let share = opaque(&mut pan, set) / all;
            assert!(
                (share - set).abs() < 0.05,
                "set {set}: opaque share {share}"
            );
        }
    }

    #[test]
    fn frames_are_reproducible_and_noisy() {
        let vessel = pan_with("butter", 0.3);
        let mut a = Renderer::new(VesselKind::FryingPan, WIDTH, HEIGHT, 11);
        let mut b = Renderer::new(VesselKind::FryingPan, WIDTH, HEIGHT, 11);
        let (mut fa, mut fb, mut fc) = (
            RgbImage::new(1, 1),
            RgbImage::new(1, 1),
            RgbImage::new(1, 1),
        );
        a.render(&vessel, 5.0, &mut fa);
        b.render(&vessel, 5.0, &mut fb);
        a.render(&vessel, 5.1, &mut fc);
        assert_eq!(fa.as_raw(), fb.as_raw(), "same seed and time, same frame");
        let differing = fa
            .as_raw()
            .iter()
            .zip(fc.as_raw())
            .filter(|(x, y)| x != y)
            .count();
        assert!(
            differing > fa.as_raw().len() / 3,
            "noise and drift change the next frame"
        );
    }

    #[test]
    fn an_arm_or_tool_sometimes_covers_the_view() {
        let mut renderer = Renderer::new(VesselKind::FryingPan, WIDTH, HEIGHT, 5);
        let occluded: Vec<f64> = (0..1200)
            .map(|i| i as f64 * 0.1)
            .filter(|&t| renderer.occluded_at(t))
            .collect();
        assert!(!occluded.is_empty(), "some occlusion within two minutes");
        assert!(
            occluded.len() < 200,
            "occlusions are occasional: {}",
            occluded.len()
        );
        let t = occluded[occluded.len() / 2];
        let vessel = pan_with("butter", 0.0);
        let (mut clear, mut covered) = (RgbImage::new(1, 1), RgbImage::new(1, 1));
        let free = (0..1200)
            .map(|i| i as f64 * 0.1)
            .find(|&u| u > t && !renderer.occluded_at(u))
            .unwrap();
        renderer.render(&vessel, free, &mut clear);
        renderer.render(&vessel, t, &mut covered);
        let changed = clear
            .pixels()
            .zip(covered.pixels())
            .filter(|(p, q)| (p[0] as i32 - q[0] as i32).abs() > 40)
            .count();
        assert!(changed > 300, "the occluder changes {changed} pixels");
    }
}
