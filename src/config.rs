//! Every parameter of METHOD.md with its default, TOML (de)serialisation, `--set key=value`
//! overrides and validation.
//!
//! The defaults are METHOD.md's numbers, pinned choices included; nothing in the stages
//! hard-codes them. [`Config::validate`] rejects impossible values with a message naming the
//! field, and [`Config::documented_toml`] prints the defaults with a comment on each field
//! (`nettear params`).

use serde::{Deserialize, Serialize};

use crate::frame::PLANE_NAMES;

/// Largest disc radius accepted anywhere (keeps distances in a byte on the GPU).
pub const MAX_RADIUS: u32 = 127;
/// Largest smoothing window accepted.
pub const MAX_SMOOTHING_WINDOW: u32 = 255;
/// Largest binary median window accepted.
pub const MAX_MEDIAN_SIZE: u32 = 15;
/// Largest net motion search radius, pixels at 640 wide (a 3840-wide frame then searches
/// 240 px, 60 cells each way).
pub const MAX_MOTION_RADIUS: u32 = 40;

/// Longest autocorrelation lag of the mesh pitch, pixels.
pub const MAX_PITCH_LAG: u32 = 255;

/// Double direct thresholding magnitudes (METHOD.md step 5): set if `f <= -lower` or
/// `f >= upper`; a 0 switches that side off.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Ddt {
    pub lower: u32,
    pub upper: u32,
}

impl Ddt {
    pub const fn new(lower: u32, upper: u32) -> Self {
        Self { lower, upper }
    }
}

/// One DDT per plane, in channel order R, G, B, S, V.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PlaneThresholds {
    pub r: Ddt,
    pub g: Ddt,
    pub b: Ddt,
    pub s: Ddt,
    pub v: Ddt,
}

impl PlaneThresholds {
    /// `(lower, upper)` per plane, channel order.
    pub fn as_array(&self) -> [Ddt; 5] {
        [self.r, self.g, self.b, self.s, self.v]
    }

    const fn uniform(lower: u32, upper: u32) -> Self {
        let d = Ddt::new(lower, upper);
        Self {
            r: d,
            g: d,
            b: d,
            s: d,
            v: d,
        }
    }
}

/// Step 2: the pinned 3×3 integer Gaussian (σ = 3). Weights sum to 1024; out = (Σ w·I + 512) >> 10.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GaussConfig {
    pub corner: u32,
    pub edge: u32,
    pub centre: u32,
}

/// Step 3: local sharpness point detector.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LspdConfig {
    pub thresholds: PlaneThresholds,
    pub median_size: u32,
}

/// Step 4: single differencing.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SingleDifferenceConfig {
    pub thresholds: PlaneThresholds,
    /// Beyond the thesis: FG_k takes SD'_k, the difference against I_(k−1) moved by the
    /// measured net motion, instead of SD_k once every plane's T_c is in use
    /// (`cpu::net_difference`, `cpu::foreground`; needs `motion.enabled`). SD_k still serves
    /// the duplicate test, the indicators and the blocking filter.
    #[serde(default)]
    pub follow_net: bool,
}

/// Step 6: TMCSU temporal background.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TmcsuConfig {
    pub buffer_size: u32,
    pub sampling: u32,
    pub preservation: u32,
    pub close_previous_fg: u32,
    pub close_sd: u32,
    pub close_lspd: u32,
    pub close_blocking: u32,
    pub smoothing_window: u32,
    pub thresholds: PlaneThresholds,
    pub overshoot_limit_percent: u32,
    /// Overshoot exclusion also drops T_c while B_c is defined (≠ 0) for less than this % of
    /// the frame; 0 = never (the thesis, which subtracts B = 0 there and counts on the
    /// overshoot to drop a plane that is mostly undefined).
    #[serde(default)]
    pub min_defined_percent: u32,
}

/// Step 8: damage detection.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DamageConfig {
    pub median_size: u32,
    /// R, or `"auto"`: R from the mesh pitch per frame ([`DamageConfig::scale`]).
    pub radius: Radius,
    /// `"auto"`: R = radius_permille / 1000 · the smoothed mesh pitch (README, "Mesh-scale
    /// radius": 707 = 1/√2, the disc as wide as an intact opening's diagonal).
    #[serde(default = "default_radius_permille")]
    pub radius_permille: u32,
    /// `"auto"`: R in pixels while there is no confident mesh pitch (a smoothed confidence
    /// below `pitch.min_confidence`).
    #[serde(default = "default_radius_fallback")]
    pub radius_fallback: u32,
    /// A damage region counts when it covers at least this many mesh openings (pitch² px);
    /// 0 = every region (the thesis).
    #[serde(default)]
    pub min_area: u32,
    /// A damage region counts when it covers at least this many pixels while there is no
    /// confident mesh pitch (or `min_area` is 0); 0 = every region (the thesis).
    #[serde(default)]
    pub min_area_px: u32,
}

fn default_radius_permille() -> u32 {
    707
}

fn default_radius_fallback() -> u32 {
    14
}

/// The damage disc's radius (METHOD.md step 8): fixed pixels (the thesis: 14), or `"auto"`,
/// from the mesh pitch on every frame (beyond the thesis, its 6.2). TOML and `--set` take an
/// integer or the string `auto`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Radius {
    Fixed(u32),
    Auto,
}

impl Serialize for Radius {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        match self {
            Radius::Fixed(r) => s.serialize_u32(*r),
            Radius::Auto => s.serialize_str("auto"),
        }
    }
}

impl<'de> Deserialize<'de> for Radius {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct V;
        impl serde::de::Visitor<'_> for V {
            type Value = Radius;
            fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
                f.write_str("a radius in pixels or \"auto\"")
            }
            fn visit_u64<E: serde::de::Error>(self, v: u64) -> Result<Radius, E> {
                u32::try_from(v)
                    .map(Radius::Fixed)
                    .map_err(|_| E::custom(format!("radius {v} is too large")))
            }
            fn visit_i64<E: serde::de::Error>(self, v: i64) -> Result<Radius, E> {
                u64::try_from(v)
                    .map_err(|_| E::custom(format!("radius {v} is negative")))
                    .and_then(|v| self.visit_u64(v))
            }
            fn visit_str<E: serde::de::Error>(self, v: &str) -> Result<Radius, E> {
                match v {
                    "auto" => Ok(Radius::Auto),
                    _ => Err(E::custom(format!(
                        "radius {v:?}: expected pixels or \"auto\""
                    ))),
                }
            }
        }
        d.deserialize_any(V)
    }
}

impl std::fmt::Display for Radius {
    fn fmt(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
        match self {
            Radius::Fixed(r) => write!(f, "{r}"),
            Radius::Auto => f.write_str("auto"),
        }
    }
}

/// What the mesh pitch makes of the damage step on one frame ([`DamageConfig::scale`]).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct DamageScale {
    /// R this frame.
    pub radius: u32,
    /// R came from the mesh pitch (else it is the fixed radius or the fallback).
    pub auto: bool,
    /// Fewest pixels a damage region covers to count (0: every region).
    pub min_area_px: u64,
}

impl DamageConfig {
    /// The radius a fixed config uses, or the fallback of `"auto"` (what a frame without
    /// a confident pitch gets).
    pub fn fixed_radius(&self) -> u32 {
        match self.radius {
            Radius::Fixed(r) => r,
            Radius::Auto => self.radius_fallback,
        }
    }

    /// The largest radius any frame can get (sizes the device's distance planes).
    pub fn largest_radius(&self) -> u32 {
        match self.radius {
            Radius::Fixed(r) => r,
            Radius::Auto => MAX_RADIUS,
        }
    }

    /// R and the smallest region of a frame of `width`×`height` from the smoothed mesh
    /// pitch (1/16 px, 0 = none) and its confidence (permille): with `"auto"` and a pitch of
    /// at least `min_confidence` (`pitch.min_confidence`: a pitch trusted as a frame's is
    /// trusted here), R = radius_permille · pitch / 1000 rounded, at least
    /// 1 and at most what the frame can hold ((min(W, H) − 1)/2, and `MAX_RADIUS`); else
    /// the fixed radius or the fallback. `min_area` openings of pitch² px with such a
    /// pitch, else `min_area_px`. `shaders/morphology.wgsl`'s `auto_radius()` is the same.
    pub fn scale(
        &self,
        pitch16: u32,
        confidence: u32,
        min_confidence: u32,
        width: u32,
        height: u32,
    ) -> DamageScale {
        let confident = pitch16 > 0 && confidence >= min_confidence;
        let (radius, auto) = match self.radius {
            Radius::Auto if confident => {
                let r = (pitch16 * self.radius_permille + 8000) / 16000;
                let most = ((width.min(height).max(1) - 1) / 2).min(MAX_RADIUS);
                (r.clamp(1, most.max(1)), true)
            }
            _ => (self.fixed_radius(), false),
        };
        let min_area_px = if confident && self.min_area > 0 {
            (self.min_area as u64 * pitch16 as u64 * pitch16 as u64).div_ceil(256)
        } else {
            self.min_area_px as u64
        };
        DamageScale {
            radius,
            auto,
            min_area_px,
        }
    }

