//! Synthetic ROV clips with pixel ground truth, for tests, tuning and scoring ([`crate::eval`]).
//!
//! Real footage with known tears is scarce (the thesis had to stage them), so this module
//! renders clips whose damage is known exactly. The scene is built for what the method
//! responds to (METHOD.md): damage is open water showing through an area that holds a disc of
//! radius R = 14 px, so
//!
//! * the **net** covers the whole frame, square or diamond mesh, with openings clearly smaller
//!   than that disc, anti-aliased, slightly wavy, with knots, and smooth greenish **algae**
//!   thickening some threads. [`NetStyle::Dense`] (the default): pitch 15–21, threads 2.2–3.6
//!   net units, light or dark grey, openings at most ≈ 22 px across against the disc's 29.
//!   [`NetStyle::Sparse`]: pitch 20–24, threads 1.4–2.0, dark grey or light and tinted by the
//!   water (white nylon seen through green water: water colour + 55–85), openings at most
//!   ≈ 26 px;
//! * **tears** remove every thread inside a polygon in net coordinates, clearly larger than
//!   the disc: a round or irregular hole (56–84 across), an L-shaped tear (arms 70–120 long,
//!   38–48 wide) and a vertical tear (a lens 110–150 tall, 44–56 wide), with ragged edges;
//!   they are placed where the camera looks in the middle part of the clip;
//! * the **camera** pans slowly (1.5–2.5 net units per frame) with a slight zoom (up to
//!   +4–8 %), a little roll and a slow wobble; with [`SynthParams::hover`] it first hovers
//!   almost still for 14–18 frames (circling half a pixel a frame), then speeds up over 16–24
//!   frames;
//! * the **water** is a smooth gradient fixed in image coordinates (ambient light) with a slow
//!   brightness drift, a thick twisted **rope** is fixed to the net away from the tears, fast
//!   smooth **fish** of changing brightness swim in front of everything (when
//!   [`SynthParams::fish`]), and mild sensor **noise** is added per frame;
//! * with probability [`SynthParams::dup_rate`] an output frame repeats the previous output
//!   frame exactly (a capture error, METHOD.md step 11); its ground truth repeats too.
//!
//! **Why [`SynthParams::hover`].** The TMCSU background (METHOD.md step 6) starts undefined
//! (0), and a blocked pixel pushes 0 into its buffer until it is defined, so a pixel becomes
//! defined only if it is unblocked in its first three sampled frames (k = 0, 5, 10), or in 7 of its
//! last 10. Once enough is defined that T_c stays below the 70 % overshoot limit, FG^T is
//! used, and wherever the smoothed background is still undefined T_c is set, FG^T blocks it
//! and it never learns: such patches stay foreground for good. So the model only comes up
//! whole if the blocking filter is sparse and still during those first samples: a sparse net
//! (LSPD and SD mark bands of about 4 px around each thread), a camera that hardly moves, and
//! no rope or fish in view ([`SynthClip::settle_frames`]; rope and fish keep out of the first
//! view). [`NetStyle::Sparse`] with `hover` is that scene. With the dense net, or without
//! hovering, the model mostly never comes up (T_c overshoots in every frame) or comes up in
//! patches, and damage rests on LSPD and SD alone, which still find most tears. Even with it
//! a patch may stay blocked for good in some seeds.
//!
//! Lengths are in net units: one net unit is [`SynthParams::scale`] image pixels at zoom 1.
//! They are not scaled with the frame size on purpose: the method's radius is in pixels, so a
//! smaller frame shows fewer meshes of the same pixel size rather than smaller meshes.
//!
//! **Ground truth** of a frame: the pixels whose centre maps into a tear polygon (threads
//! missing) and where open water is actually visible, i.e. not covered (coverage ≥ ½) by a fish
//! or the rope in front. A fish passing in front of a hole hides it; the detector should not be
//! asked to see through it.
//!
//! Everything is a pure function of the parameters: [`SynthClip::frame`] renders any frame
//! without rendering the ones before it, with a private splitmix64 generator and one derived
//! stream per scene part (so, for one seed, changing `tears`, `fish` or `dup_rate` keeps the
//! net, camera and water the same).

use std::f64::consts::{FRAC_1_SQRT_2, FRAC_PI_2, PI, TAU};
use std::fs;
use std::path::Path;

use serde::{Deserialize, Serialize};

use crate::error::{Error, Result};
use crate::frame::{BitMask, RgbFrame};

/// Mesh geometry of the net.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum MeshKind {
    /// Threads along the net's u and v axes.
    Square,
    /// Threads along the diagonals.
    Diamond,
}

/// How dense and how contrasted the net is (lengths in net units).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum NetStyle {
    /// Pitch 15–21, threads 2.2–3.6, light or dark grey: LSPD and SD mark every thread
    /// wherever the camera looks; the TMCSU background rarely comes up (T_c overshoots).
    Dense,
    /// Pitch 20–24, threads 1.4–2.0, dark grey or light and tinted by the water: sparse and
    /// soft enough for the TMCSU background to come up, given [`SynthParams::hover`].
    Sparse,
}

/// The tear kinds of the thesis (Section 1.4, Fig. 1.3).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum TearKind {
    /// A round or irregular hole.
    Hole,
    /// Two perpendicular slits that open into an L.
    LTear,
    /// A long vertical slit that opens into a lens.
    Vertical,
}

/// Net units that algae add to a thread's thickness at most.
const ALGAE: f64 = 2.0;

const TEAR_KINDS: [TearKind; 3] = [TearKind::Hole, TearKind::LTear, TearKind::Vertical];

/// What to render.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SynthParams {
    pub frames: usize,
    pub width: usize,
    pub height: usize,
    pub seed: u64,
    /// Number of tears (kinds cycle through hole, L-tear, vertical from a seeded start).
    pub tears: usize,
    /// Fish swimming in front of the net.
    pub fish: bool,
    /// Probability that an output frame (other than the first) repeats the previous one.
    pub dup_rate: f64,
    /// Mesh geometry; `None` picks one from the seed.
    pub mesh: Option<MeshKind>,
    /// Mesh pitch, thread thickness and contrast.
    pub net: NetStyle,
    /// Image pixels per net unit at zoom 1 (the net's distance); 1.0 gives the sizes in the
    /// module docs, which suit the default radius of 14 px.
    pub scale: f64,
    /// Standard deviation of the sensor noise, in grey levels.
    pub noise: f64,
    /// Start with the camera hovering almost still, the rope and the fish out of view, so the
    /// TMCSU background model comes up clean (see the module docs). Off, the camera pans from
    /// the first frame.
    pub hover: bool,
}

