//! Writing a clip to disk: frames, ground truth and `meta.json`, each file atomically
//! ([`crate::io::output::write_atomic`]).

use std::fs;
use std::path::Path;

use super::{SynthClip, SynthParams};
use crate::error::{Error, Result};
use crate::io::output::{write_atomic, write_mask_png, write_rgb_png};

/// Writes `out/frames/NNNNNN.png` (RGB), `out/gt/NNNNNN.png` (8-bit grey, 255 = torn) and
/// `out/meta.json`. Every file is written under a temporary name in its folder and renamed, so
/// a reader never sees a half-written file. Numbered PNGs left in `frames/` or `gt/` by a longer
/// earlier clip are removed, so the folders always describe exactly this clip.
pub fn write_clip(params: &SynthParams, out: &Path) -> Result<()> {
    let clip = SynthClip::try_new(params.clone())?;
    let (frames_dir, gt_dir) = (out.join("frames"), out.join("gt"));
    for dir in [&frames_dir, &gt_dir] {
        fs::create_dir_all(dir).map_err(|e| Error::io(format!("creating {}", dir.display()), e))?;
        remove_stale(dir, clip.len())?;
    }
    for i in 0..clip.len() {
        let (rgb, truth) = clip.frame(i);
        let name = format!("{i:06}.png");
        write_rgb_png(&frames_dir.join(&name), &rgb)?;
        write_mask_png(&gt_dir.join(&name), &truth)?;
    }
    let json = serde_json::to_vec_pretty(&clip.meta())
        .map_err(|e| Error::Output(format!("meta.json: {e}")))?;
    write_atomic(&out.join("meta.json"), &json)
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