    fn validate(&self, pitch: &PitchConfig) -> Result<(), ConfigError> {
        if let Radius::Auto = self.radius {
            if !pitch.enabled {
                return Err(invalid(
                    "damage.radius",
                    self.radius,
                    "\"auto\" needs the mesh pitch (pitch.enabled = true)",
                ));
            }
        }
        let fixed = match self.radius {
            Radius::Fixed(r) => r,
            Radius::Auto => 0,
        };
        for (name, r) in [
            ("damage.radius", fixed),
            ("damage.radius_fallback", self.radius_fallback),
        ] {
            if r > MAX_RADIUS {
                return Err(invalid(
                    name,
                    r,
                    &format!("a disc radius is 0 to {MAX_RADIUS} pixels"),
                ));
            }
        }
        if self.radius_permille == 0 || self.radius_permille > 2000 {
            return Err(invalid(
                "damage.radius_permille",
                self.radius_permille,
                "R is 1 to 2000 permille of the mesh pitch",
            ));
        }
        if self.min_area > 1000 {
            return Err(invalid(
                "damage.min_area",
                self.min_area,
                "0 to 1000 mesh openings",
            ));
        }
        Ok(())
    }
}

/// Step 10: frame quality indicators.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct IndicatorConfig {
    pub running_mean_frames: u32,
}

/// Step 11: frame error correction.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FrameErrorConfig {
    pub duplicate_motion_percent: u32,
}

/// Beyond the thesis (issue 9, thesis 6.4): damage confirmed in net coordinates, and sites
/// ([`crate::cpu::evidence`], [`crate::sites`]). Defaults chosen on synthetic clips (README).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ConfirmConfig {
    /// Off: every output is the thesis's alone.
    pub enabled: bool,
    /// Accepted frames of evidence kept per pixel, 1 to 8.
    pub window: u32,
    /// Frames of the window with damage in a footprint before it can be confirmed.
    pub min_frames: u32,
    /// Largest drift of a footprint's centre across the net, tenths of a pixel per frame.
    pub max_drift_tenths: u32,
    /// Pixels of damage the drift is measured on, at least, in each of the two frames.
    pub min_pixels: u32,
    /// A confirmed footprint whose centre drifts faster than this (tenths of a pixel per
    /// frame, over at least half the window) is released; 0 = never.
    pub release_drift_tenths: u32,
    /// Pixels a newly confirmed footprint may lie beside a site's net box and still join it.
    pub site_margin: u32,
    /// Damage within this many px of the frame's edge is not judged (the thesis's morphology
    /// makes holes against the edge); a footprint reaching the edge is judged on the rest
    /// only while the net moves across the image faster than the drift allows.
    pub edge_margin: u32,
}

impl Default for ConfirmConfig {
    fn default() -> Self {
        Self {
            enabled: true,
            window: 8,
            min_frames: 3,
            max_drift_tenths: 10,
            min_pixels: 400,
            release_drift_tenths: 30,
            site_margin: 16,
            edge_margin: 16,
        }
    }
}

/// Beyond the thesis (issue 13): the assessable-area mask, where the net is resolvable
/// ([`crate::cpu::assessable`]); damage is confirmed only inside it. Off by default.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct AssessConfig {
    /// Off: no mask, every output as without this stage.
    pub enabled: bool,
    /// Radius of the tile window the net's evidence is summed over, in 16 px tiles, 1 to 4
    /// (taken from the mesh pitch instead once a pitch stage provides one).
    pub window: u32,
    /// LSPD pixels the window must hold, permille of its pixels.
    pub density_permille: u32,
    /// A tile is occupied when this permille of its pixels is LSPD.
    pub occupied_permille: u32,
    /// Occupied tiles the window must hold, % of its tiles.
    pub occupied_percent: u32,
    /// Largest hole with net on three or four sides that stays assessable, px across (0:
    /// none; at most 1024).
    pub max_hole: u32,
    /// With a measured mesh pitch p, holes up to this many pitches across stay assessable
    /// too, where that is more than `max_hole` (0: `max_hole` alone; at most 64; the reach
    /// is capped at 1024 px): tears grow with the mesh as the camera closes in.
    #[serde(default = "default_max_hole_pitches")]
    pub max_hole_pitches: u32,
    /// Overshoot exclusion (step 6) judges each T_c by the share of the assessable area it
    /// covers instead of the frame's (an empty area: the frame's): water beyond the net's
    /// edge or a blurred far side matches any background and dilutes the share of a plane
    /// whose background no longer describes the net (`cpu::assessable::inside_counts`).
    #[serde(default)]
    pub overshoot_inside: bool,
}

fn default_max_hole_pitches() -> u32 {
    14
}

impl Default for AssessConfig {
    fn default() -> Self {
        Self {
            enabled: false,
            window: 2,
            density_permille: 60,
            occupied_permille: 30,
            occupied_percent: 60,
            max_hole: 256,
            max_hole_pitches: default_max_hole_pitches(),
            overshoot_inside: false,
        }
    }
}

/// The appearance check (issue 10, part 3; `cpu::appearance`): damage whose colour is not
/// the water seen through the mesh around it gives no confirmation evidence.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct AppearanceConfig {
    /// Needs `confirm.enabled` (it gates the confirmation's evidence).
    pub enabled: bool,
    /// Largest difference of the mean R, G or B of the candidates from the water's, 0 to 255.
    pub tolerance: u32,
    /// Tiles each way the water around a tile is gathered from, 1 to `MAX_REACH`.
    pub reach: u32,
    /// Water pixels the reference needs, at least; fewer: no water seen, rejected.
    pub min_reference: u32,
}

impl Default for AppearanceConfig {
    fn default() -> Self {
        Self {
            enabled: false,
            tolerance: 24,
            reach: 2,
            min_reference: 64,
        }
    }
}

impl AssessConfig {
    fn validate(&self) -> Result<(), ConfigError> {
        use crate::cpu::assessable::{MAX_HOLE, MAX_HOLE_PITCHES, MAX_WINDOW};
        let checks = [
            ("assess.window", self.window, 1, MAX_WINDOW, "tiles"),
            (
                "assess.density_permille",
                self.density_permille,
                0,
                1000,
                "permille",
            ),
            (
                "assess.occupied_permille",
                self.occupied_permille,
                0,
                1000,
                "permille",
            ),
            (
                "assess.occupied_percent",
                self.occupied_percent,
                0,
                100,
                "%",
            ),
            ("assess.max_hole", self.max_hole, 0, MAX_HOLE, "px"),
            (
                "assess.max_hole_pitches",
                self.max_hole_pitches,
                0,
                MAX_HOLE_PITCHES,
                "mesh pitches",
            ),
        ];
        for (field, v, lo, hi, unit) in checks {
            if v < lo || v > hi {
                return Err(invalid(field, v, &format!("from {lo} to {hi} {unit}")));
            }
        }
        Ok(())
    }
}

/// Net motion between accepted frames (beyond the thesis, its 6.4; `cpu::net_motion`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MotionConfig {
    pub enabled: bool,
    pub search_radius: u32,
    pub pool_min: u32,
    pub tie_permille: u32,
    pub min_texture_permille: u32,
    pub min_confidence: u32,
    /// Also measure the net's rotation and scale change (roll, zoom) from two side windows,
    /// and carry the confirmation's evidence with them (`cpu::net_motion::similarity`).
    pub similarity: bool,
}

/// Mesh pitch per accepted frame (beyond the thesis, its 6.2; `cpu::mesh_pitch`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PitchConfig {
    pub enabled: bool,
    pub max_lag: u32,
    pub min_texture_permille: u32,
    pub min_confidence: u32,
    pub window: u32,
    /// While the net motion holds, a frame's pitch more than this % off the smoothed one is
    /// a stray and, like a frame without a confident pitch, not smoothed in (0: every frame
    /// counts), until `stray_frames` in a row, or `CHALLENGER_FRAMES` strays in a row more
    /// confident than the smoothing and close to each other (`cpu::mesh_pitch::smooth`).
    pub max_jump_percent: u32,
    pub stray_frames: u32,
    /// A second fine-scale mask for small pitches: the sign of the V plane's high-pass
    /// S = I − G⊗I, S ≤ −thread_sign or S ≥ thread_sign, whichever marks fewer pixels (the
    /// threads), the other sign where it is confident at a longer period; 0 = LSPD_k alone
    /// (`cpu::mesh_pitch`).
    #[serde(default = "default_thread_sign")]
    pub thread_sign: u32,
    /// The thread mask's pitch replaces LSPD_k's when LSPD_k's frame confidence is below this
    /// (permille) and the thread mask's is higher.
    #[serde(default = "default_thread_sign_below")]
    pub thread_sign_below: u32,
}

