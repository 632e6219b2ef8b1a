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
//!
//! One module per scene part: `rng` (random streams, noise and the fast maths of the
//! per-pixel loops), `camera`, `net`, `water`, `rope`, `tear`, `fish`; `clip` puts them
//! together and renders a frame, `write` writes a clip to disk.

mod camera;
mod clip;
mod fish;
mod net;
mod rng;
mod rope;
mod tear;
mod water;
mod write;

#[cfg(test)]
mod tests;

use serde::{Deserialize, Serialize};

use crate::error::{Error, Result};

pub use clip::SynthClip;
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
    /// True displacement of the net per output frame at the image centre, image pixels
    /// ([`SynthClip::true_motion`]): a net point at (x, y) in frame k − 1 is at
    /// (x + dx, y + dy) in frame k; frame 0 = [0, 0].
    pub motion: Vec<[f64; 2]>,
    pub ground_truth: &'static str,
}

const GROUND_TRUTH: &str = "255 = pixel centre inside a tear polygon (threads missing) and not \
                            covered by a fish or the rope in front";