impl Default for SynthParams {
    fn default() -> Self {
        Self {
            frames: 120,
            width: 640,
            height: 360,
            seed: 1,
            tears: 2,
            fish: true,
            dup_rate: 0.0,
            mesh: None,
            net: NetStyle::Dense,
            scale: 1.0,
            noise: 1.5,
            hover: false,
        }
    }
}

impl SynthParams {
    /// Rejects parameters no clip can be rendered from.
    pub fn validate(&self) -> Result<()> {
        let bad = |m: String| Err(Error::Input(format!("synthetic clip: {m}")));
        if self.width == 0 || self.height == 0 {
            return bad(format!(
                "frame size {}x{} is empty",
                self.width, self.height
            ));
        }
        if !(0.0..1.0).contains(&self.dup_rate) {
            return bad(format!("dup_rate {} is not in [0, 1)", self.dup_rate));
        }
        if !(self.scale.is_finite() && self.scale > 0.0) {
            return bad(format!("scale {} is not a positive number", self.scale));
        }
        if !(self.noise.is_finite() && self.noise >= 0.0) {
            return bad(format!("noise {} is not a non-negative number", self.noise));
        }
        Ok(())
    }
}

/// One tear as placed on the net, in net units.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct TearInfo {
    pub kind: TearKind,
    /// Centre of the tear's polygon.
    pub centre: [f64; 2],
    /// `[u_min, v_min, u_max, v_max]` of the polygon.
    pub bbox: [f64; 4],
    /// The frame at which the camera was aimed to show this tear.
    pub placed_at_frame: usize,
}

/// Where the camera looks in one output frame.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct CameraPose {
    /// Net point at the image centre.
    pub centre: [f64; 2],
    /// Image pixels per net unit (scale × zoom).
    pub pixels_per_unit: f64,
    /// Roll of the image axes against the net axes, radians.
    pub roll: f64,
}

/// Everything `meta.json` records about a clip.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct ClipMeta {
    pub params: SynthParams,
    pub mesh: MeshKind,
    /// Mesh pitch and thread thickness, net units.
    pub pitch: f64,
    pub thread: f64,
    /// Whether threads are brighter than the water.
    pub bright_threads: bool,
    pub tear_count: usize,
    pub tear_kinds: Vec<TearKind>,
    pub tears: Vec<TearInfo>,
    /// Output frame indices that repeat the previous frame.
    pub duplicates: Vec<usize>,
    pub fish_count: usize,
    /// Frames at the start until the camera cruises (0 without [`SynthParams::hover`]). The
    /// method may skip some of them as duplicates (METHOD.md step 11: they barely differ).
    pub settle_frames: usize,
    /// Camera pose per output frame (net coordinates of what is seen).
    pub camera: Vec<CameraPose>,
    pub ground_truth: &'static str,
}

const GROUND_TRUTH: &str = "255 = pixel centre inside a tear polygon (threads missing) and not \
                            covered by a fish or the rope in front";

// ---------------------------------------------------------------------------------------------
// Randomness: splitmix64, a stream per scene part, stateless hashes for per-pixel values.