fn default_thread_sign() -> u32 {
    2
}

fn default_thread_sign_below() -> u32 {
    100
}

impl PitchConfig {
    /// Whether the thread mask is made and correlated.
    pub fn threads(&self) -> bool {
        self.enabled && self.thread_sign > 0
    }
}

impl Default for PitchConfig {
    fn default() -> Self {
        Self {
            enabled: false,
            max_lag: 192,
            min_texture_permille: 10,
            min_confidence: 30,
            window: 5,
            max_jump_percent: 25,
            stray_frames: 30,
            thread_sign: default_thread_sign(),
            thread_sign_below: default_thread_sign_below(),
        }
    }
}

/// Beyond the thesis (issue 10, thesis 6.4): the motion-aware TMCSU update and the reset of a
/// plane's background model after persistent overshoot ([`crate::cpu::tmcsu_update`]). Off by
/// default: the thesis's update exactly.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BackgroundConfig {
    /// On update frames, sample without the blocking filter when the net moved at least
    /// `unblock_motion_percent` of a mesh pitch since the last update frame.
    pub motion_aware: bool,
    /// The net's displacement over the sampling interval that unblocks, % of a mesh pitch.
    pub unblock_motion_percent: u32,
    /// The mesh pitch in pixels the threshold is measured in while no measured one is known
    /// (`pitch.enabled` off, or no confident pitch yet).
    pub fallback_pitch: u32,
    /// Reset B_c (and its samples) on the next update frame once T_c was dropped in this many
    /// consecutive accepted frames with a full buffer; 0 = never (the thesis).
    pub reset_after: u32,
    /// An update that samples unblocked (the net moving) takes the middle of the shortest half
    /// of the samples (the water's cluster) instead of their median
    /// ([`crate::cpu::tmcsu_update::shortest_half`]).
    pub shortest_half: bool,
}

/// Most samples `background.shortest_half` sorts (the shader's private array).
pub const SHORTEST_HALF_SAMPLES: u32 = 16;

impl Default for BackgroundConfig {
    fn default() -> Self {
        Self {
            motion_aware: false,
            unblock_motion_percent: 25,
            fallback_pitch: 18,
            reset_after: 0,
            shortest_half: false,
        }
    }
}

impl BackgroundConfig {
    /// Whether any of it is on (the device then keeps its state in the counts).
    pub fn enabled(&self) -> bool {
        self.motion_aware || self.reset_after > 0
    }

    /// The fallback mesh pitch the threshold is measured in, 1/16 px (the smoothed measured
    /// pitch takes its place while `pitch.enabled` has one).
    pub fn pitch16(&self) -> u32 {
        self.fallback_pitch * 16
    }

    /// The pitch the threshold is measured in, 1/16 px: `measured` (the smoothed mesh pitch,
    /// 0 while none) when there is one, else the fallback (the shader's `pitch16()`).
    pub fn threshold_pitch16(&self, measured: u32) -> u32 {
        if measured != 0 {
            measured
        } else {
            self.pitch16()
        }
    }
}

/// The whole method's configuration. `Config::default()` is METHOD.md.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Config {
    pub gauss: GaussConfig,
    pub lspd: LspdConfig,
    pub single_difference: SingleDifferenceConfig,
    pub tmcsu: TmcsuConfig,
    pub damage: DamageConfig,
    pub indicators: IndicatorConfig,
    pub frame_error: FrameErrorConfig,
    #[serde(default)]
    pub confirm: ConfirmConfig,
    pub motion: MotionConfig,
    #[serde(default)]
    pub pitch: PitchConfig,
    pub background: BackgroundConfig,
    #[serde(default)]
    pub assess: AssessConfig,
    pub appearance: AppearanceConfig,
}

impl Default for Config {
    fn default() -> Self {
        Self {
            gauss: GaussConfig {
                corner: 110,
                edge: 116,
                centre: 120,
            },
            lspd: LspdConfig {
                thresholds: PlaneThresholds::uniform(6, 6),
                median_size: 3,
            },
            single_difference: SingleDifferenceConfig {
                thresholds: PlaneThresholds {
                    r: Ddt::new(50, 10),
                    g: Ddt::new(45, 10),
                    b: Ddt::new(50, 10),
                    s: Ddt::new(12, 50),
                    v: Ddt::new(55, 12),
                },
                follow_net: false,
            },
            tmcsu: TmcsuConfig {
                buffer_size: 10,
                sampling: 5,
                preservation: 2,
                close_previous_fg: 0,
                close_sd: 3,
                close_lspd: 1,
                close_blocking: 3,
                smoothing_window: 31,
                thresholds: PlaneThresholds {
                    r: Ddt::new(30, 7),
                    g: Ddt::new(30, 10),
                    b: Ddt::new(30, 18),
                    s: Ddt::new(5, 35),
                    v: Ddt::new(30, 10),
                },
                overshoot_limit_percent: 70,
                min_defined_percent: 0,
            },
            damage: DamageConfig {
                median_size: 3,
                radius: Radius::Fixed(14),
                radius_permille: default_radius_permille(),
                radius_fallback: default_radius_fallback(),
                min_area: 0,
                min_area_px: 0,
            },
            indicators: IndicatorConfig {
                running_mean_frames: 50,
            },
            frame_error: FrameErrorConfig {
                duplicate_motion_percent: 1,
            },
            confirm: ConfirmConfig::default(),
            background: BackgroundConfig::default(),
            motion: MotionConfig {
                enabled: true,
                search_radius: 40,
                pool_min: 4,
                tie_permille: 20,
                min_texture_permille: 10,
                min_confidence: 200,
                similarity: true,
            },
            pitch: PitchConfig::default(),
            assess: AssessConfig::default(),
            appearance: AppearanceConfig::default(),
        }
    }
}

/// The named starting points of a configuration (`--preset NAME`, `nettear params --preset
/// NAME`): a config file and `--set` apply over them.
pub const PRESETS: &[(&str, &str)] = &[
    (
        "thesis",
        "METHOD.md exactly: the thesis's damage/ and nothing else decides (confirmation and the stages beyond the thesis off; the net motion is measured and reported only)",
    ),
    (
        "adaptive",
        "the stages beyond the thesis that adapt to the scene: mesh pitch and the disc radius from it, motion-aware background update (with w_b = 0 and T_S's upper threshold at 70), appearance check, assessable area, and the confirmation",
    ),
];

/// A configuration problem, naming the field.
#[derive(Debug, thiserror::Error)]
pub enum ConfigError {
    #[error("invalid config: {field} = {value}: {reason}")]
    Invalid {
        field: String,
        value: String,
        reason: String,
    },
    #[error("cannot parse config {origin}: {message}")]
    Parse { origin: String, message: String },
    #[error("cannot read config file {path}: {error}")]
    Io { path: String, error: std::io::Error },
}

fn invalid(field: &str, value: impl std::fmt::Display, reason: &str) -> ConfigError {
    ConfigError::Invalid {
        field: field.to_string(),
        value: value.to_string(),
        reason: reason.to_string(),
    }
}

impl Config {
    /// Parses TOML over the defaults (missing keys keep their defaults, unknown keys and
    /// values that are not non-negative integers are errors naming the key) and validates.
    pub fn from_toml_str(text: &str, origin: &str) -> Result<Self, ConfigError> {
        Config::default().with_toml_str(text, origin)
    }

    /// TOML laid over `self` (a preset), validated, as [`Config::from_toml_str`].
    pub fn with_toml_str(&self, text: &str, origin: &str) -> Result<Self, ConfigError> {
        let table: toml::Table = toml::from_str(text).map_err(|e| ConfigError::Parse {
            origin: origin.to_string(),
            message: e.to_string(),
        })?;
        self.merged(table)
    }

    /// Reads and validates a TOML config file.
    pub fn from_file(path: &std::path::Path) -> Result<Self, ConfigError> {
        Config::default().with_file(path)
    }

    /// A TOML config file laid over `self` (a preset), validated.
    pub fn with_file(&self, path: &std::path::Path) -> Result<Self, ConfigError> {
        let text = std::fs::read_to_string(path).map_err(|error| ConfigError::Io {
            path: path.display().to_string(),
            error,
        })?;
        self.with_toml_str(&text, &path.display().to_string())
    }

