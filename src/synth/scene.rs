//! Named scenes: parameter sets for the cases the method is known to fail on or that the
//! steps beyond the thesis must handle (issue "Beyond the thesis, 1"). Each scene is
//! [`SynthParams::default`] with a few knobs set; any knob can still be changed after.

use super::{FishLook, FishMotion, NetStyle, SynthParams};
use crate::error::{Error, Result};

/// The scenes, by name, with what each shows.
pub const SCENES: &[(&str, &str)] = &[
    (
        "default",
        "dense net, slow pan, two tears, a few plain fish crossing the frame",
    ),
    (
        "hover-pan",
        "sparse net, the camera hovers almost still, then pans (the demo's scene)",
    ),
    (
        "smooth-fish",
        "six smooth fish (no texture), against, across or with the net, 0.5-3x the pan speed",
    ),
    (
        "textured-fish",
        "six textured fish (dark back, light belly, glints), against, across or with the net",
    ),
    (
        "fish-against",
        "six fish swimming against the net's motion, 0.5-3x the pan speed",
    ),
    (
        "fish-across",
        "six fish swimming across the net's motion, 0.5-3x the pan speed",
    ),
    (
        "fish-with",
        "six fish swimming with the net's motion, overtaking it at 0.5-3x the pan speed",
    ),
    (
        "fish-over-tear",
        "one tear and a fish that swims across it while the camera is aimed at it",
    ),
    (
        "fast-pan",
        "the camera pans at 40 px per frame (at 640 px wide, scaled with the width)",
    ),
    (
        "flicker",
        "global illumination flicker of up to +-25 % per frame",
    ),
    (
        "tears-pass",
        "a faster pan (8 px per frame) over 160 frames: tears enter and leave the view",
    ),
    (
        "many-fish",
        "no tears, fifteen fish of both looks moving every way relative to the net",
    ),
];

/// The parameters of scene `name` (one of [`SCENES`]).
pub fn scene(name: &str) -> Result<SynthParams> {
    let fish = |look, motion| SynthParams {
        fish_count: Some(6),
        fish_look: look,
        fish_motion: motion,
        ..SynthParams::default()
    };
    Ok(match name {
        "default" => SynthParams::default(),
        "hover-pan" => SynthParams {
            net: NetStyle::Sparse,
            hover: true,
            ..SynthParams::default()
        },
        "smooth-fish" => fish(FishLook::Smooth, FishMotion::Mixed),
        "textured-fish" => fish(FishLook::Textured, FishMotion::Mixed),
        "fish-against" => fish(FishLook::Mixed, FishMotion::Against),
        "fish-across" => fish(FishLook::Mixed, FishMotion::Across),
        "fish-with" => fish(FishLook::Mixed, FishMotion::With),
        "fish-over-tear" => SynthParams {
            tears: 1,
            fish_count: Some(3),
            fish_over_tear: true,
            ..fish(FishLook::Mixed, FishMotion::Mixed)
        },
        "fast-pan" => SynthParams {
            pan_speed: Some(40.0),
            ..SynthParams::default()
        },
        "flicker" => SynthParams {
            flicker: 0.25,
            ..SynthParams::default()
        },
        "tears-pass" => SynthParams {
            frames: 160,
            pan_speed: Some(8.0),
            ..SynthParams::default()
        },
        "many-fish" => SynthParams {
            tears: 0,
            fish_count: Some(15),
            ..fish(FishLook::Mixed, FishMotion::Mixed)
        },
        other => {
            let names: Vec<&str> = SCENES.iter().map(|s| s.0).collect();
            return Err(Error::Input(format!(
                "unknown synthetic scene {other:?}; choose one of {}",
                names.join(", ")
            )));
        }
    })
}
