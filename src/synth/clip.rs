//! The clip: the scene parts put together for one set of parameters, and the renderer of a
//! frame with its ground truth.

use std::f64::consts::TAU;

use super::attach::{self, Attachment};
use super::camera::Camera;
use super::fish::{Fish, FishPose};
use super::net::{Net, Tone};
use super::rng::{lerp3, mix, Rng};
use super::rope::Rope;
use super::tear::{place_tears, Tear};
use super::texture::Texture;
use super::water::Water;
use super::{
    CameraPose, ClipMeta, FishInfo, FishMotion, SynthParams, TearInfo, TextureInfo, GROUND_TRUTH,
};
use crate::error::Result;
use crate::frame::{BitMask, RgbFrame};

/// A deterministic synthetic clip: any frame can be rendered on its own.
pub struct SynthClip {
    params: SynthParams,
    pub(super) camera: Camera,
    net: Net,
    /// The real net image that replaces `net` and `water` (real-texture mode).
    texture: Option<Texture>,
    water: Water,
    pub(super) rope: Option<Rope>,
    pub(super) tears: Vec<Tear>,
    pub(super) fish: Vec<Fish>,
    attachments: Vec<Attachment>,
    /// Where the net ends, with [`SynthParams::net_edge`].
    edge: Option<Edge>,
    /// Scene time shown by each output frame; a duplicate shows its predecessor's.
    source: Vec<usize>,
    noise_seed: u64,
    flicker_seed: u64,
}

/// One rendered frame with its masks.
struct Rendered {
    rgb: RgbFrame,
    truth: BitMask,
    foreground: BitMask,
}

impl SynthClip {
    /// Builds the scene for `params`.
    ///
    /// # Panics
    /// If [`SynthClip::try_new`] fails: the parameters are invalid or the texture cannot be
    /// read.
    pub fn new(params: SynthParams) -> Self {
        Self::try_new(params).unwrap_or_else(|e| panic!("{e}"))
    }

    /// Builds the scene for `params`, reading [`SynthParams::texture`] if set.
    pub fn try_new(params: SynthParams) -> Result<Self> {
        params.validate()?;
        let texture = params.texture.as_deref().map(Texture::load).transpose()?;
        let (w, h, frames) = (params.width, params.height, params.frames);
        // The pan speed is given in pixels for a 640 px wide frame: scale it with the width.
        let speed = params
            .pan_speed
            .map(|px| px * w as f64 / 640.0 / params.scale);
        let mut camera = Camera::new(
            &mut Rng::new(params.seed, 1),
            params.scale,
            params.hover,
            speed,
            (params.approach, frames),
        );
        camera.oblique = params.oblique;
        camera.roll_rate = params.roll_rate.to_radians();
        let net = Net::new(&mut Rng::new(params.seed, 2), params.mesh, params.net);
        let water = Water::new(&mut Rng::new(params.seed, 3));

        let tears = place_tears(&mut Rng::new(params.seed, 4), &params, &camera, net.pitch);
        let clean = camera.clean_frames();
        let rope = Rope::place(
            &mut Rng::new(params.seed, 5),
            &params,
            &camera,
            &tears,
            net.pitch,
        );

        let attachments = attach::place(
            &mut Rng::new(params.seed, 10),
            &params,
            &camera,
            &tears,
            net.pitch,
        );
        // The net's edge: a line across the pan, reached by the image centre at 80 % of
        // the clip.
        let edge = params.net_edge.then(|| {
            let v = camera.velocity();
            let speed = v[0].hypot(v[1]);
            Edge {
                point: camera.view(0.8 * frames as f64, w, h).centre,
                normal: [v[0] / speed, v[1] / speed],
            }
        });

        let mut rng = Rng::new(params.seed, 6);
        let fish_count = match (params.fish, params.fish_count) {
            (false, _) => 0,
            (true, Some(n)) => n,
            (true, None) => (frames as f64 / 40.0).round().max(1.0) as usize,
        };
        let fish = (0..fish_count)
            .map(|j| {
                if params.fish_motion == FishMotion::Free {
                    return Fish::free(
                        &mut rng,
                        clean,
                        frames,
                        (w, h),
                        params.scale,
                        params.fish_look,
                    );
                }
                // With `fish_over_tear` the first fish is over the first tear's centre when
                // the camera is aimed at it.
                let meet = (j == 0 && params.fish_over_tear)
                    .then(|| tears.first())
                    .flatten()
                    .map(|t| (t.info.placed_at_frame as f64, t.info.centre));
                Fish::relative(
                    &mut rng,
                    &camera,
                    (clean, frames),
                    (w, h),
                    params.scale,
                    params.fish_look,
                    params.fish_motion,
                    params.fish_speed,
                    meet,
                )
            })
            .collect();

        let mut rng = Rng::new(params.seed, 7);
        let mut source: Vec<usize> = Vec::with_capacity(frames);
        for i in 0..frames {
            let dup = i > 0 && rng.chance(params.dup_rate);
            source.push(if dup { source[i - 1] } else { i });
        }

        Ok(Self {
            texture,
            noise_seed: Rng::new(params.seed, 8).next(),
            flicker_seed: Rng::new(params.seed, 9).next(),
            params,
            camera,
            net,
            water,
            rope,
            tears,
            fish,
            attachments,
            edge,
            source,
        })
    }