fn mix(mut z: u64) -> u64 {
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

struct Rng(u64);

impl Rng {
    /// Stream `part` of `seed`.
    fn new(seed: u64, part: u64) -> Self {
        Rng(mix(seed ^ mix(part.wrapping_add(0x5851_F42D_4C95_7F2D))))
    }

    fn next(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        mix(self.0)
    }

    /// Uniform in [0, 1).
    fn unit(&mut self) -> f64 {
        (self.next() >> 11) as f64 / (1u64 << 53) as f64
    }

    fn range(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * self.unit()
    }

    fn chance(&mut self, p: f64) -> bool {
        self.unit() < p
    }

    fn sign(&mut self) -> f64 {
        if self.chance(0.5) {
            1.0
        } else {
            -1.0
        }
    }
}

/// Smooth value noise in [0, 1] with unit cells.
fn value_noise(seed: u64, x: f64, y: f64) -> f64 {
    let (fx, fy) = (floor_fast(x), floor_fast(y));
    let (ix, iy) = (fx as i64, fy as i64);
    let corner = |dx: i64, dy: i64| {
        let h = mix(seed
            ^ ((ix + dx) as u64).wrapping_mul(0x9E37_79B9_7F4A_7C15)
            ^ ((iy + dy) as u64).wrapping_mul(0xC2B2_AE3D_27D4_EB4F));
        (h >> 11) as f64 / (1u64 << 53) as f64
    };
    let s = |t: f64| t * t * (3.0 - 2.0 * t);
    let (tx, ty) = (s(x - fx), s(y - fy));
    let top = corner(0, 0) + (corner(1, 0) - corner(0, 0)) * tx;
    let bottom = corner(0, 1) + (corner(1, 1) - corner(0, 1)) * tx;
    top + (bottom - top) * ty
}

/// `f64::floor` for the per-pixel loops, where the std one is a libm call on baseline x86-64.
#[inline]
fn floor_fast(x: f64) -> f64 {
    let t = x as i64 as f64;
    if t > x {
        t - 1.0
    } else {
        t
    }
}

/// `sin` for the per-pixel loops: reduced to [-π/2, π/2], then Taylor to x¹¹ (error < 1e-7).
#[inline]
fn sin_fast(x: f64) -> f64 {
    let y = x - TAU * floor_fast(x * (1.0 / TAU) + 0.5);
    let y = if y > FRAC_PI_2 {
        PI - y
    } else if y < -FRAC_PI_2 {
        -PI - y
    } else {
        y
    };
    let y2 = y * y;
    y * (1.0
        + y2 * (-1.0 / 6.0
            + y2 * (1.0 / 120.0
                + y2 * (-1.0 / 5040.0 + y2 * (1.0 / 362_880.0 - y2 / 39_916_800.0)))))
}

fn smoothstep(lo: f64, hi: f64, x: f64) -> f64 {
    let t = ((x - lo) / (hi - lo)).clamp(0.0, 1.0);
    t * t * (3.0 - 2.0 * t)
}

fn lerp3(a: [f64; 3], b: [f64; 3], t: f64) -> [f64; 3] {
    [
        a[0] + (b[0] - a[0]) * t,
        a[1] + (b[1] - a[1]) * t,
        a[2] + (b[2] - a[2]) * t,
    ]
}

/// Area coverage of a pixel by a band: `half` = half width and `dist` = distance of the pixel
/// centre from the band's axis, both in pixels (a box-filter approximation).
#[inline]
fn band_coverage(half: f64, dist: f64) -> f64 {
    (half + 0.5 - dist).clamp(0.0, 1.0)
}
// ---------------------------------------------------------------------------------------------
// Scene parts.

/// Slow pan, slight zoom and roll, a little wobble.
struct Camera {
    start: [f64; 2],
    /// Cruise velocity, net units per frame.
    velocity: [f64; 2],
    /// The settling phase: `settle` frames at `creep` × the cruise speed, then a linear ramp
    /// to cruise over `ramp` frames.
    settle: f64,
    ramp: f64,
    creep: f64,
    /// Radius of the hovering jitter (thruster corrections), net units.
    jitter: f64,
    hover: bool,
    scale: f64,
    zoom_amp: f64,
    zoom_period: f64,
    roll: f64,
    roll_amp: f64,
    wobble_amp: f64,
    wobble_period: f64,
    phase: f64,
}

/// The camera in one frame: image pixel centre ↔ net coordinates.
#[derive(Clone, Copy)]
struct View {
    centre: [f64; 2],
    half: [f64; 2],
    /// Pixels per net unit.
    ppu: f64,
    cos: f64,
    sin: f64,
}

impl View {
    /// Net coordinates of the centre of pixel (x, y).
    #[inline]
    fn to_net(self, x: f64, y: f64) -> [f64; 2] {
        let (dx, dy) = (
            (x + 0.5 - self.half[0]) / self.ppu,
            (y + 0.5 - self.half[1]) / self.ppu,
        );
        [
            self.centre[0] + self.cos * dx - self.sin * dy,
            self.centre[1] + self.sin * dx + self.cos * dy,
        ]
    }

    /// The inverse of [`View::to_net`]: the pixel whose centre is net point `p`, fractional.
    fn to_image(self, p: [f64; 2]) -> [f64; 2] {
        let (du, dv) = (p[0] - self.centre[0], p[1] - self.centre[1]);
        [
            (self.cos * du + self.sin * dv) * self.ppu + self.half[0] - 0.5,
            (-self.sin * du + self.cos * dv) * self.ppu + self.half[1] - 0.5,
        ]
    }
}

impl Camera {
    fn new(rng: &mut Rng, scale: f64, hover: bool) -> Self {
        let speed = rng.range(1.5, 2.5);
        let angle = rng.range(-0.45, 0.45) + if rng.chance(0.5) { 0.0 } else { PI };
        Self {
            start: [rng.range(-5000.0, 5000.0), rng.range(-5000.0, 5000.0)],
            velocity: [speed * angle.cos(), speed * angle.sin()],
            settle: rng.range(14.0, 18.0).round(),
            ramp: rng.range(16.0, 24.0),
            creep: rng.range(0.02, 0.04),
            jitter: rng.range(0.35, 0.5),
            hover,
            scale,
            zoom_amp: rng.range(0.04, 0.08),
            zoom_period: rng.range(150.0, 260.0),
            roll: rng.range(-0.08, 0.08),
            roll_amp: rng.range(0.01, 0.03),
            wobble_amp: rng.range(1.0, 3.0),
            wobble_period: rng.range(40.0, 80.0),
            phase: rng.range(0.0, TAU),
        }
    }

    /// Cruise-speed frames travelled by time `t`: ∫ speed / cruise speed.
    fn distance(&self, t: f64) -> f64 {
        if !self.hover {
            return t;
        }
        let (f0, t1, t2) = (self.creep, self.settle, self.settle + self.ramp);
        if t <= t1 {
            f0 * t
        } else if t <= t2 {
            f0 * t + (1.0 - f0) * (t - t1).powi(2) / (2.0 * self.ramp)
        } else {
            f0 * t1 + (1.0 + f0) / 2.0 * self.ramp + (t - t2)
        }
    }

    /// Frames at the start whose view the rope and the fish stay out of (the settling phase
    /// and a little more), so that the background model starts from open water and net.
    fn clean_frames(&self) -> usize {
        if self.hover {
            self.settle as usize + 5
        } else {
            0
        }
    }

    /// Frames until the camera cruises (0 without hovering).
    fn settle_frames(&self) -> usize {
        if self.hover {
            (self.settle + self.ramp).ceil() as usize
        } else {
            0
        }
    }

    fn view(&self, t: f64, width: usize, height: usize) -> View {
        let zoom = 1.0 + self.zoom_amp * 0.5 * (1.0 - (TAU * t / self.zoom_period).cos());
        let roll =
            self.roll + self.roll_amp * (TAU * t / (1.7 * self.zoom_period) + self.phase).sin();
        // While hovering the ROV barely drifts but circles a little (half a pixel a frame, so
        // no frame repeats its predecessor); the slow wobble grows with the speed.
        let moving = if self.hover {
            smoothstep(self.settle, self.settle + self.ramp, t)
        } else {
            1.0
        };
        let calm = self.creep + (1.0 - self.creep) * moving;
        let wobble = calm * self.wobble_amp * (TAU * t / self.wobble_period + self.phase).sin();
        let (jitter, orbit) = ((1.0 - moving) * self.jitter, TAU * t / 4.3 + self.phase);
        let (jx, jy) = (jitter * orbit.cos(), jitter * orbit.sin());
        let d = self.distance(t);
        View {
            centre: [
                self.start[0] + self.velocity[0] * d - self.velocity[1] * wobble / 2.0 + jx,
                self.start[1] + self.velocity[1] * d + wobble + jy,
            ],
            half: [width as f64 / 2.0, height as f64 / 2.0],
            ppu: self.scale * zoom,
            cos: roll.cos(),
            sin: roll.sin(),
        }
    }
}

/// How threads look: the water colour plus a grey offset (white nylon seen through green
/// water), or a fixed grey.
#[derive(Clone, Copy)]
enum Tone {
    Light(f64),
    Dark([f64; 3]),
}

struct Net {
    kind: MeshKind,
    pitch: f64,
    inv_pitch: f64,
    thread: f64,
    tone: Tone,
    wave_amp: f64,
    wave_freq: f64,
    wave_phase: [f64; 2],
    algae_seed: u64,
    algae_threshold: f64,
    algae_colour: [f64; 3],
    shade_seed: u64,
}

impl Net {
    fn new(rng: &mut Rng, mesh: Option<MeshKind>, style: NetStyle) -> Self {
        let kind = mesh.unwrap_or(if rng.chance(0.5) {
            MeshKind::Square
        } else {
            MeshKind::Diamond
        });
        let light = rng.chance(0.5);
        let (pitch, thread, tone) = match style {
            NetStyle::Dense => {
                let g = if light {
                    rng.range(145.0, 195.0)
                } else {
                    rng.range(18.0, 32.0)
                };
                let c = if light {
                    [g * 0.95, g, g * 0.95]
                } else {
                    [g * 0.7, g, g * 1.05]
                };
                (rng.range(15.0, 21.0), rng.range(2.2, 3.6), Tone::Dark(c))
            }
            NetStyle::Sparse => {
                let tone = if light {
                    Tone::Light(rng.range(55.0, 85.0))
                } else {
                    let g = rng.range(18.0, 32.0);
                    Tone::Dark([g * 0.7, g, g * 1.05])
                };
                (rng.range(20.0, 24.0), rng.range(1.4, 2.0), tone)
            }
        };
        Self {
            kind,
            pitch,
            inv_pitch: 1.0 / pitch,
            thread,
            tone,
            wave_amp: rng.range(0.3, 0.8),
            wave_freq: TAU / (pitch * rng.range(4.0, 7.0)),
            wave_phase: [rng.range(0.0, TAU), rng.range(0.0, TAU)],
            algae_seed: rng.next(),
            algae_threshold: rng.range(0.55, 0.65),
            algae_colour: [
                rng.range(60.0, 90.0),
                rng.range(105.0, 135.0),
                rng.range(30.0, 55.0),
            ],
            shade_seed: rng.next(),
        }
    }

    /// Thread coverage of the pixel whose centre is net point `p`, and the thread colour there.
    #[inline]
    fn sample(&self, p: [f64; 2], ppu: f64, water: [f64; 3]) -> (f64, [f64; 3]) {
        let (a, b) = match self.kind {
            MeshKind::Square => (p[0], p[1]),
            MeshKind::Diamond => ((p[0] + p[1]) * FRAC_1_SQRT_2, (p[0] - p[1]) * FRAC_1_SQRT_2),
        };
        let line = |c: f64| {
            let r = c * self.inv_pitch;
            let f = r - floor_fast(r);
            f.min(1.0 - f) * self.pitch
        };
        let da = line(a - self.wave_amp * sin_fast(b * self.wave_freq + self.wave_phase[0]));
        let db = line(b - self.wave_amp * sin_fast(a * self.wave_freq + self.wave_phase[1]));
        // Knots: discs 1.5 threads across where the threads cross.
        let knot = 0.75 * self.thread * ppu;
        let widest = knot.max((self.thread + ALGAE) * 0.5 * ppu);
        if da.min(db) * ppu >= widest + 0.5 {
            return (0.0, [0.0; 3]);
        }
        // Algae thicken the threads where a two-octave noise field is high.
        let (coarse, fine) = (self.inv_pitch / 3.0, self.inv_pitch / 0.8);
        let n = 0.65 * value_noise(self.algae_seed, a * coarse, b * coarse)
            + 0.35 * value_noise(self.algae_seed ^ 1, a * fine, b * fine);
        let algae = smoothstep(self.algae_threshold, self.algae_threshold + 0.12, n);
        let half = (self.thread + ALGAE * algae) * 0.5 * ppu;
        let cov = band_coverage(half, da.min(db) * ppu)
            .max(band_coverage(knot, (da * da + db * db).sqrt() * ppu));
        if cov == 0.0 {
            return (0.0, [0.0; 3]);
        }
        let shade = 0.9 + 0.2 * value_noise(self.shade_seed, a / 37.0, b / 37.0);
        let base = match self.tone {
            Tone::Light(o) => [
                water[0] + 0.9 * o * shade,
                water[1] + o * shade,
                water[2] + o * shade,
            ],
            Tone::Dark(c) => [c[0] * shade, c[1] * shade, c[2] * shade],
        };
        (cov, lerp3(base, self.algae_colour, algae))
    }
}

/// Open water: a smooth gradient in image coordinates with a slow brightness drift.
struct Water {
    top: [f64; 3],
    bottom: [f64; 3],
    tilt: f64,
    drift_amp: f64,
    drift_period: f64,
    drift_phase: f64,
}

impl Water {
    fn new(rng: &mut Rng) -> Self {
        let k = rng.range(0.85, 1.15);
        let top = [
            34.0 * k,
            rng.range(95.0, 115.0) * k,
            rng.range(115.0, 135.0) * k,
        ];
        let dim = rng.range(0.75, 0.85);
        Self {
            top,
            bottom: [top[0] * dim * 0.9, top[1] * dim, top[2] * dim],
            tilt: rng.range(-0.12, 0.12),
            drift_amp: rng.range(0.02, 0.04),
            drift_period: rng.range(200.0, 400.0),
            drift_phase: rng.range(0.0, TAU),
        }
    }

    fn drift(&self, t: f64) -> f64 {
        1.0 + self.drift_amp * (TAU * t / self.drift_period + self.drift_phase).sin()
    }
}

/// A thick twisted rope fixed to the net: an infinite band in net coordinates.
struct Rope {
    point: [f64; 2],
    dir: [f64; 2],
    half: f64,
    colour: [f64; 3],
    twist: f64,
}

impl Rope {
    /// Signed distance of net point `p` from the rope's axis.
    fn offset(&self, p: [f64; 2]) -> f64 {
        (p[0] - self.point[0]) * -self.dir[1] + (p[1] - self.point[1]) * self.dir[0]
    }

    #[inline]
    fn sample(&self, p: [f64; 2], ppu: f64) -> (f64, [f64; 3]) {
        let d = self.offset(p);
        let cov = band_coverage(self.half * ppu, d.abs() * ppu);
        if cov == 0.0 {
            return (0.0, [0.0; 3]);
        }
        let along = (p[0] - self.point[0]) * self.dir[0] + (p[1] - self.point[1]) * self.dir[1];
        let strand = 0.82 + 0.18 * sin_fast(TAU * (along + 0.8 * d) / self.twist);
        let round = 1.0 - 0.35 * (d / self.half).powi(2).min(1.0);
        let k = strand * round;
        (
            cov,
            [self.colour[0] * k, self.colour[1] * k, self.colour[2] * k],
        )
    }
}

struct Tear {
    info: TearInfo,
    poly: Vec<[f64; 2]>,
}

impl Tear {
    fn new(rng: &mut Rng, kind: TearKind, centre: [f64; 2], placed_at_frame: usize) -> Self {
        let local: Vec<[f64; 2]> = match kind {
            TearKind::Hole => {
                let r0 = rng.range(28.0, 42.0);
                let ph: Vec<f64> = (0..3).map(|_| rng.range(0.0, TAU)).collect();
                (0..48)
                    .map(|i| {
                        let a = TAU * i as f64 / 48.0;
                        let r = r0
                            * (1.0
                                + 0.16 * (2.0 * a + ph[0]).sin()
                                + 0.09 * (3.0 * a + ph[1]).sin()
                                + 0.05 * (5.0 * a + ph[2]).sin());
                        [r * a.cos(), r * a.sin()]
                    })
                    .collect()
            }
            TearKind::LTear => {
                let (l1, l2, w) = (
                    rng.range(80.0, 120.0),
                    rng.range(70.0, 110.0),
                    rng.range(38.0, 48.0),
                );
                let l = [[0.0, 0.0], [l1, 0.0], [l1, w], [w, w], [w, l2], [0.0, l2]];
                let (cx, cy) = (l1 / 3.0, l2 / 3.0);
                let a = rng.range(0.0, TAU);
                let (c, s) = (a.cos(), a.sin());
                l.iter()
                    .map(|&[x, y]| [c * (x - cx) - s * (y - cy), s * (x - cx) + c * (y - cy)])
                    .collect()
            }
            TearKind::Vertical => {
                let (h, w) = (rng.range(110.0, 150.0), rng.range(44.0, 56.0));
                let side = |t: f64| w / 2.0 * (PI * t).sin().powf(0.6);
                let n = 24;
                let right = (0..=n).map(|i| {
                    let t = i as f64 / n as f64;
                    [side(t), h * (t - 0.5)]
                });
                let left = (1..n).rev().map(|i| {
                    let t = i as f64 / n as f64;
                    [-side(t), h * (t - 0.5)]
                });
                right.chain(left).collect()
            }
        };
        let poly = roughen(rng, &local)
            .into_iter()
            .map(|[x, y]| [x + centre[0], y + centre[1]])
            .collect::<Vec<_>>();
        let mut bbox = [
            f64::INFINITY,
            f64::INFINITY,
            f64::NEG_INFINITY,
            f64::NEG_INFINITY,
        ];
        for &[x, y] in &poly {
            bbox = [
                bbox[0].min(x),
                bbox[1].min(y),
                bbox[2].max(x),
                bbox[3].max(y),
            ];
        }
        Tear {
            info: TearInfo {
                kind,
                centre,
                bbox,
                placed_at_frame,
            },
            poly,
        }
    }

    /// Sets the pixels of `mask` whose centres lie inside the polygon seen through `view`
    /// (even-odd rule, one scanline per row).
    fn rasterise(&self, view: &View, mask: &mut BitMask) {
        let img: Vec<[f64; 2]> = self.poly.iter().map(|&p| view.to_image(p)).collect();
        let (lo, hi) = img
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), p| {
                (lo.min(p[1]), hi.max(p[1]))
            });
        let rows =
            lo.ceil().max(0.0) as usize..(hi.floor() + 1.0).clamp(0.0, mask.height as f64) as usize;
        let mut xs = Vec::new();
        for y in rows {
            let yf = y as f64;
            xs.clear();
            for (i, &[xi, yi]) in img.iter().enumerate() {
                let [xj, yj] = img[(i + img.len() - 1) % img.len()];
                if (yi > yf) != (yj > yf) {
                    xs.push(xi + (yf - yi) * (xj - xi) / (yj - yi));
                }
            }
            xs.sort_by(f64::total_cmp);
            // Pixel x is inside iff an odd number of crossings lie right of it.
            for pair in xs.chunks_exact(2) {
                let from = pair[0].ceil().max(0.0) as usize;
                let to = pair[1].ceil().clamp(0.0, mask.width as f64) as usize;
                for x in from..to {
                    mask.set(x, y, true);
                }
            }
        }
    }

    /// Even-odd point-in-polygon test in net coordinates, the reference for `rasterise`.
    #[cfg(test)]
    fn contains(&self, p: [f64; 2]) -> bool {
        let b = &self.info.bbox;
        if p[0] < b[0] || p[0] > b[2] || p[1] < b[1] || p[1] > b[3] {
            return false;
        }
        let mut inside = false;
        let mut j = self.poly.len() - 1;
        for i in 0..self.poly.len() {
            let ([xi, yi], [xj, yj]) = (self.poly[i], self.poly[j]);
            if (yi > p[1]) != (yj > p[1]) && p[0] < xi + (p[1] - yi) * (xj - xi) / (yj - yi) {
                inside = !inside;
            }
            j = i;
        }
        inside
    }

    /// Whether `bbox` grown by `margin` overlaps the other's.
    fn near(&self, other: &Tear, margin: f64) -> bool {
        let (a, b) = (&self.info.bbox, &other.info.bbox);
        a[0] - margin < b[2] && b[0] - margin < a[2] && a[1] - margin < b[3] && b[1] - margin < a[3]
    }
}