    /// The preset `name` ([`PRESETS`]).
    pub fn preset(name: &str) -> Result<Self, ConfigError> {
        let d = Config::default();
        match name {
            "thesis" => Ok(Config {
                confirm: ConfirmConfig {
                    enabled: false,
                    ..d.confirm
                },
                pitch: PitchConfig {
                    enabled: false,
                    ..d.pitch
                },
                ..d
            }),
            "adaptive" => Ok(Config {
                confirm: ConfirmConfig {
                    enabled: true,
                    ..d.confirm
                },
                pitch: PitchConfig {
                    enabled: true,
                    ..d.pitch
                },
                // The shortest half: the median of the moving samples leans to the threads
                // (README, "Background on a moving ROV").
                background: BackgroundConfig {
                    motion_aware: true,
                    shortest_half: true,
                    ..d.background
                },
                // The thesis's w_b = 2 copies of the old B hold back a background that comes
                // up while the net moves (README, "Background on a moving ROV").
                // T_S's upper side at 70, not 35: the median of the moving samples puts B̃_S
                // between the threads' S and the water's, and at 35 the water seen through
                // meshes and tears, 40-70 above it, was marked (README, same section).
                tmcsu: TmcsuConfig {
                    preservation: 0,
                    thresholds: PlaneThresholds {
                        s: Ddt::new(d.tmcsu.thresholds.s.lower, 70),
                        ..d.tmcsu.thresholds
                    },
                    // At 70 T_S no longer marks enough against an undefined B = 0 to be
                    // dropped in the warm-up, and it marked the water there.
                    min_defined_percent: 50,
                    ..d.tmcsu
                },
                appearance: AppearanceConfig {
                    enabled: true,
                    ..d.appearance
                },
                // Overshoot judged on the net: water beyond its edge matches any background
                // (README, "Assessable area and coverage").
                assess: AssessConfig {
                    enabled: true,
                    overshoot_inside: true,
                    ..d.assess
                },
                // R from the measured mesh pitch: the fixed R = 14 floods a net seen from
                // close up (README, "Mesh-scale radius").
                damage: DamageConfig {
                    radius: Radius::Auto,
                    ..d.damage
                },
                // SD against the previous frame moved with the net: on a fast pan SD_k covers
                // a tear's water (README, "SD in net coordinates").
                single_difference: SingleDifferenceConfig {
                    follow_net: true,
                    ..d.single_difference
                },
                ..d
            }),
            _ => {
                let names: Vec<&str> = PRESETS.iter().map(|(n, _)| *n).collect();
                Err(invalid(
                    "--preset",
                    name,
                    &format!("no such preset (one of: {})", names.join(", ")),
                ))
            }
        }
    }

    /// Applies `key=value` overrides (dotted keys as in the TOML file, e.g. `damage.radius=10`,
    /// `tmcsu.thresholds.r.lower=25`), then validates.
    pub fn with_overrides<S: AsRef<str>>(&self, sets: &[S]) -> Result<Self, ConfigError> {
        let mut table = toml::Table::new();
        for set in sets {
            let set = set.as_ref();
            let parse_error = || ConfigError::Parse {
                origin: format!("--set {set:?}"),
                message: "expected KEY=VALUE, e.g. damage.radius=10".into(),
            };
            let (key, value) = set.split_once('=').ok_or_else(parse_error)?;
            if key.trim().is_empty() || value.trim().is_empty() {
                return Err(parse_error());
            }
            let value = match value.trim() {
                "true" => toml::Value::Boolean(true),
                "false" => toml::Value::Boolean(false),
                // Anything else is a string, which only `"auto"` fields take (`merge`
                // names the field otherwise).
                v => v
                    .parse::<i64>()
                    .map_or_else(|_| toml::Value::String(v.into()), toml::Value::Integer),
            };
            let mut node = &mut table;
            let parts: Vec<&str> = key.trim().split('.').collect();
            for part in &parts[..parts.len() - 1] {
                node = node
                    .entry(part.to_string())
                    .or_insert_with(|| toml::Value::Table(toml::Table::new()))
                    .as_table_mut()
                    .ok_or_else(|| invalid(key.trim(), &value, "conflicting --set keys"))?;
            }
            node.insert(parts[parts.len() - 1].to_string(), value);
        }
        self.merged(table)
    }

    /// `self` with the values of `table` laid over it, validated.
    fn merged(&self, table: toml::Table) -> Result<Self, ConfigError> {
        let mut tree = toml::Value::try_from(self).expect("config serialises");
        merge(&mut tree, table, "")?;
        let cfg: Config = tree
            .try_into()
            .map_err(|e: toml::de::Error| ConfigError::Parse {
                origin: "config".into(),
                message: e.to_string(),
            })?;
        cfg.validate()?;
        Ok(cfg)
    }

    /// Checks every field; the error names the first offending one.
    pub fn validate(&self) -> Result<(), ConfigError> {
        let g = &self.gauss;
        if 4 * g.corner + 4 * g.edge + g.centre != 1024 {
            return Err(invalid(
                "gauss",
                format!("corner {}, edge {}, centre {}", g.corner, g.edge, g.centre),
                "4·corner + 4·edge + centre must be 1024 (the filter divides by 1024)",
            ));
        }
        let planes = [
            ("lspd.thresholds", &self.lspd.thresholds),
            (
                "single_difference.thresholds",
                &self.single_difference.thresholds,
            ),
            ("tmcsu.thresholds", &self.tmcsu.thresholds),
        ];
        for (name, t) in planes {
            for (plane, d) in PLANE_NAMES.iter().zip(t.as_array()) {
                for (side, v) in [("lower", d.lower), ("upper", d.upper)] {
                    if v > 255 {
                        return Err(invalid(
                            &format!("{name}.{plane}.{side}"),
                            v,
                            "a threshold is a magnitude from 0 (side off) to 255",
                        ));
                    }
                }
            }
        }
        for (name, v) in [
            ("lspd.median_size", self.lspd.median_size),
            ("damage.median_size", self.damage.median_size),
        ] {
            if v % 2 == 0 || v > MAX_MEDIAN_SIZE {
                return Err(invalid(
                    name,
                    v,
                    &format!("a median window must be odd, 1 to {MAX_MEDIAN_SIZE}"),
                ));
            }
        }
        let t = &self.tmcsu;
        if t.buffer_size == 0 || t.buffer_size > 64 {
            return Err(invalid(
                "tmcsu.buffer_size",
                t.buffer_size,
                "the buffer holds 1 to 64 samples",
            ));
        }
        if t.sampling == 0 {
            return Err(invalid(
                "tmcsu.sampling",
                t.sampling,
                "the sampling interval m must be at least 1 frame",
            ));
        }
        if t.preservation > 64 {
            return Err(invalid(
                "tmcsu.preservation",
                t.preservation,
                "at most 64 copies of the old background",
            ));
        }
        if t.smoothing_window.is_multiple_of(2) || t.smoothing_window > MAX_SMOOTHING_WINDOW {
            return Err(invalid(
                "tmcsu.smoothing_window",
                t.smoothing_window,
                &format!("the smoothing window must be odd, 1 to {MAX_SMOOTHING_WINDOW}"),
            ));
        }
        if t.overshoot_limit_percent > 100 {
            return Err(invalid(
                "tmcsu.overshoot_limit_percent",
                t.overshoot_limit_percent,
                "a percentage from 0 to 100",
            ));
        }
        if t.min_defined_percent > 100 {
            return Err(invalid(
                "tmcsu.min_defined_percent",
                t.min_defined_percent,
                "a percentage from 0 to 100",
            ));
        }
        for (name, r) in [
            ("tmcsu.close_previous_fg", t.close_previous_fg),
            ("tmcsu.close_sd", t.close_sd),
            ("tmcsu.close_lspd", t.close_lspd),
            ("tmcsu.close_blocking", t.close_blocking),
        ] {
            if r > MAX_RADIUS {
                return Err(invalid(
                    name,
                    r,
                    &format!("a disc radius is 0 to {MAX_RADIUS} pixels"),
                ));
            }
        }
        if self.indicators.running_mean_frames == 0 {
            return Err(invalid(
                "indicators.running_mean_frames",
                0,
                "the running mean needs at least 1 frame",
            ));
        }
        let m = &self.motion;
        if m.search_radius == 0 || m.search_radius > MAX_MOTION_RADIUS {
            return Err(invalid(
                "motion.search_radius",
                m.search_radius,
                &format!("the search radius is 1 to {MAX_MOTION_RADIUS} pixels at 640 wide"),
            ));
        }
        if m.pool_min == 0 || m.pool_min > 16 {
            return Err(invalid(
                "motion.pool_min",
                m.pool_min,
                "a 4x4 cell is set when 1 to 16 of its pixels are",
            ));
        }
        for (name, v) in [
            ("motion.tie_permille", m.tie_permille),
            ("motion.min_texture_permille", m.min_texture_permille),
            ("motion.min_confidence", m.min_confidence),
        ] {
            if v > 1000 {
                return Err(invalid(name, v, "a permille from 0 to 1000"));
            }
        }
        if self.frame_error.duplicate_motion_percent > 100 {
            return Err(invalid(
                "frame_error.duplicate_motion_percent",
                self.frame_error.duplicate_motion_percent,
                "a percentage from 0 (never skip) to 100",
            ));
        }
        self.damage.validate(&self.pitch)?;
        self.background.validate(&self.motion, &self.tmcsu)?;
        self.confirm.validate()?;
        self.pitch.validate()?;
        self.assess.validate()?;
        if self.assess.overshoot_inside && !self.assess.enabled {
            return Err(invalid(
                "assess.overshoot_inside",
                true,
                "needs assess.enabled = true: the share is taken of the assessable area",
            ));
        }
        if self.single_difference.follow_net && !self.motion.enabled {
            return Err(invalid(
                "single_difference.follow_net",
                true,
                "needs motion.enabled = true: SD is taken against the frame moved by the net motion",
            ));
        }
        self.validate_appearance()
    }