    pub fn params(&self) -> &SynthParams {
        &self.params
    }

    /// Number of output frames.
    pub fn len(&self) -> usize {
        self.params.frames
    }

    pub fn is_empty(&self) -> bool {
        self.params.frames == 0
    }

    /// Output frame indices that repeat the previous output frame exactly.
    pub fn duplicates(&self) -> Vec<usize> {
        (1..self.source.len())
            .filter(|&i| self.source[i] == self.source[i - 1])
            .collect()
    }

    /// Frames at the start until the camera cruises (0 without [`SynthParams::hover`]): it
    /// hovers almost still, giving the background model (METHOD.md step 6) its first samples
    /// of the same water, then speeds up.
    pub fn settle_frames(&self) -> usize {
        self.camera.settle_frames()
    }

    /// The tears as placed on the net, with the frames they are in view.
    pub fn tears(&self) -> Vec<TearInfo> {
        let (w, h) = (self.params.width, self.params.height);
        self.tears
            .iter()
            .map(|tear| {
                let (mut visible, mut full) = (Vec::new(), Vec::new());
                let mut mask = BitMask::new(w, h);
                for i in 0..self.len() {
                    let view = self.camera.view(self.source[i] as f64, w, h);
                    mask.words.fill(0);
                    tear.rasterise(&view, &mut mask);
                    if mask.count() > 0 {
                        push_run(&mut visible, i);
                    }
                    if tear.inside(&view, w, h) {
                        push_run(&mut full, i);
                    }
                }
                TearInfo {
                    visible,
                    in_full_view: full,
                    ..tear.info.clone()
                }
            })
            .collect()
    }

    /// The fish, with the frames they are in view.
    pub fn fish(&self) -> Vec<FishInfo> {
        let (w, h) = (self.params.width, self.params.height);
        self.fish
            .iter()
            .enumerate()
            .map(|(j, f)| {
                let mut visible = Vec::new();
                for i in 0..self.len() {
                    let t = self.source[i] as f64;
                    if in_frame(&f.pose(t, &self.camera.view(t, w, h)), w, h) {
                        push_run(&mut visible, i);
                    }
                }
                let over = j == 0 && self.params.fish_over_tear && f.motion != FishMotion::Free;
                FishInfo {
                    look: f.look,
                    motion: f.motion,
                    velocity: f.velocity(self.params.scale),
                    speed_vs_pan: f.speed_vs_pan,
                    length: f.length(),
                    visible,
                    over_tear: (over && !self.tears.is_empty()).then_some(0),
                }
            })
            .collect()
    }

    /// Where the camera looks in output frame `i` (a duplicate repeats its predecessor's pose).
    pub fn camera(&self, i: usize) -> CameraPose {
        let v = self
            .camera
            .view(self.source[i] as f64, self.params.width, self.params.height);
        CameraPose {
            centre: v.centre,
            pixels_per_unit: v.ppu,
            roll: v.sin.atan2(v.cos),
        }
    }

    /// The true displacement of the net from output frame `frame − 1` to `frame` at the image
    /// centre, in image pixels: the net point at the centre of frame − 1 is at the centre +
    /// (dx, dy) in `frame`. Frame 0 and duplicates give (0, 0).
    ///
    /// # Panics
    /// If `frame >= self.len()`.
    pub fn true_motion(&self, frame: usize) -> (f64, f64) {
        let (from, to) = (self.source[frame.saturating_sub(1)], self.source[frame]);
        if from == to {
            return (0.0, 0.0);
        }
        let (w, h) = (self.params.width, self.params.height);
        let [dx, dy] = self.camera.motion(from as f64, to as f64, w, h);
        (dx, dy)
    }