/// Ragged edges: splits polygon edges into ~6-unit pieces and jitters the new vertices.
fn roughen(rng: &mut Rng, poly: &[[f64; 2]]) -> Vec<[f64; 2]> {
    let mut out = Vec::new();
    for (i, &a) in poly.iter().enumerate() {
        let b = poly[(i + 1) % poly.len()];
        let (dx, dy) = (b[0] - a[0], b[1] - a[1]);
        let len = dx.hypot(dy);
        let pieces = (len / 6.0).ceil().max(1.0) as usize;
        for k in 0..pieces {
            let t = k as f64 / pieces as f64;
            let j = if k == 0 { 0.0 } else { rng.range(-1.5, 1.5) };
            out.push([a[0] + dx * t - dy / len * j, a[1] + dy * t + dx / len * j]);
        }
    }
    out
}

/// A fish in image coordinates, swimming straight across the frame.
struct Fish {
    enter: f64,
    start: [f64; 2],
    velocity: [f64; 2],
    a: f64,
    b: f64,
    colour: [f64; 3],
    flicker_amp: f64,
    flicker_period: f64,
    flicker_phase: f64,
}

/// A fish where it is in one frame.
struct FishPose {
    centre: [f64; 2],
    cos: f64,
    sin: f64,
    a: f64,
    b: f64,
    colour: [f64; 3],
    bbox: [f64; 4],
}

