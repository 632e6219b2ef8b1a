//! The clip: the scene parts put together for one set of parameters, and the renderer of a
//! frame with its ground truth.

use super::camera::Camera;
use super::fish::{Fish, FishPose};
use super::net::{Net, Tone};
use super::rng::{lerp3, mix, Rng};
use super::rope::Rope;
use super::tear::{place_tears, Tear};
use super::water::Water;
use super::{CameraPose, ClipMeta, SynthParams, TearInfo, GROUND_TRUTH};
use crate::frame::{BitMask, RgbFrame};

/// A deterministic synthetic clip: any frame can be rendered on its own.
pub struct SynthClip {
    params: SynthParams,
    pub(super) camera: Camera,
    net: Net,
    water: Water,
    rope: Option<Rope>,
    pub(super) tears: Vec<Tear>,
    fish: Vec<Fish>,
    /// Scene time shown by each output frame; a duplicate shows its predecessor's.
    source: Vec<usize>,
    noise_seed: u64,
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
    /// If [`SynthParams::validate`] rejects the parameters.
    pub fn new(params: SynthParams) -> Self {
        if let Err(e) = params.validate() {
            panic!("{e}");
        }
        let (w, h, frames) = (params.width, params.height, params.frames);
        let camera = Camera::new(&mut Rng::new(params.seed, 1), params.scale, params.hover);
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

        let mut rng = Rng::new(params.seed, 6);
        let fish_count = if params.fish {
            (frames as f64 / 40.0).round().max(1.0) as usize
        } else {
            0
        };
        let fish = (0..fish_count)
            .map(|_| Fish::new(&mut rng, clean, frames, w, h, params.scale))
            .collect();

        let mut rng = Rng::new(params.seed, 7);
        let mut source: Vec<usize> = Vec::with_capacity(frames);
        for i in 0..frames {
            let dup = i > 0 && rng.chance(params.dup_rate);
            source.push(if dup { source[i - 1] } else { i });
        }

        Self {
            noise_seed: Rng::new(params.seed, 8).next(),
            params,
            camera,
            net,
            water,
            rope,
            tears,
            fish,
            source,
        }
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

    /// The tears as placed on the net.
    pub fn tears(&self) -> Vec<TearInfo> {
        self.tears.iter().map(|t| t.info.clone()).collect()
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
        ClipMeta {
            params: self.params.clone(),
            mesh: self.net.kind,
            pitch: self.net.pitch,
            thread: self.net.thread,
            bright_threads: match self.net.tone {
                Tone::Light(_) => true,
                Tone::Dark(c) => c[1] > 100.0,
            },
            tear_count: self.tears.len(),
            tear_kinds: self.tears.iter().map(|t| t.info.kind).collect(),
            tears: self.tears(),
            duplicates: self.duplicates(),
            fish_count: self.fish.len(),
            settle_frames: self.settle_frames(),
            camera: (0..self.len()).map(|i| self.camera(i)).collect(),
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

    /// Renders scene time `t`.
    fn render(&self, t: usize) -> Rendered {
        let (w, h) = (self.params.width, self.params.height);
        let tf = t as f64;
        let view = self.camera.view(tf, w, h);
        let drift = self.water.drift(tf);
        let fish: Vec<FishPose> = self
            .fish
            .iter()
            .map(|f| f.pose(tf))
            .filter(|p| {
                p.bbox[2] >= 0.0
                    && p.bbox[0] <= w as f64
                    && p.bbox[3] >= 0.0
                    && p.bbox[1] <= h as f64
            })
            .collect();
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
                let torn = torn_mask.get(x, y);
                let mut cover = 0.0f64;
                if !torn {
                    let (cov, col) = self.net.sample(p, view.ppu, c);
                    c = lerp3(c, col, cov);
                    cover = cov;
                }
                let mut occluded = 0.0f64;
                if let Some(rope) = &self.rope {
                    let (cov, col) = rope.sample(p, view.ppu);
                    c = lerp3(c, col, cov);
                    occluded = cov;
                }
                for f in &row_fish {
                    if xf + 1.0 >= f.bbox[0] && xf <= f.bbox[2] {
                        let (cov, col) = f.sample(xf, yf);
                        c = lerp3(c, col, cov);
                        occluded = occluded.max(cov);
                    }
                }
                if torn && occluded < 0.5 {
                    truth.set(x, y, true);
                }
                if cover.max(occluded) >= 0.5 {
                    foreground.set(x, y, true);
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