    fn validate_appearance(&self) -> Result<(), ConfigError> {
        use crate::cpu::appearance::{MAX_REACH, TILE};
        let a = &self.appearance;
        if a.enabled && !self.confirm.enabled {
            return Err(invalid(
                "appearance.enabled",
                a.enabled,
                "needs confirm.enabled = true: the check gates the confirmation's evidence",
            ));
        }
        if a.tolerance > 255 {
            return Err(invalid(
                "appearance.tolerance",
                a.tolerance,
                "a difference of 8-bit means, 0 to 255",
            ));
        }
        if a.reach == 0 || a.reach > MAX_REACH {
            return Err(invalid(
                "appearance.reach",
                a.reach,
                &format!("1 to {MAX_REACH} tiles of {TILE} px each way"),
            ));
        }
        let most = (2 * a.reach + 1).pow(2) * (TILE * TILE) as u32;
        if a.min_reference == 0 || a.min_reference > most {
            return Err(invalid(
                "appearance.min_reference",
                a.min_reference,
                &format!(
                    "cannot be met: 1 to {most} pixels (the tiles within appearance.reach = {})",
                    a.reach
                ),
            ));
        }
        Ok(())
    }

    /// This config as TOML, with a comment on each field saying what it is and where in
    /// METHOD.md it comes from.
    pub fn documented_toml(&self) -> String {
        let body = toml::to_string(self).expect("config serialises");
        let mut out = String::from(
            "# nettear configuration. Every value is METHOD.md's default unless changed.\n\
             # Missing keys take their defaults; unknown keys are errors.\n\
             # DDT thresholds are magnitudes: set where f <= -lower or f >= upper; 0 turns a side off.\n",
        );
        let mut section = String::new();
        for line in body.lines() {
            if let Some(name) = line.strip_prefix('[').and_then(|l| l.strip_suffix(']')) {
                section = name.to_string();
                if let Some(doc) = section_doc(&section) {
                    out.push('\n');
                    out.push_str(&format!("# {doc}\n"));
                }
            } else if let Some((key, _)) = line.split_once(" = ") {
                if let Some(doc) = field_doc(&section, key.trim()) {
                    out.push_str(&format!("# {doc}\n"));
                }
            }
            out.push_str(line);
            out.push('\n');
        }
        out
    }
}

impl ConfirmConfig {
    /// Refuses a rule that cannot confirm anything, naming the field.
    fn validate(&self) -> Result<(), ConfigError> {
        use crate::cpu::evidence::MAX_WINDOW;
        if self.window < 2 || self.window > MAX_WINDOW {
            return Err(invalid(
                "confirm.window",
                self.window,
                &format!("cannot be met: a drift needs 2 to {MAX_WINDOW} frames of evidence"),
            ));
        }
        if self.min_frames < 2 || self.min_frames > self.window {
            return Err(invalid(
                "confirm.min_frames",
                self.min_frames,
                &format!(
                    "cannot be met: 2 (a drift needs two frames) to confirm.window = {}",
                    self.window
                ),
            ));
        }
        Ok(())
    }
}

impl PitchConfig {
    fn validate(&self) -> Result<(), ConfigError> {
        use crate::cpu::mesh_pitch::{MAX_WINDOW, MIN_LAG};
        if self.max_lag < MIN_LAG + 1 || self.max_lag > MAX_PITCH_LAG {
            return Err(invalid(
                "pitch.max_lag",
                self.max_lag,
                &format!(
                    "the longest lag is {} to {MAX_PITCH_LAG} pixels",
                    MIN_LAG + 1
                ),
            ));
        }
        for (name, v) in [
            ("pitch.min_texture_permille", self.min_texture_permille),
            ("pitch.min_confidence", self.min_confidence),
            ("pitch.thread_sign_below", self.thread_sign_below),
        ] {
            if v > 1000 {
                return Err(invalid(name, v, "a permille from 0 to 1000"));
            }
        }
        if self.window == 0 || self.window > MAX_WINDOW {
            return Err(invalid(
                "pitch.window",
                self.window,
                &format!("the smoothing keeps 1 to {MAX_WINDOW} frames"),
            ));
        }
        if self.max_jump_percent > 1000 {
            return Err(invalid(
                "pitch.max_jump_percent",
                self.max_jump_percent,
                "a percentage from 0 (every frame counts) to 1000",
            ));
        }
        if self.thread_sign > 255 {
            return Err(invalid(
                "pitch.thread_sign",
                self.thread_sign,
                "a high-pass magnitude from 0 (off) to 255",
            ));
        }
        if self.stray_frames == 0 || self.stray_frames > 10_000 {
            return Err(invalid(
                "pitch.stray_frames",
                self.stray_frames,
                "1 to 10000 frames in a row",
            ));
        }
        Ok(())
    }
}

/// The fields that take `"auto"` besides a non-negative integer.
const AUTO_FIELDS: &[&str] = &["damage.radius"];

/// Lays `over` onto `base`, key by key; every leaf of the config is a non-negative integer
/// or a switch ([`AUTO_FIELDS`] also `"auto"`).
fn merge(base: &mut toml::Value, over: toml::Table, prefix: &str) -> Result<(), ConfigError> {
    for (key, value) in over {
        let path = if prefix.is_empty() {
            key.clone()
        } else {
            format!("{prefix}.{key}")
        };
        let Some(slot) = base.as_table_mut().and_then(|t| t.get_mut(&key)) else {
            return Err(invalid(&path, value, "unknown key (see `nettear params`)"));
        };
        let auto = AUTO_FIELDS.contains(&path.as_str());
        match (slot.is_table(), value) {
            (true, toml::Value::Table(t)) => merge(slot, t, &path)?,
            (true, v) => return Err(invalid(&path, v, "is a table; set one of its fields")),
            (false, toml::Value::Integer(i))
                if (slot.is_integer() || auto) && (0..=u32::MAX as i64).contains(&i) =>
            {
                *slot = toml::Value::Integer(i)
            }
            (false, toml::Value::String(v)) if auto && v == "auto" => {
                *slot = toml::Value::String(v)
            }
            (false, v) if auto => {
                return Err(invalid(
                    &path,
                    v,
                    "expected a non-negative integer or \"auto\"",
                ))
            }
            (false, toml::Value::Boolean(b)) if slot.is_bool() => *slot = toml::Value::Boolean(b),
            (false, v) if slot.is_bool() => {
                return Err(invalid(&path, v, "expected true or false"))
            }
            (false, v) => return Err(invalid(&path, v, "expected a non-negative integer")),
        }
    }
    Ok(())
}

impl BackgroundConfig {
    /// Refuses values the device cannot hold, and motion awareness without the motion.
    fn validate(&self, motion: &MotionConfig, tmcsu: &TmcsuConfig) -> Result<(), ConfigError> {
        if self.motion_aware && !motion.enabled {
            return Err(invalid(
                "background.motion_aware",
                true,
                "needs the net motion (motion.enabled = true)",
            ));
        }
        if self.unblock_motion_percent == 0 || self.unblock_motion_percent > 200 {
            return Err(invalid(
                "background.unblock_motion_percent",
                self.unblock_motion_percent,
                "1 to 200 % of a mesh pitch",
            ));
        }
        if self.fallback_pitch == 0 || self.fallback_pitch > 255 {
            return Err(invalid(
                "background.fallback_pitch",
                self.fallback_pitch,
                "a mesh pitch of 1 to 255 pixels",
            ));
        }
        if self.reset_after > 1000 {
            return Err(invalid(
                "background.reset_after",
                self.reset_after,
                "0 (never) to 1000 frames",
            ));
        }
        if self.shortest_half {
            if !self.motion_aware {
                return Err(invalid(
                    "background.shortest_half",
                    true,
                    "applies to the motion-aware update (background.motion_aware = true)",
                ));
            }
            if tmcsu.preservation != 0 {
                return Err(invalid(
                    "background.shortest_half",
                    true,
                    "takes the samples alone (tmcsu.preservation = 0)",
                ));
            }
            if tmcsu.buffer_size > SHORTEST_HALF_SAMPLES {
                return Err(invalid(
                    "background.shortest_half",
                    true,
                    &format!("sorts at most {SHORTEST_HALF_SAMPLES} samples (tmcsu.buffer_size)"),
                ));
            }
        }
        Ok(())
    }
}