    /// What `meta.json` holds.
    pub fn meta(&self) -> ClipMeta {
        let synthetic = self.texture.is_none();
        ClipMeta {
            params: self.params.clone(),
            mesh: synthetic.then_some(self.net.kind),
            pitch: synthetic.then_some(self.net.pitch),
            thread: synthetic.then_some(self.net.thread),
            bright_threads: synthetic.then_some(match self.net.tone {
                Tone::Light(_) => true,
                Tone::Dark(c) => c[1] > 100.0,
            }),
            texture: self.texture.as_ref().map(|t| TextureInfo {
                size: t.size(),
                mean: t.mean(),
                water: t.mean_water(),
            }),
            tear_count: self.tears.len(),
            tear_kinds: self.tears.iter().map(|t| t.info.kind).collect(),
            tears: self.tears(),
            duplicates: self.duplicates(),
            fish_count: self.fish.len(),
            fish: self.fish(),
            attachments: self.attachments.iter().map(Attachment::info).collect(),
            net_edge: self
                .edge
                .map(|e| [e.point[0], e.point[1], e.normal[0], e.normal[1]]),
            settle_frames: self.settle_frames(),
            camera: (0..self.len()).map(|i| self.camera(i)).collect(),
            mesh_pitch_px: (0..self.len())
                .map(|i| synthetic.then(|| self.net.pitch * self.camera(i).pixels_per_unit))
                .collect(),
            motion: (0..self.len())
                .map(|i| {
                    let (dx, dy) = self.true_motion(i);
                    [dx, dy]
                })
                .collect(),
            ground_truth: GROUND_TRUTH,
        }
    }

    /// Output frame `i` and its ground truth (set = torn area visible in this frame).
    ///
    /// # Panics
    /// If `i >= self.len()`.
    pub fn frame(&self, i: usize) -> (RgbFrame, BitMask) {
        let r = self.render(self.source[i]);
        (r.rgb, r.truth)
    }

    /// Pixels covered (≥ ½) by anything in front of the water in output frame `i`: threads,
    /// algae, rope and fish. What a perfect segmentation would call foreground.
    pub fn foreground(&self, i: usize) -> BitMask {
        self.render(self.source[i]).foreground
    }