impl Fish {
    /// A fish entering the frame between frames `clean` and `frames`.
    fn new(
        rng: &mut Rng,
        clean: usize,
        frames: usize,
        width: usize,
        height: usize,
        scale: f64,
    ) -> Self {
        let dir = rng.sign();
        let speed = rng.range(5.0, 11.0) * scale;
        let a = rng.range(28.0, 48.0) * scale;
        let g = rng.range(100.0, 170.0);
        Self {
            enter: rng.range(clean as f64, frames.max(clean + 1) as f64),
            start: [
                if dir > 0.0 { -a } else { width as f64 + a },
                rng.range(0.15, 0.85) * height as f64,
            ],
            velocity: [dir * speed, rng.range(-1.0, 1.0) * scale],
            a,
            b: a * rng.range(0.28, 0.36),
            colour: [g * 0.88, g * 0.96, g],
            flicker_amp: rng.range(0.2, 0.35),
            flicker_period: rng.range(8.0, 20.0),
            flicker_phase: rng.range(0.0, TAU),
        }
    }

    fn pose(&self, t: f64) -> FishPose {
        let dt = t - self.enter;
        let centre = [
            self.start[0] + self.velocity[0] * dt,
            self.start[1] + self.velocity[1] * dt,
        ];
        let speed = self.velocity[0].hypot(self.velocity[1]);
        let k = 1.0 + self.flicker_amp * (TAU * t / self.flicker_period + self.flicker_phase).sin();
        FishPose {
            centre,
            cos: self.velocity[0] / speed,
            sin: self.velocity[1] / speed,
            a: self.a,
            b: self.b,
            colour: [self.colour[0] * k, self.colour[1] * k, self.colour[2] * k],
            bbox: [
                centre[0] - self.a,
                centre[1] - self.a,
                centre[0] + self.a,
                centre[1] + self.a,
            ],
        }
    }
}