fn section_doc(section: &str) -> Option<&'static str> {
    Some(match section {
        "gauss" => "Step 2, noise reduction: pinned 3x3 integer Gaussian (sigma 3), weights sum to 1024.",
        "lspd" => "Step 3, local sharpness point detector: S = I - G*I, DDT, binary median, OR of planes.",
        "lspd.thresholds" => "LSPD DDT per plane (pinned default 6/6 everywhere).",
        "single_difference" => "Step 4, single differencing: D = I_k - I_(k-1), DDT, OR of planes.",
        "single_difference.thresholds" => "Single differencing DDT per plane (Table 4.4).",
        "tmcsu" => "Step 6, TMCSU temporal background model (Eq. 3.6, Tables 4.10-4.13).",
        "tmcsu.thresholds" => "Background subtraction DDT per plane (Table 4.10).",
        "damage" => "Step 8, damage detection: binary median, close then open with a disc; damage = NOT open.",
        "indicators" => "Step 10, frame quality indicators (Eq. 3.7-3.8).",
        "frame_error" => "Step 11, frame error correction (duplicate frames).",
        "confirm" => "Beyond the thesis (6.4): damage confirmed in net coordinates, sites (README).",
        "pitch" => "Beyond the thesis (6.2): mesh pitch per frame from the autocorrelation of LSPD (README).",
        "background" => "Beyond the thesis (6.4): motion-aware TMCSU update, reset after persistent overshoot (README).",
        "appearance" => "Beyond the thesis (issue 10): damage that does not look like the water seen through the mesh around it gives no confirmation evidence (README).",
        "motion" => "Beyond the thesis (6.4): net motion between accepted frames, coarse-to-fine correlation of LSPD masks.",
        "assess" => "Beyond the thesis (issue 13): the assessable area, where the net is resolvable; damage confirmed only inside it (README).",
        _ => return None,
    })
}