    /// Output frames with their ground truth, in order.
    pub fn iter(&self) -> impl Iterator<Item = (RgbFrame, BitMask)> + '_ {
        (0..self.len()).map(|i| self.frame(i))
    }

    /// The global illumination at scene time `t` (1 = steady): a random level per frame and
    /// a slow swell, within 1 ± [`SynthParams::flicker`].
    fn light(&self, t: usize) -> f64 {
        let amp = self.params.flicker;
        if amp == 0.0 {
            return 1.0;
        }
        let jump = (mix(self.flicker_seed ^ t as u64) >> 11) as f64 / (1u64 << 53) as f64;
        let swell = (TAU * t as f64 / 23.0).sin();
        1.0 + amp * (0.6 * (2.0 * jump - 1.0) + 0.4 * swell)
    }

    /// Renders scene time `t`.
    fn render(&self, t: usize) -> Rendered {
        let (w, h) = (self.params.width, self.params.height);
        let tf = t as f64;
        let view = self.camera.view(tf, w, h);
        let drift = self.water.drift(tf);
        let fish: Vec<FishPose> = self
            .fish
            .iter()
            .map(|f| f.pose(tf, &view))
            .filter(|p| in_frame(p, w, h))
            .collect();
        let light = self.light(t);
        let blur = self.params.defocus * tf / self.len().saturating_sub(1).max(1) as f64;
        let noise_scale = self.params.noise / (1.0f64 / 6.0).sqrt() / 1024.0;
        let frame_seed = mix(self.noise_seed ^ (t as u64).wrapping_mul(0xD6E8_FEB8_6659_FD93));

        let mut torn_mask = BitMask::new(w, h);
        for tear in &self.tears {
            tear.rasterise(&view, &mut torn_mask);
        }
        let mut rgb = vec![0u8; 3 * w * h];
        let mut truth = BitMask::new(w, h);
        let mut foreground = BitMask::new(w, h);
        for y in 0..h {
            let (yf, gy) = (y as f64, (y as f64 + 0.5) / h as f64);
            let row_water = lerp3(self.water.top, self.water.bottom, gy);
            let row_fish: Vec<&FishPose> = fish
                .iter()
                .filter(|p| p.bbox[1] <= yf + 1.0 && p.bbox[3] >= yf)
                .collect();
            for x in 0..w {
                let xf = x as f64;
                let k = drift * (1.0 + self.water.tilt * ((xf + 0.5) / w as f64 - 0.5));
                let mut c = [row_water[0] * k, row_water[1] * k, row_water[2] * k];
                let p = view.to_net(xf, yf);
                // An oblique wall: the far side fades into dark water and blur.
                let far = view.far(xf);
                let mut blur = blur;
                if far > 0.0 {
                    c = c.map(|v| v * (1.0 - 0.55 * far));
                    blur += 10.0 * far;
                }
                let mut far_water = c;
                let torn = torn_mask.get(x, y);
                // Past the net's edge there is only water: nothing there is torn.
                let netted = self.edge.is_none_or(|e| e.has_net(p));
                let mut cover = 0.0f64;
                if let Some(texture) = &self.texture {
                    // The photograph, or the water behind it where the net is torn.
                    let water = texture.water(p);
                    if far > 0.0 {
                        far_water = water.map(|v| v * (1.0 - 0.55 * far));
                    }
                    let open = torn || !netted;
                    c = if open { water } else { texture.sample(p) };
                    cover = (!open && texture.is_thread(c, water)) as u8 as f64;
                } else if !torn && netted {
                    let (cov, col) = self.net.sample(p, view.ppu, c, blur);
                    c = lerp3(c, col, cov);
                    cover = cov;
                }
                let mut occluded = 0.0f64;
                for a in &self.attachments {
                    let (cov, col) = a.sample(p, view.ppu);
                    if cov > 0.0 {
                        c = lerp3(c, col, cov);
                        occluded = occluded.max(cov);
                    }
                }
                if let Some(rope) = &self.rope {
                    let (cov, col) = rope.sample(p, view.ppu);
                    c = lerp3(c, col, cov);
                    occluded = occluded.max(cov);
                }
                if far > 0.0 {
                    // Everything on the far part of the wall fades into the water.
                    c = lerp3(c, far_water, 0.8 * far);
                }
                for f in &row_fish {
                    if xf + 1.0 >= f.bbox[0] && xf <= f.bbox[2] {
                        let (cov, col) = f.sample(xf, yf);
                        c = lerp3(c, col, cov);
                        occluded = occluded.max(cov);
                    }
                }
                if torn && netted && occluded < 0.5 {
                    truth.set(x, y, true);
                }
                if cover.max(occluded) >= 0.5 {
                    foreground.set(x, y, true);
                }
                if light != 1.0 {
                    c = [c[0] * light, c[1] * light, c[2] * light];
                }
                // Sensor noise: a triangular distribution per channel from one hash.
                let i = y * w + x;
                let hash = mix(frame_seed ^ i as u64);
                for (ch, v) in c.iter().enumerate() {
                    let bits = hash >> (20 * ch);
                    let tri = (bits & 1023) as f64 + ((bits >> 10) & 1023) as f64 - 1023.0;
                    rgb[3 * i + ch] = (v + tri * noise_scale + 0.5).clamp(0.0, 255.0) as u8;
                }
            }
        }
        Rendered {
            rgb: RgbFrame::new(w, h, rgb),
            truth,
            foreground,
        }
    }
}

/// Whether a fish's bounding box meets the frame.
fn in_frame(p: &FishPose, w: usize, h: usize) -> bool {
    p.bbox[2] >= 0.0 && p.bbox[0] <= w as f64 && p.bbox[3] >= 0.0 && p.bbox[1] <= h as f64
}

/// Adds frame `i` to inclusive runs of consecutive frames.
fn push_run(runs: &mut Vec<[usize; 2]>, i: usize) {
    match runs.last_mut() {
        Some(last) if last[1] + 1 == i => last[1] = i,
        _ => runs.push([i, i]),
    }
}

/// The edge of the net: a line in net coordinates; the net lies on the side `normal` points
/// away from.
#[derive(Clone, Copy)]
struct Edge {
    point: [f64; 2],
    normal: [f64; 2],
}

impl Edge {
    #[inline]
    fn has_net(self, p: [f64; 2]) -> bool {
        (p[0] - self.point[0]) * self.normal[0] + (p[1] - self.point[1]) * self.normal[1] < 0.0
    }
}

/// Where an element shows: the pixels where a frame rendered with it (`with`) and the same
/// frame rendered without it (`without`, the clip with that knob off) differ by at least `min`
/// in some channel. What the figures and tests score a stage on (fish bodies, objects fixed
/// to the net).
pub fn shows(with: &RgbFrame, without: &RgbFrame, min: u8) -> BitMask {
    BitMask::from_fn(with.width, with.height, |x, y| {
        let (p, q) = (with.pixel(x, y), without.pixel(x, y));
        (0..3).any(|c| p[c].abs_diff(q[c]) >= min)
    })
}