impl FishPose {
    /// Coverage (soft edge of about 1.5 px) and colour (darker back, lighter belly) at a pixel.
    #[inline]
    fn sample(&self, x: f64, y: f64) -> (f64, [f64; 3]) {
        let (dx, dy) = (x + 0.5 - self.centre[0], y + 0.5 - self.centre[1]);
        let (lx, ly) = (
            self.cos * dx + self.sin * dy,
            -self.sin * dx + self.cos * dy,
        );
        let r = ((lx * lx) / (self.a * self.a) + (ly * ly) / (self.b * self.b)).sqrt();
        let cov = ((1.0 - r) * self.b / 1.5).clamp(0.0, 1.0);
        if cov == 0.0 {
            return (0.0, [0.0; 3]);
        }
        let k = 0.8 + 0.2 * (ly / self.b).clamp(-1.0, 1.0);
        (
            cov,
            [self.colour[0] * k, self.colour[1] * k, self.colour[2] * k],
        )
    }
}

// ---------------------------------------------------------------------------------------------
// The clip.

/// A deterministic synthetic clip: any frame can be rendered on its own.
pub struct SynthClip {
    params: SynthParams,
    camera: Camera,
    net: Net,
    water: Water,
    rope: Option<Rope>,
    tears: Vec<Tear>,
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

        // Tears: each where the camera looks at a moment in the middle of the clip, apart from
        // the others; kinds cycle from a seeded start so three tears show all three kinds.
        let mut rng = Rng::new(params.seed, 4);
        let first_kind = (rng.next() % 3) as usize;
        let mut tears: Vec<Tear> = Vec::new();
        for j in 0..params.tears {
            let kind = TEAR_KINDS[(first_kind + j) % 3];
            let mut tear = None;
            for _ in 0..100 {
                let t = (frames as f64
                    * (0.4 + 0.35 * (j as f64 + rng.unit()) / params.tears as f64))
                    .floor();
                let view = camera.view(t, w, h);
                let centre = view.to_net(
                    rng.range(0.3, 0.7) * w as f64,
                    rng.range(0.3, 0.7) * h as f64,
                );
                let candidate = Tear::new(&mut rng, kind, centre, t as usize);
                let clear = tears.iter().all(|o| !candidate.near(o, 2.0 * net.pitch));
                tear = Some(candidate);
                if clear {
                    break;
                }
            }
            tears.extend(tear);
        }