fn field_doc(section: &str, key: &str) -> Option<&'static str> {
    Some(match (section, key) {
        ("gauss", "corner") => "weight of the four corners (default 110)",
        ("gauss", "edge") => "weight of the four edge neighbours (default 116)",
        ("gauss", "centre") => "weight of the centre (default 120)",
        ("lspd", "median_size") => {
            "binary median window (odd); set if at least half rounded up is set (default 3: 5 of 9)"
        }
        ("tmcsu", "buffer_size") => "n: most samples in the expanding FIFO buffer (default 10)",
        ("tmcsu", "sampling") => "m: update the background when k mod m = 0 (default 5)",
        ("tmcsu", "preservation") => "w_b: copies of the old background added to the median (default 2)",
        ("tmcsu", "close_previous_fg") => "blocking filter: closing radius of FG^T_(k-1) (default 0 = none)",
        ("tmcsu", "close_sd") => "blocking filter: closing radius of SD_k (default 3)",
        ("tmcsu", "close_lspd") => "blocking filter: closing radius of LSPD_k (default 1)",
        ("tmcsu", "close_blocking") => "blocking filter: closing radius of the union (default 3)",
        ("tmcsu", "smoothing_window") => {
            "median smoothing window of the background, odd (default 31: the thesis's 30 rounded up)"
        }
        ("tmcsu", "overshoot_limit_percent") => {
            "overshoot exclusion: drop a plane's T_c when more than this % is set (default 70)"
        }
        ("tmcsu", "min_defined_percent") => {
            "overshoot exclusion: also drop T_c while B_c is defined for less than this % of the frame; 0 = never, the thesis (default 0)"
        }
        ("damage", "median_size") => "binary median window on FG_k before morphology (default 3)",
        ("damage", "radius") => {
            "R: disc radius in pixels a hole must hold, or \"auto\": from the mesh pitch per frame (default 14, Table 5.1)"
        }
        ("damage", "radius_permille") => {
            "\"auto\": R = this permille of the smoothed mesh pitch (default 707 = 1/sqrt 2: an opening's diagonal across)"
        }
        ("damage", "radius_fallback") => {
            "\"auto\": R in pixels while the mesh pitch's confidence is below pitch.min_confidence, e.g. no net in view (default 14)"
        }
        ("damage", "min_area") => {
            "a damage region counts from this many mesh openings (pitch^2 px); 0 = every region (default 0)"
        }
        ("damage", "min_area_px") => {
            "a damage region counts from this many px while there is no confident pitch or min_area is 0; 0 = every region (default 0)"
        }
        ("indicators", "running_mean_frames") => "Q: frames in the running mean of Eq. 3.7 (default 50)",
        ("frame_error", "duplicate_motion_percent") => {
            "skip a frame whose motion against the last accepted one is below this % (default 1; 0 = never)"
        }
        ("confirm", "enabled") => "false: the thesis's outputs alone, exactly (default true)",
        ("confirm", "window") => "accepted frames of damage evidence kept per pixel, 1 to 8 (default 8)",
        ("confirm", "min_frames") => {
            "frames of the window with damage in a footprint before it is confirmed (default 3)"
        }
        ("confirm", "max_drift_tenths") => {
            "stationary: its centre drifts at most this many tenths of a px per frame (default 10)"
        }
        ("confirm", "min_pixels") => {
            "stationary: the drift is measured on at least this many px per frame (default 400)"
        }
        ("confirm", "release_drift_tenths") => {
            "release a confirmed footprint drifting faster, tenths of a px per frame; 0 = never (default 30)"
        }
        ("confirm", "site_margin") => {
            "px a confirmed footprint may lie beside a site in net coordinates to join it (default 16)"
        }
        ("confirm", "edge_margin") => {
            "damage this close to the frame's edge, px, is not judged; footprints reaching the edge only while the net pans (default 16)"
        }
        ("assess", "enabled") => "compute the assessable-area mask and gate confirmation with it (default false)",
        ("assess", "window") => "radius of the window of 16 px tiles the net's LSPD is summed over, 1 to 4 (default 2)",
        ("assess", "density_permille") => "the window holds at least this permille of LSPD pixels (default 60)",
        ("assess", "occupied_permille") => "a tile is occupied when this permille of it is LSPD (default 30)",
        ("assess", "occupied_percent") => "the window holds at least this % of occupied tiles (default 60)",
        ("assess", "max_hole") => {
            "a hole with net on three or four sides up to this many px across stays assessable; 0 = none (default 256)"
        }
        ("assess", "max_hole_pitches") => {
            "with a measured mesh pitch, holes up to this many pitches across stay assessable where that is more than max_hole; 0 = max_hole alone (default 14)"
        }
        ("assess", "overshoot_inside") => {
            "overshoot exclusion judges T by its share of the assessable area, not of the frame; needs assess.enabled (default false)"
        }
        ("single_difference", "follow_net") => {
            "beyond the thesis: once the background is in use FG takes SD against the previous frame moved with the net motion; needs motion.enabled (default false)"
        }
        ("appearance", "enabled") => "reject candidates unlike the water around them before confirmation; needs confirm.enabled (default false)",
        ("appearance", "tolerance") => {
            "largest difference of the candidates' mean R, G or B from the water's around them (default 24)"
        }
        ("appearance", "reach") => "tiles of 16 px each way the water around a tile is taken from, 1 to 4 (default 2)",
        ("appearance", "min_reference") => {
            "water pixels the reference needs; fewer (no water seen) rejects the candidates (default 64)"
        }
        ("motion", "enabled") => "estimate the net's motion per accepted frame (default true)",
        ("motion", "search_radius") => {
            "largest motion searched, pixels per frame each way at 640 wide, scaled with the width (default 40, the most)"
        }
        ("motion", "pool_min") => "a 4x4 cell of the coarse level is set when this many LSPD pixels are (default 4)",
        ("motion", "tie_permille") => {
            "coarse shifts within this permille of the best are near-ties; the one nearest the last motion wins (default 20)"
        }
        ("motion", "min_texture_permille") => {
            "no confidence unless this permille of the central window's pixels is set, on average of both frames (default 10)"
        }
        ("motion", "min_confidence") => "motion is lost below this confidence, permille (default 200)",
        ("motion", "similarity") => {
            "also measure roll and zoom from two side windows and carry the evidence with them (default true)"
        }
        ("pitch", "enabled") => "measure the mesh pitch per accepted frame (default false)",
        ("pitch", "max_lag") => "longest lag of the autocorrelation, px (fine scale up to 40, coarse up to this): pitches up to about half of it (default 192)",
        ("pitch", "min_texture_permille") => {
            "no confidence unless this permille of the sampled pixels is LSPD (default 10)"
        }
        ("pitch", "min_confidence") => {
            "a frame's pitch counts in the smoothing from this confidence, permille (default 30)"
        }
        ("pitch", "window") => "frames of the smoothing median, 1 to 16 (default 5)",
        ("pitch", "max_jump_percent") => {
            "while the net motion holds, a frame's pitch this % off the smoothed one is a stray, not smoothed in (nor is a frame without a confident pitch); 0 = off (default 25)"
        }
        ("pitch", "stray_frames") => {
            "after this many frames held off in a row (strays, frames without a confident pitch) the smoothing starts over from the latest; 5 more confident strays close to each other start it over sooner (default 30)"
        }
        ("pitch", "thread_sign") => {
            "small pitches: also correlate both signs of the V plane's high-pass, |S| >= this (the sparser one, the other where confident and over 25 % longer); 0 = LSPD alone (default 2)"
        }
        ("pitch", "thread_sign_below") => {
            "the threads' pitch replaces LSPD's when LSPD's frame confidence is below this permille and theirs is higher (default 100)"
        }
        ("background", "motion_aware") => {
            "sample without the blocking filter when the net moved enough since the last update (default false)"
        }
        ("background", "unblock_motion_percent") => {
            "net displacement over the sampling interval that unblocks, % of a mesh pitch (default 25)"
        }
        ("background", "fallback_pitch") => "mesh pitch in px the displacement is measured in (default 18)",
        ("background", "reset_after") => {
            "reset B_c after T_c was dropped this many accepted frames in a row; 0 = never (default 0)"
        }
        ("background", "shortest_half") => {
            "an unblocked (moving) update takes the middle of the shortest half of the samples, not their median; needs motion_aware, tmcsu.preservation = 0, tmcsu.buffer_size <= 16 (default false)"
        }
        _ => return None,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_are_valid_and_round_trip() {
        let c = Config::default();
        c.validate().unwrap();
        let text = c.documented_toml();
        assert_eq!(Config::from_toml_str(&text, "test").unwrap(), c);
        assert!(text.contains("# R: disc radius"));
    }

    #[test]
    fn partial_file_takes_defaults() {
        let c = Config::from_toml_str("[damage]\nradius = 9\n", "t").unwrap();
        assert_eq!(c.damage.radius, Radius::Fixed(9));
        assert_eq!(c.damage.median_size, 3);
        assert_eq!(c.tmcsu, Config::default().tmcsu);
    }

    #[test]
    fn overrides_apply_and_validate() {
        let c = Config::default()
            .with_overrides(&["damage.radius=10", "tmcsu.thresholds.r.lower = 25"])
            .unwrap();
        assert_eq!(c.damage.radius, Radius::Fixed(10));
        assert_eq!(c.tmcsu.thresholds.r.lower, 25);
        let err = Config::default()
            .with_overrides(&["tmcsu.sampling=0"])
            .unwrap_err()
            .to_string();
        assert!(err.contains("tmcsu.sampling"), "{err}");
        let err = Config::default()
            .with_overrides(&["damage.radiu=3"])
            .unwrap_err()
            .to_string();
        assert!(err.contains("damage.radiu = 3: unknown key"), "{err}");
    }

    #[test]
    fn impossible_values_name_the_field() {
        let cases = [
            ("tmcsu.buffer_size=0", "tmcsu.buffer_size"),
            ("tmcsu.sampling=0", "tmcsu.sampling"),
            ("lspd.thresholds.g.upper=256", "lspd.thresholds.g.upper"),
            ("damage.median_size=4", "damage.median_size"),
            ("tmcsu.smoothing_window=30", "tmcsu.smoothing_window"),
            ("damage.radius=-1", "damage.radius"),
            ("gauss.centre=121", "gauss"),
            (
                "tmcsu.overshoot_limit_percent=101",
                "tmcsu.overshoot_limit_percent",
            ),
            ("tmcsu.min_defined_percent=101", "tmcsu.min_defined_percent"),
            // Judged inside an area that is not computed.
            ("assess.overshoot_inside=true", "assess.overshoot_inside"),
        ];
        for (set, field) in cases {
            let err = Config::default()
                .with_overrides(&[set])
                .unwrap_err()
                .to_string();
            assert!(err.contains(field), "{set}: {err}");
        }
    }

    #[test]
    fn background_is_off_by_default_and_refuses_what_the_device_cannot_hold() {
        let d = Config::default().background;
        assert!(!d.motion_aware && d.reset_after == 0 && !d.enabled());
        // A config file without the section takes the defaults.
        let c = Config::from_toml_str("[damage]\nradius = 9\n", "t").unwrap();
        assert_eq!(c.background, d);
        let on = Config::default()
            .with_overrides(&[
                "background.motion_aware=true",
                "background.fallback_pitch=40",
            ])
            .unwrap();
        assert_eq!(on.background.pitch16(), 640);
        let cases = [
            (
                "background.unblock_motion_percent=0",
                "background.unblock_motion_percent",
            ),
            (
                "background.unblock_motion_percent=201",
                "background.unblock_motion_percent",
            ),
            ("background.fallback_pitch=0", "background.fallback_pitch"),
            ("background.fallback_pitch=256", "background.fallback_pitch"),
            ("background.reset_after=1001", "background.reset_after"),
            ("background.shortest_half=true", "background.shortest_half"),
        ];
        for (set, field) in cases {
            let err = Config::default()
                .with_overrides(&[set])
                .unwrap_err()
                .to_string();
            assert!(err.contains(field), "{set}: {err}");
        }
        // The shortest half: with the motion-aware update, w_b = 0 and at most 16 samples.
        let moving = [
            "background.motion_aware=true",
            "background.shortest_half=true",
        ];
        let on = Config::default().with_overrides(&moving);
        assert!(on.is_err(), "w_b = 2 by default");
        let mut sets = moving.to_vec();
        sets.push("tmcsu.preservation=0");
        assert!(Config::default().with_overrides(&sets).is_ok());
        sets.push("tmcsu.buffer_size=17");
        let err = Config::default()
            .with_overrides(&sets)
            .unwrap_err()
            .to_string();
        assert!(
            err.contains("background.shortest_half") && err.contains("16"),
            "{err}"
        );
        let err = Config::default()
            .with_overrides(&["background.motion_aware=true", "motion.enabled=false"])
            .unwrap_err()
            .to_string();
        assert!(
            err.contains("background.motion_aware") && err.contains("motion.enabled"),
            "{err}"
        );
    }

    #[test]
    fn assess_is_off_by_default_and_its_fields_are_checked() {
        assert!(!Config::default().assess.enabled);
        let on = Config::default()
            .with_overrides(&["assess.enabled=true", "assess.max_hole=0"])
            .unwrap();
        assert!(on.assess.enabled && on.assess.max_hole == 0);
        for (set, field) in [
            ("assess.window=0", "assess.window"),
            ("assess.window=5", "assess.window"),
            ("assess.density_permille=1001", "assess.density_permille"),
            ("assess.occupied_permille=1001", "assess.occupied_permille"),
            ("assess.occupied_percent=101", "assess.occupied_percent"),
            ("assess.max_hole=1025", "assess.max_hole"),
        ] {
            let err = Config::default()
                .with_overrides(&[set])
                .unwrap_err()
                .to_string();
            assert!(err.contains(field), "{set}: {err}");
        }
        // A file without [assess] (every earlier config) still loads.
        let text = Config::default().documented_toml();
        let old = text.split("\n[assess]").next().unwrap();
        assert_eq!(
            Config::from_toml_str(old, "old").unwrap(),
            Config::default()
        );
    }

    #[test]
    fn confirm_switch_and_impossible_rules() {
        let off = Config::default()
            .with_overrides(&["confirm.enabled=false"])
            .unwrap();
        assert!(!off.confirm.enabled);
        assert_eq!(off.damage, Config::default().damage);
        let cases = [
            ("confirm.window=0", "confirm.window"),
            ("confirm.window=1", "confirm.window"),
            ("confirm.window=9", "confirm.window"),
            ("confirm.min_frames=0", "confirm.min_frames"),
            ("confirm.min_frames=9", "confirm.min_frames"),
            ("confirm.min_frames=1", "confirm.min_frames"),
            ("confirm.enabled=3", "confirm.enabled"),
            ("damage.radius=true", "damage.radius"),
        ];
        for (set, field) in cases {
            let err = Config::default()
                .with_overrides(&[set])
                .unwrap_err()
                .to_string();
            assert!(err.contains(field), "{set}: {err}");
        }
        let err = Config::default()
            .with_overrides(&["confirm.window=4", "confirm.min_frames=5"])
            .unwrap_err()
            .to_string();
        assert!(
            err.contains("confirm.min_frames = 5: cannot be met"),
            "{err}"
        );
    }

    #[test]
    fn presets_are_the_thesis_and_the_adaptive_stages() {
        let thesis = Config::preset("thesis").unwrap();
        // METHOD.md's numbers, nothing beyond the thesis deciding.
        assert!(!thesis.confirm.enabled && !thesis.pitch.enabled);
        assert_eq!(
            Config {
                confirm: Config::default().confirm,
                ..thesis
            },
            Config::default()
        );
        assert!(
            !thesis.background.enabled() && !thesis.appearance.enabled && !thesis.assess.enabled
        );
        let adaptive = Config::preset("adaptive").unwrap();
        assert!(adaptive.confirm.enabled && adaptive.pitch.enabled);
        assert!(adaptive.background.motion_aware && adaptive.tmcsu.preservation == 0);
        assert!(adaptive.background.shortest_half && adaptive.single_difference.follow_net);
        assert_eq!(
            (
                adaptive.tmcsu.min_defined_percent,
                thesis.tmcsu.min_defined_percent
            ),
            (50, 0)
        );
        assert_eq!(
            adaptive.tmcsu.thresholds,
            PlaneThresholds {
                s: Ddt::new(5, 70),
                ..thesis.tmcsu.thresholds
            }
        );
        assert!(adaptive.appearance.enabled && adaptive.assess.enabled);
        assert!(adaptive.assess.overshoot_inside);
        assert_eq!(
            DamageConfig {
                radius: thesis.damage.radius,
                ..adaptive.damage
            },
            thesis.damage
        );
        assert_eq!(adaptive.damage.radius, Radius::Auto);
        // A file and --set apply over the preset.
        let over = adaptive
            .with_toml_str("[pitch]\nwindow = 3\n", "t")
            .unwrap()
            .with_overrides(&["damage.radius=9"])
            .unwrap();
        assert!(
            over.pitch.enabled && over.pitch.window == 3 && over.damage.radius == Radius::Fixed(9)
        );
        let err = Config::preset("fast").unwrap_err().to_string();
        assert!(
            err.contains("--preset = fast") && err.contains("thesis, adaptive"),
            "{err}"
        );
        for (set, field) in [
            ("pitch.window=0", "pitch.window"),
            ("pitch.window=17", "pitch.window"),
            ("pitch.max_lag=3", "pitch.max_lag"),
            ("pitch.max_lag=256", "pitch.max_lag"),
            ("pitch.min_confidence=1001", "pitch.min_confidence"),
        ] {
            let err = Config::default()
                .with_overrides(&[set])
                .unwrap_err()
                .to_string();
            assert!(err.contains(field), "{set}: {err}");
        }
    }

    #[test]
    fn appearance_off_by_default_and_impossible_values_name_the_field() {
        assert!(!Config::default().appearance.enabled);
        let on = Config::default()
            .with_overrides(&["appearance.enabled=true", "appearance.reach=4"])
            .unwrap();
        assert!(on.appearance.enabled);
        let cases: [(&[&str], &str); 5] = [
            (&["appearance.tolerance=256"], "appearance.tolerance = 256"),
            (&["appearance.reach=0"], "appearance.reach = 0"),
            (&["appearance.reach=5"], "appearance.reach = 5"),
            (
                &["appearance.min_reference=0"],
                "appearance.min_reference = 0",
            ),
            // 3×3 tiles of 16×16 px at reach 1 hold 2304 pixels.
            (
                &["appearance.reach=1", "appearance.min_reference=2305"],
                "appearance.min_reference = 2305: cannot be met",
            ),
        ];
        for (sets, want) in cases {
            let err = Config::default()
                .with_overrides(sets)
                .unwrap_err()
                .to_string();
            assert!(err.contains(want), "{sets:?}: {err}");
        }
        let err = Config::default()
            .with_overrides(&["confirm.enabled=false", "appearance.enabled=true"])
            .unwrap_err()
            .to_string();
        assert!(
            err.contains("appearance.enabled") && err.contains("confirm.enabled"),
            "{err}"
        );
        // A file section too.
        let c = Config::from_toml_str("[appearance]\nenabled = true\ntolerance = 30\n", "f.toml")
            .unwrap();
        assert_eq!((c.appearance.enabled, c.appearance.tolerance), (true, 30));
    }

    #[test]
    fn radius_auto_parses_round_trips_and_refuses_what_cannot_work() {
        let pitch = "pitch.enabled=true";
        let c = Config::default()
            .with_overrides(&[pitch, "damage.radius=auto"])
            .unwrap();
        assert_eq!(c.damage.radius, Radius::Auto);
        let text = c.documented_toml();
        assert!(text.contains("radius = \"auto\""), "{text}");
        assert_eq!(Config::from_toml_str(&text, "t").unwrap(), c);
        let f = Config::from_toml_str(
            "[pitch]\nenabled = true\n[damage]\nradius = \"auto\"\nmin_area = 2\n",
            "f.toml",
        )
        .unwrap();
        assert_eq!((f.damage.radius, f.damage.min_area), (Radius::Auto, 2));
        // Back to a fixed radius over "auto".
        let fixed = c.with_overrides(&["damage.radius=9"]).unwrap();
        assert_eq!(fixed.damage.radius, Radius::Fixed(9));
        let cases: [(&[&str], &str); 6] = [
            (
                &["damage.radius=auto"],
                "damage.radius = auto: \"auto\" needs the mesh pitch",
            ),
            (
                &[pitch, "damage.radius=big"],
                "damage.radius = \"big\": expected a non-negative integer or \"auto\"",
            ),
            (&[pitch, "damage.radius=-3"], "damage.radius = -3"),
            (&[pitch, "damage.radius=128"], "damage.radius = 128"),
            (
                &[pitch, "damage.radius=auto", "damage.radius_fallback=200"],
                "damage.radius_fallback = 200",
            ),
            (
                &[pitch, "damage.radius_permille=0"],
                "damage.radius_permille = 0",
            ),
        ];
        for (sets, want) in cases {
            let err = Config::default()
                .with_overrides(sets)
                .unwrap_err()
                .to_string();
            assert!(err.contains(want), "{sets:?}: {err}");
        }
        // Strings are for "auto" fields only.
        let err = Config::default()
            .with_overrides(&["tmcsu.sampling=auto"])
            .unwrap_err()
            .to_string();
        assert!(
            err.contains("tmcsu.sampling = \"auto\": expected a non-negative integer"),
            "{err}"
        );
        let err = Config::from_toml_str("[damage]\nradius = \"autp\"\n", "f.toml")
            .unwrap_err()
            .to_string();
        assert!(err.contains("damage.radius"), "{err}");
    }

    #[test]
    fn the_damage_scale_follows_the_pitch_or_falls_back() {
        let mut d = Config::default().damage;
        // Fixed: R whatever the pitch; min_area_px alone.
        d.min_area_px = 50;
        let s = d.scale(320, 900, 100, 640, 360);
        assert_eq!((s.radius, s.auto, s.min_area_px), (14, false, 50));
        d.radius = Radius::Auto;
        d.radius_fallback = 9;
        d.min_area = 2;
        // 20 px at 707 permille: 14.14 → 14; two openings of 400 px.
        let s = d.scale(320, 900, 100, 640, 360);
        assert_eq!((s.radius, s.auto, s.min_area_px), (14, true, 800));
        // 40.5 px → 28.6 → 29 (rounded); 8 px → 5.66 → 6.
        assert_eq!(d.scale(648, 900, 100, 640, 360).radius, 29);
        assert_eq!(d.scale(128, 900, 100, 640, 360).radius, 6);
        // No pitch, or not confident enough: the fallback, min_area_px.
        for (p16, conf) in [(0, 900), (320, 99)] {
            let s = d.scale(p16, conf, 100, 640, 360);
            assert_eq!(
                (s.radius, s.auto, s.min_area_px),
                (9, false, 50),
                "{p16} {conf}"
            );
        }
        // At most what the frame holds, at least 1.
        assert_eq!(d.scale(4080, 900, 100, 41, 30).radius, 14);
        assert_eq!(d.scale(16, 900, 100, 640, 360).radius, 1);
        assert_eq!(d.scale(4080, 900, 100, 1, 1).radius, 1);
    }

    #[test]
    fn unknown_file_keys_are_errors() {
        let err = Config::from_toml_str("[damage]\nradios = 3\n", "f.toml")
            .unwrap_err()
            .to_string();
        assert!(err.contains("damage.radios"), "{err}");
        let err = Config::from_toml_str("[damage]\nradius = -2\n", "f.toml")
            .unwrap_err()
            .to_string();
        assert!(err.contains("damage.radius = -2"), "{err}");
        let err = Config::from_toml_str("damage = 3\n", "f.toml")
            .unwrap_err()
            .to_string();
        assert!(err.contains("damage = 3: is a table"), "{err}");
    }
}
