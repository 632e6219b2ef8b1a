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
//!   plain **fish** of changing brightness swim across the frame in front of everything (when
//!   [`SynthParams::fish`]), and mild sensor **noise** is added per frame;
//! * with probability [`SynthParams::dup_rate`] an output frame repeats the previous output
//!   frame exactly (a capture error, METHOD.md step 11); its ground truth repeats too.
//!
//! **Failure cases** for the steps beyond the thesis (net motion, confirmation, sites), each a
//! knob of [`SynthParams`] (serde-defaulted, so older parameter files still parse) and
//! together the named scenes of [`SCENES`] (`nettear synth OUT --scene NAME`):
//!
//! * [`SynthParams::pan_speed`]: the camera's cruise speed in pixels per frame at 640 px wide,
//!   scaled with the width (`fast-pan`: 40; `tears-pass`: 8 over 160 frames, so the tears
//!   enter and leave the view);
//! * [`SynthParams::fish_look`]: [`FishLook::Smooth`] bodies of one colour (no LSPD or SD
//!   edges inside: their interior is a "hole" in the foreground) or [`FishLook::Textured`]
//!   ones (dark back, light belly, scales, glints); [`SynthParams::fish_motion`]: fish that
//!   swim relative to the net at [`SynthParams::fish_speed`] (0.5–3) × the pan speed,
//!   against, across or with the net's motion in the image (against at 1× stands still in
//!   the image while the net moves behind it); [`SynthParams::fish_count`];
//!   [`SynthParams::fish_over_tear`]: the first fish crosses the first tear while the camera
//!   is aimed at it (`fish-over-tear`); `many-fish`: fifteen fish and no tear;
//! * [`SynthParams::flicker`]: the light of the whole frame changes by up to ± the amount from
//!   one frame to the next (`flicker`: 25 %);
//! * `hover-pan`: the hover that turns into a pan ([`SynthParams::hover`], sparse net);
//!   `dense-pan`: the dense net panned from the first frame;
//! * for the adaptive steps (issues "Beyond the thesis, 2" and the assessable area):
//!   [`SynthParams::approach`], the image scale growing (`approach`: 2.5×) or shrinking
//!   (`recede`: 0.4×) evenly over the clip; [`SynthParams::plates`], [`SynthParams::buoys`]
//!   and [`SynthParams::tether`], smooth objects fixed to the net beside the tears
//!   (`attached`, `attached-intact`); [`SynthParams::net_edge`], a pass that crosses the net's
//!   edge into open water (`net-edge`); [`SynthParams::defocus`], a blur growing over the clip
//!   (`defocus`: 8 px); [`SynthParams::oblique`], the net wall at an angle, the pitch halving
//!   across the frame and the far side fading into blur and dark water (`oblique`);
//!   [`SynthParams::roll_rate`], the ROV rocking about its view axis at up to ±1° a frame
//!   (`rolling`: the net motion's roll tolerance).
//!
//! **Real-texture mode** ([`SynthParams::texture`], `--texture PATH`): a photograph of a real
//! net replaces the rendered net and water; see the `texture` module. The camera, tears,
//! rope, fish, objects, flicker, noise, ground truth and true motion are as above; the
//! defocus blur applies to the rendered net only (the photograph is as sharp as it is).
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
//! missing) on the net (not past its edge) and where open water is actually visible, i.e. not
//! covered (coverage ≥ ½) by a fish, the rope or an object fixed to the net in front. A fish passing in front of a hole hides it; the detector should not be
//! asked to see through it.
//!
//! **`meta.json`** ([`ClipMeta`]) records the parameters, the camera pose, the true motion
//! of the net ([`SynthClip::true_motion`]) and the true mesh pitch in pixels at the image
//! centre per frame, each tear with the runs of frames in which it is in view and wholly in
//! view, each fish with its look, motion, velocity and frames in view, the objects fixed to
//! the net and the net's edge.
//!
//! Everything is a pure function of the parameters: [`SynthClip::frame`] renders any frame
//! without rendering the ones before it, with a private splitmix64 generator and one derived
//! stream per scene part (so, for one seed, changing `tears`, `fish` or `dup_rate` keeps the
//! net, camera and water the same).
//!
//! One module per scene part: `rng` (random streams, noise and the fast maths of the
//! per-pixel loops), `camera`, `net`, `texture`, `water`, `rope`, `tear`, `fish`; `clip` puts
//! them together and renders a frame, `scene` names the scenes, `write` writes a clip to disk.

mod attach;
mod camera;
mod clip;
mod fish;
mod net;
mod rng;
mod rope;
mod scene;
mod tear;
mod texture;
mod water;
mod write;