        // The rope: through a point the camera sees later in the clip, clear of every tear and
        // out of view while the camera settles.
        let mut rng = Rng::new(params.seed, 5);
        let clean = camera.clean_frames();
        let early: Vec<View> = (0..clean + 5 * (clean > 0) as usize)
            .step_by(5)
            .map(|t| camera.view(t as f64, w, h))
            .collect();
        let mut rope = None;
        for _ in 0..200 {
            let t = rng.range(0.4, 0.9) * frames as f64;
            let point = camera.view(t, w, h).to_net(
                rng.range(0.1, 0.9) * w as f64,
                rng.range(0.1, 0.9) * h as f64,
            );
            let angle = rng.range(0.0, PI);
            let candidate = Rope {
                point,
                dir: [angle.cos(), angle.sin()],
                half: rng.range(4.5, 7.0),
                colour: [
                    rng.range(95.0, 125.0),
                    rng.range(80.0, 100.0),
                    rng.range(50.0, 70.0),
                ],
                twist: rng.range(9.0, 14.0),
            };
            let margin = candidate.half + net.pitch;
            let misses = |corners: [[f64; 2]; 4]| {
                let d = corners.map(|c| candidate.offset(c));
                d.iter().all(|&x| x > margin) || d.iter().all(|&x| x < -margin)
            };
            let clear_of_tears = tears.iter().all(|tear| {
                let b = &tear.info.bbox;
                misses([[b[0], b[1]], [b[2], b[1]], [b[0], b[3]], [b[2], b[3]]])
            });
            let (wf, hf) = (w as f64, h as f64);
            let unseen_early = early.iter().all(|v| {
                misses([[0.0, 0.0], [wf, 0.0], [0.0, hf], [wf, hf]].map(|[x, y]| v.to_net(x, y)))
            });
            if clear_of_tears && unseen_early {
                rope = Some(candidate);
                break;
            }
        }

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

/// Writes `out/frames/NNNNNN.png` (RGB), `out/gt/NNNNNN.png` (8-bit grey, 255 = torn) and
/// `out/meta.json`. Every file is written under a temporary name in its folder and renamed, so
/// a reader never sees a half-written file. Numbered PNGs left in `frames/` or `gt/` by a longer
/// earlier clip are removed, so the folders always describe exactly this clip.
pub fn write_clip(params: &SynthParams, out: &Path) -> Result<()> {
    params.validate()?;
    let clip = SynthClip::new(params.clone());
    let (frames_dir, gt_dir) = (out.join("frames"), out.join("gt"));
    for dir in [&frames_dir, &gt_dir] {
        fs::create_dir_all(dir).map_err(|e| Error::io(format!("creating {}", dir.display()), e))?;
        remove_stale(dir, clip.len())?;
    }
    let (w, h) = (params.width as u32, params.height as u32);
    for i in 0..clip.len() {
        let (rgb, truth) = clip.frame(i);
        let name = format!("{i:06}.png");
        write_png(
            &frames_dir.join(&name),
            &rgb.data,
            w,
            h,
            image::ExtendedColorType::Rgb8,
        )?;
        write_png(
            &gt_dir.join(&name),
            &truth.to_luma(),
            w,
            h,
            image::ExtendedColorType::L8,
        )?;
    }
    let json = serde_json::to_vec_pretty(&clip.meta())
        .map_err(|e| Error::Output(format!("meta.json: {e}")))?;
    write_atomic(&out.join("meta.json"), |tmp| {
        fs::write(tmp, &json).map_err(|e| Error::io(format!("writing {}", tmp.display()), e))
    })
}

/// Removes `NNNNNN.png` files numbered `frames` or more.
fn remove_stale(dir: &Path, frames: usize) -> Result<()> {
    let entries =
        fs::read_dir(dir).map_err(|e| Error::io(format!("reading {}", dir.display()), e))?;
    for entry in entries {
        let path = entry
            .map_err(|e| Error::io(format!("reading {}", dir.display()), e))?
            .path();
        if crate::eval::frame_number(&path).is_some_and(|n| n >= frames as u64) {
            fs::remove_file(&path)
                .map_err(|e| Error::io(format!("removing {}", path.display()), e))?;
        }
    }
    Ok(())
}

fn write_png(
    path: &Path,
    data: &[u8],
    w: u32,
    h: u32,
    colour: image::ExtendedColorType,
) -> Result<()> {
    write_atomic(path, |tmp| {
        image::save_buffer_with_format(tmp, data, w, h, colour, image::ImageFormat::Png)
            .map_err(|e| Error::Output(format!("writing {}: {e}", tmp.display())))
    })
}

/// Runs `write` on `.NAME.tmp` next to `path`, then renames it to `path`.
fn write_atomic(path: &Path, write: impl FnOnce(&Path) -> Result<()>) -> Result<()> {
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy())
        .unwrap_or_default();
    let tmp = path.with_file_name(format!(".{name}.tmp"));
    write(&tmp)?;
    fs::rename(&tmp, path).map_err(|e| {
        Error::io(
            format!("renaming {} to {}", tmp.display(), path.display()),
            e,
        )
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn small(seed: u64, tears: usize) -> SynthParams {
        SynthParams {
            frames: 60,
            width: 200,
            height: 150,
            seed,
            tears,
            ..SynthParams::default()
        }
    }

    /// Whether a disc of radius `r` (METHOD.md's pinned disc) fits entirely inside `free`.
    fn disc_fits(free: &BitMask, r: usize) -> bool {
        let (w, h) = (free.width, free.height);
        // left[i] / right[i]: free pixels in a row ending / starting at pixel i.
        let (mut left, mut right) = (vec![0usize; w * h], vec![0usize; w * h]);
        for y in 0..h {
            for x in 0..w {
                if free.get(x, y) {
                    left[y * w + x] = 1 + if x > 0 { left[y * w + x - 1] } else { 0 };
                }
            }
            for x in (0..w).rev() {
                if free.get(x, y) {
                    right[y * w + x] = 1 + if x + 1 < w { right[y * w + x + 1] } else { 0 };
                }
            }
        }
        let half: Vec<usize> = (0..=r)
            .map(|d| ((r * r - d * d) as f64).sqrt() as usize)
            .collect();
        (r..h.saturating_sub(r)).any(|cy| {
            (0..w).any(|cx| {
                (0..=2 * r).all(|k| {
                    let i = (cy + k - r) * w + cx;
                    let hw = half[k.abs_diff(r)];
                    left[i] > hw && right[i] > hw
                })
            })
        })
    }

    #[test]
    fn fast_maths_match_std() {
        for i in -2000..2000 {
            let x = i as f64 * 0.7371;
            assert!((sin_fast(x) - x.sin()).abs() < 1e-7, "sin {x}");
            assert_eq!(floor_fast(x * 0.1), (x * 0.1).floor(), "floor {x}");
        }
    }

    #[test]
    fn rasterised_tears_match_the_polygons() {
        let clip = SynthClip::new(SynthParams {
            width: 320,
            height: 240,
            ..small(4, 3)
        });
        for tear in &clip.tears {
            let view = clip.camera.view(tear.info.placed_at_frame as f64, 320, 240);
            let mut mask = BitMask::new(320, 240);
            tear.rasterise(&view, &mut mask);
            assert!(mask.count() > 1000);
            let reference = BitMask::from_fn(320, 240, |x, y| {
                tear.contains(view.to_net(x as f64, y as f64))
            });
            let differ = (0..mask.words.len())
                .map(|i| (mask.words[i] ^ reference.words[i]).count_ones())
                .sum::<u32>();
            // Only pixel centres within rounding of an edge may disagree.
            assert!(differ <= 2, "{differ} pixels differ");
        }
    }

    #[test]
    fn disc_check_sees_the_disc() {
        // A free square of side 29 holds the radius-14 disc; side 28 does not.
        let square = |s: usize| {
            BitMask::from_fn(60, 50, |x, y| {
                (10..10 + s).contains(&x) && (5..5 + s).contains(&y)
            })
        };
        assert!(disc_fits(&square(29), 14));
        assert!(!disc_fits(&square(28), 14));
    }

    #[test]
    fn same_seed_same_clip_other_seed_other_clip() {
        let (a, b, c) = (
            SynthClip::new(small(7, 2)),
            SynthClip::new(small(7, 2)),
            SynthClip::new(small(8, 2)),
        );
        for i in [0, 13, 41] {
            assert_eq!(a.frame(i), b.frame(i));
            assert_ne!(a.frame(i).0, c.frame(i).0);
        }
        assert_eq!(a.meta(), b.meta());
    }

    #[test]
    fn frames_move_and_are_noisy_but_close() {
        let clip = SynthClip::new(small(3, 0));
        let (f0, f1) = (clip.frame(10).0, clip.frame(11).0);
        let changed = f0.data.iter().zip(&f1.data).filter(|(a, b)| a != b).count();
        assert!(
            changed > f0.data.len() / 2,
            "noise and motion change most samples"
        );
    }

    #[test]
    fn ground_truth_follows_the_tears() {
        for seed in 1..4 {
            let clip = SynthClip::new(SynthParams {
                fish: false,
                ..small(seed, 3)
            });
            let tears = clip.tears();
            assert_eq!(tears.len(), 3);
            let mut kinds: Vec<_> = tears.iter().map(|t| t.kind).collect();
            kinds.dedup();
            assert_eq!(kinds.len(), 3, "three tears show all kinds");
            for t in &tears {
                let gt = clip.frame(t.placed_at_frame).1;
                assert!(
                    gt.count() > 0,
                    "seed {seed}: {:?} visible when placed",
                    t.kind
                );
                // Clearly larger than the disc: it fits inside the visible torn area.
                assert!(
                    disc_fits(&gt, 14),
                    "seed {seed}: {:?} holds the disc",
                    t.kind
                );
                // Torn pixels are open water: nothing in front of them.
                let fg = clip.foreground(t.placed_at_frame);
                assert!((0..gt.words.len()).all(|i| gt.words[i] & fg.words[i] == 0));
            }
        }
        let intact = SynthClip::new(small(1, 0));
        assert!((0..intact.len())
            .step_by(5)
            .all(|i| intact.frame(i).1.count() == 0));
    }

    #[test]
    fn intact_mesh_openings_cannot_hold_the_disc() {
        let meshes = [MeshKind::Square, MeshKind::Diamond].into_iter().cycle();
        let styles = [NetStyle::Dense, NetStyle::Sparse];
        for ((seed, mesh), net) in (1..9).zip(meshes).zip(styles.into_iter().cycle().skip(1)) {
            let params = SynthParams {
                fish: false,
                mesh: Some(mesh),
                net,
                hover: net == NetStyle::Sparse,
                frames: 250,
                width: 320,
                height: 240,
                ..small(seed, 0)
            };
            let clip = SynthClip::new(params);
            // Frames spread over the zoom cycle, the strongest zoom included.
            let zoomed = (0..clip.len())
                .max_by(|&a, &b| {
                    clip.camera(a)
                        .pixels_per_unit
                        .total_cmp(&clip.camera(b).pixels_per_unit)
                })
                .unwrap();
            for i in [0, 60, 130, zoomed] {
                let what = format!("seed {seed} {mesh:?} {net:?} frame {i}");
                let fg = clip.foreground(i);
                let share = fg.count() as f64 / (320.0 * 240.0);
                assert!(
                    (0.08..0.6).contains(&share),
                    "{what}: net covers {share:.2}"
                );
                assert!(
                    !disc_fits(&fg.not(), 14),
                    "{what}: an opening holds the disc"
                );
                // With a margin: a disc of radius 13 (27 px across) does not fit either.
                assert!(!disc_fits(&fg.not(), 13), "{what}: no margin");
            }
        }
    }

    #[test]
    fn duplicates_repeat_exactly_at_the_rate_asked() {
        let none = SynthClip::new(SynthParams {
            frames: 500,
            ..small(5, 1)
        });
        assert!(none.duplicates().is_empty());
        let many = SynthClip::new(SynthParams {
            frames: 4000,
            dup_rate: 0.25,
            ..small(5, 1)
        });
        let n = many.duplicates().len() as f64;
        // Bernoulli(0.25) over 3999 frames: mean 1000, sd ≈ 27.
        assert!((n - 999.75).abs() < 140.0, "{n} duplicates");
        let clip = SynthClip::new(SynthParams {
            dup_rate: 0.3,
            ..small(5, 1)
        });
        let dups = clip.duplicates();
        assert!(!dups.is_empty() && !dups.contains(&0));
        for i in 1..clip.len() {
            let same = clip.frame(i) == clip.frame(i - 1);
            assert_eq!(same, dups.contains(&i), "frame {i}");
        }
        // Duplicates do not disturb the scene: other frames equal the clip without them.
        let plain = SynthClip::new(small(5, 1));
        let shown = (1..clip.len())
            .find(|i| !dups.contains(i) && dups.contains(&(i - 1)))
            .unwrap();
        assert_eq!(clip.frame(shown), plain.frame(shown));
    }

    #[test]
    fn invalid_params_are_rejected() {
        assert!(SynthParams {
            width: 0,
            ..SynthParams::default()
        }
        .validate()
        .is_err());
        assert!(SynthParams {
            dup_rate: 1.0,
            ..SynthParams::default()
        }
        .validate()
        .is_err());
        assert!(SynthParams {
            scale: 0.0,
            ..SynthParams::default()
        }
        .validate()
        .is_err());
        assert!(SynthParams::default().validate().is_ok());
    }

    #[test]
    fn write_clip_writes_frames_truth_and_meta() {
        let out = std::env::temp_dir().join(format!("nettear-synth-{}", std::process::id()));
        let _ = fs::remove_dir_all(&out);
        let params = SynthParams {
            frames: 4,
            width: 48,
            height: 32,
            dup_rate: 0.5,
            ..SynthParams::default()
        };
        // A stale frame from a longer clip is removed.
        fs::create_dir_all(out.join("gt")).unwrap();
        fs::write(out.join("gt/000009.png"), b"old").unwrap();
        write_clip(&params, &out).unwrap();
        let clip = SynthClip::new(params);
        for i in 0..4 {
            let (rgb, gt) = clip.frame(i);
            let img = image::open(out.join(format!("frames/{i:06}.png"))).unwrap();
            assert_eq!(img.as_rgb8().unwrap().as_raw(), &rgb.data);
            let mask = image::open(out.join(format!("gt/{i:06}.png"))).unwrap();
            assert_eq!(mask.as_luma8().unwrap().as_raw(), &gt.to_luma());
        }
        let mut names: Vec<_> = fs::read_dir(out.join("gt"))
            .unwrap()
            .map(|e| e.unwrap().file_name())
            .collect();
        names.sort();
        assert_eq!(
            names,
            ["000000.png", "000001.png", "000002.png", "000003.png"]
        );
        let meta: serde_json::Value =
            serde_json::from_slice(&fs::read(out.join("meta.json")).unwrap()).unwrap();
        assert_eq!(meta["tear_count"], 2);
        assert_eq!(meta["params"]["frames"], 4);
        assert_eq!(meta["duplicates"], serde_json::json!(clip.duplicates()));
        assert_eq!(meta["camera"].as_array().unwrap().len(), 4);
        fs::remove_dir_all(&out).unwrap();
    }
}