#[cfg(test)]
mod tests;

use std::path::PathBuf;

use serde::{Deserialize, Serialize};

use crate::error::{Error, Result};

pub use attach::{AttachmentInfo, AttachmentKind};
pub use clip::{shows, SynthClip};
pub use scene::{scene, SCENES};
pub use write::write_clip;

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

/// How a fish looks.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum FishLook {
    /// One tone, a little darker on the back, brightness changing over time.
    #[default]
    Plain,
    /// One uniform colour, no shading or texture: no edges inside the body for LSPD or SD.
    Smooth,
    /// A dark back, a light belly, a scale pattern and moving specular glints.
    Textured,
    /// Each fish smooth or textured, from the seed.
    Mixed,
}

/// How fish move.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum FishMotion {
    /// Straight across the frame in image coordinates at 5–11 px per frame × scale, whatever
    /// the camera does.
    #[default]
    Free,
    /// Relative to the net, against the net's motion in the image (at 1× the pan speed such
    /// a fish stands still in the image while the net pans behind it).
    Against,
    /// Relative to the net, perpendicular to its motion in the image.
    Across,
    /// Relative to the net, in the direction the net moves in the image, overtaking it.
    With,
    /// Each fish against, across or with the net, from the seed.
    Mixed,
}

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
    /// Cruise speed of the camera in image pixels per frame for a 640 px wide frame (scaled
    /// with the width; the direction stays seeded); `None`: 1.5–2.5 net units per frame.
    pub pan_speed: Option<f64>,
    /// Number of fish (with [`SynthParams::fish`]); `None`: one per 40 frames.
    pub fish_count: Option<usize>,
    pub fish_look: FishLook,
    pub fish_motion: FishMotion,
    /// Speed of a fish relative to the net as a multiple of the pan speed, drawn per fish
    /// from `[lo, hi]` (for the net-relative [`FishMotion`]s).
    pub fish_speed: [f64; 2],
    /// The first fish swims across the first tear when the camera is aimed at it.
    pub fish_over_tear: bool,
    /// Global illumination flicker: each frame's light is scaled by up to 1 ± `flicker`
    /// (sunlight through waves, a lamp's strobe); 0 = steady.
    pub flicker: f64,
    /// Real-texture mode: an image of a real net (e.g. `shared/data/real-net/`) replaces the
    /// rendered net and water; `mesh` and `net` then only space the tears.
    pub texture: Option<PathBuf>,
    /// The camera approaches the net: the image scale (mesh, tears) grows by this factor over
    /// the clip, evenly per frame; below 1 it recedes; 1 = the usual slight zoom only.
    pub approach: f64,
    /// Smooth dark marker plates and round buoys fixed to the net beside the tears.
    pub plates: usize,
    pub buoys: usize,
    /// A tether cable fixed to the net, passing beside the first tear.
    pub tether: bool,
    /// The net ends along a line across the pan, which the image centre crosses at 80 % of
    /// the clip: past it only water (the pass crosses the net's edge).
    pub net_edge: bool,
    /// Defocus: the blur, in pixels, over which the net's edges spread by the last frame,
    /// growing evenly from sharp at the first.
    pub defocus: f64,
    /// The net wall seen at an angle: perspective, the mesh pitch at the right edge of the
    /// frame (1 − `oblique`) × the centre's (larger on the left), the far side fading into
    /// blur and dark water; 0 = facing the net.
    pub oblique: f64,
    /// The ROV rocks about its view axis: the roll swings with a 48-frame period at up to
    /// this many degrees per frame (a real ROV: about ±1); 0 = only the slight seeded roll.
    pub roll_rate: f64,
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
            pan_speed: None,
            fish_count: None,
            fish_look: FishLook::Plain,
            fish_motion: FishMotion::Free,
            fish_speed: [0.5, 3.0],
            fish_over_tear: false,
            flicker: 0.0,
            texture: None,
            approach: 1.0,
            plates: 0,
            buoys: 0,
            tether: false,
            net_edge: false,
            defocus: 0.0,
            oblique: 0.0,
            roll_rate: 0.0,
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
        if let Some(v) = self.pan_speed {
            if !(v.is_finite() && v > 0.0) {
                return bad(format!("pan_speed {v} is not a positive number"));
            }
        }
        let [lo, hi] = self.fish_speed;
        if !(lo.is_finite() && hi.is_finite() && 0.0 < lo && lo <= hi) {
            return bad(format!(
                "fish_speed [{lo}, {hi}] is not a range of positive numbers"
            ));
        }
        if self.fish_over_tear && self.fish_motion == FishMotion::Free {
            return bad(
                "fish_over_tear needs a net-relative fish_motion (against, across, with or mixed)"
                    .into(),
            );
        }
        if !(self.approach.is_finite() && (0.1..=10.0).contains(&self.approach)) {
            return bad(format!("approach {} is not in [0.1, 10]", self.approach));
        }
        if !(self.defocus.is_finite() && (0.0..=50.0).contains(&self.defocus)) {
            return bad(format!("defocus {} is not in [0, 50] pixels", self.defocus));
        }
        if !(0.0..0.9).contains(&self.oblique) {
            return bad(format!("oblique {} is not in [0, 0.9)", self.oblique));
        }
        if !(self.roll_rate.is_finite() && (0.0..=10.0).contains(&self.roll_rate)) {
            return bad(format!(
                "roll_rate {} is not in [0, 10] degrees per frame",
                self.roll_rate
            ));
        }
        if !(0.0..1.0).contains(&self.flicker) {
            return bad(format!("flicker {} is not in [0, 1)", self.flicker));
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
    /// Output frames in which part of the tear is in view, as inclusive `[first, last]` runs
    /// (a fish in front may still hide it: the ground truth says what is visible).
    pub visible: Vec<[usize; 2]>,
    /// Output frames in which the whole tear is in view, as inclusive runs.
    pub in_full_view: Vec<[usize; 2]>,
}

/// The real net image of a real-texture clip (one texel per net unit).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct TextureInfo {
    /// Width and height, texels.
    pub size: [usize; 2],
    /// Mean colour of the image, and of the water estimated behind the net.
    pub mean: [f64; 3],
    pub water: [f64; 3],
}

/// One fish of a clip.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct FishInfo {
    pub look: FishLook,
    /// [`FishMotion::Free`], or against, across or with the net.
    pub motion: FishMotion,
    /// Velocity, pixels per frame: in the image for [`FishMotion::Free`], relative to the
    /// net (at zoom 1, net axes) otherwise.
    pub velocity: [f64; 2],
    /// Speed relative to the net as a multiple of the pan speed (net-relative motions only).
    pub speed_vs_pan: Option<f64>,
    /// Length of the body, pixels.
    pub length: f64,
    /// Output frames in which part of the fish is in view, as inclusive runs.
    pub visible: Vec<[usize; 2]>,
    /// The tear it swims across (index into `tears`), with [`SynthParams::fish_over_tear`].
    pub over_tear: Option<usize>,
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
    /// The rendered net's mesh; `None` in real-texture mode.
    pub mesh: Option<MeshKind>,
    /// Mesh pitch and thread thickness, net units (`None` in real-texture mode).
    pub pitch: Option<f64>,
    pub thread: Option<f64>,
    /// Whether threads are brighter than the water (`None` in real-texture mode).
    pub bright_threads: Option<bool>,
    /// The real net image, in real-texture mode.
    pub texture: Option<TextureInfo>,
    pub tear_count: usize,
    pub tear_kinds: Vec<TearKind>,
    pub tears: Vec<TearInfo>,
    /// Output frame indices that repeat the previous frame.
    pub duplicates: Vec<usize>,
    pub fish_count: usize,
    pub fish: Vec<FishInfo>,
    /// Plates, buoys and the tether fixed to the net.
    pub attachments: Vec<AttachmentInfo>,
    /// `[u, v, nu, nv]`: a point of the net's edge and the normal pointing off the net.
    pub net_edge: Option<[f64; 4]>,
    /// Frames at the start until the camera cruises (0 without [`SynthParams::hover`]). The
    /// method may skip some of them as duplicates (METHOD.md step 11: they barely differ).
    pub settle_frames: usize,
    /// Camera pose per output frame (net coordinates of what is seen).
    pub camera: Vec<CameraPose>,
    /// True displacement of the net per output frame at the image centre, image pixels
    /// ([`SynthClip::true_motion`]): a net point at (x, y) in frame k − 1 is at
    /// (x + dx, y + dy) in frame k; frame 0 = [0, 0].
    pub motion: Vec<[f64; 2]>,
    /// True mesh pitch per output frame at the image centre, pixels (the distance between
    /// parallel threads); `None` in real-texture mode.
    pub mesh_pitch_px: Vec<Option<f64>>,
    pub ground_truth: &'static str,
}

const GROUND_TRUTH: &str =
    "255 = pixel centre inside a tear polygon (threads missing) on the net, \
                            not covered by a fish, the rope or an object fixed to the net in front";
