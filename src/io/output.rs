//! The files a detect run writes into its output folder OUT.
//!
//! * `regions.jsonl`: one JSON object per input frame (`frame`, `skipped`, `k`, `regions`).
//! * `indicators.csv`: one row per input frame with every indicator and its running mean;
//!   skipped frames leave all but `motion` blank (the running means only see accepted frames).
//! * `summary.json`: written at the start, rewritten at the end, and on an error with `error`.
//! * On request ([`Save`]): `damage/NNNNNN.png`, `fg/NNNNNN.png` (0/255), `overlay/NNNNNN.png`
//!   ([`super::overlay`]), `stages/NNNNNN_<name>.png`, NNNNNN = input frame index. Skipped
//!   frames have no images: nothing was computed for them.
//!
//! Images and the summary are written atomically (a temporary file in the same folder, then a
//! rename), so a reader or a crash never sees half a file. The two logs are appended one whole
//! line at a time and flushed per frame, so they can be followed while a run goes on and keep
//! every finished frame if it stops.

use std::fmt::Write as _;
use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};
use std::str::FromStr;

use image::codecs::png::PngEncoder;
use image::{ExtendedColorType, ImageEncoder};
use serde::Serialize;

use crate::contract::{StageImages, Want};
use crate::error::{Error, Result};
use crate::frame::{BitMask, Plane, RgbFrame, PLANE_NAMES};
use crate::indicators::{percent, Indicator, Indicators};
use crate::pipeline::FrameResult;
use crate::regions::Region;

use super::overlay::overlay;

/// Which images a run saves per frame (`--save damage,fg,overlay,stages`, or `none`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
pub struct Save {
    pub damage: bool,
    pub fg: bool,
    pub overlay: bool,
    pub stages: bool,
}

impl Default for Save {
    /// `damage,overlay`.
    fn default() -> Self {
        Self {
            damage: true,
            fg: false,
            overlay: true,
            stages: false,
        }
    }
}

impl Save {
    pub const NONE: Save = Save {
        damage: false,
        fg: false,
        overlay: false,
        stages: false,
    };

    /// What the backend must hand back for these images.
    pub fn want(&self) -> Want {
        Want {
            foreground: self.fg,
            stages: self.stages,
        }
    }
}

impl FromStr for Save {
    type Err = String;

    fn from_str(s: &str) -> Result<Self, String> {
        let mut save = Save::NONE;
        for name in s.split(',').map(str::trim) {
            match name {
                "damage" => save.damage = true,
                "fg" => save.fg = true,
                "overlay" => save.overlay = true,
                "stages" => save.stages = true,
                "none" => {}
                other => {
                    let kinds = "damage, fg, overlay, stages, none";
                    return Err(format!("unknown image kind {other:?}; choose from {kinds}"));
                }
            }
        }
        Ok(save)
    }
}

/// Sub-folders of OUT holding per-frame images.
const IMAGE_DIRS: [&str; 4] = ["damage", "fg", "overlay", "stages"];

/// An output folder being written.
pub struct OutputDir {
    dir: PathBuf,
    save: Save,
    regions: BufWriter<File>,
    indicators: BufWriter<File>,
}

impl OutputDir {
    /// Creates OUT (and the image folders asked for), removes the files of an earlier run
    /// (only names this module writes), and starts both logs.
    pub fn create(dir: &Path, save: Save) -> Result<Self> {
        let mkdir = |d: &Path| {
            std::fs::create_dir_all(d)
                .map_err(|e| Error::io(format!("cannot create folder {}", d.display()), e))
        };
        mkdir(dir)?;
        for sub in IMAGE_DIRS {
            remove_frame_pngs(&dir.join(sub))?;
        }
        let wanted = [save.damage, save.fg, save.overlay, save.stages];
        for (sub, on) in IMAGE_DIRS.iter().zip(wanted) {
            if on {
                mkdir(&dir.join(sub))?;
            }
        }
        let open = |name: &str| {
            let path = dir.join(name);
            File::create(&path)
                .map(BufWriter::new)
                .map_err(|e| Error::io(format!("cannot create {}", path.display()), e))
        };
        let mut out = Self {
            dir: dir.to_path_buf(),
            save,
            regions: open("regions.jsonl")?,
            indicators: open("indicators.csv")?,
        };
        let header = csv_header();
        out.append_csv(&header)?;
        Ok(out)
    }

    /// Writes everything for one input frame: a log line each, and the images asked for.
    pub fn write_frame(&mut self, frame: &RgbFrame, r: &FrameResult) -> Result<()> {
        let name = format!("{:06}.png", r.index);
        if let Some(damage) = &r.damage {
            if self.save.damage {
                write_mask_png(&self.dir.join("damage").join(&name), damage)?;
            }
            if self.save.overlay {
                let img = overlay(frame, damage, &r.regions);
                write_rgb_png(&self.dir.join("overlay").join(&name), &img)?;
            }
        }
        if let (true, Some(fg)) = (self.save.fg, &r.foreground) {
            write_mask_png(&self.dir.join("fg").join(&name), fg)?;
        }
        if let (true, Some(stages)) = (self.save.stages, &r.stages) {
            for (stage, img) in stage_images(stages) {
                let path = self
                    .dir
                    .join("stages")
                    .join(format!("{:06}_{stage}.png", r.index));
                write_gray_png(&path, img.width, img.height, &img.data)?;
            }
        }
        let line = RegionsLine {
            frame: r.index,
            skipped: r.skipped,
            k: r.k,
            regions: &r.regions,
        };
        let mut json = serde_json::to_string(&line).expect("regions serialise");
        json.push('\n');
        append(&mut self.regions, &json, &self.dir.join("regions.jsonl"))?;
        let row = csv_row(r, (frame.width * frame.height) as u64);
        self.append_csv(&row)
    }

    /// Rewrites `summary.json` atomically.
    pub fn write_summary(&self, summary: &impl Serialize) -> Result<()> {
        let mut text = serde_json::to_string_pretty(summary).expect("summary serialises");
        text.push('\n');
        write_atomic(&self.dir.join("summary.json"), text.as_bytes())
    }

    fn append_csv(&mut self, line: &str) -> Result<()> {
        let path = self.dir.join("indicators.csv");
        append(&mut self.indicators, line, &path)
    }
}

/// One whole line, then a flush, so a follower never waits on a buffered frame.
fn append(w: &mut BufWriter<File>, line: &str, path: &Path) -> Result<()> {
    w.write_all(line.as_bytes())
        .and_then(|_| w.flush())
        .map_err(|e| Error::io(format!("cannot write {}", path.display()), e))
}

/// Removes `NNNNNN.png` and `NNNNNN_<stage>.png` files of an earlier run; nothing else.
pub(crate) fn remove_frame_pngs(dir: &Path) -> Result<()> {
    let Ok(entries) = std::fs::read_dir(dir) else {
        return Ok(());
    };
    for entry in entries.flatten() {
        let name = entry.file_name();
        let Some(stem) = name.to_str().and_then(|n| n.strip_suffix(".png")) else {
            continue;
        };
        let number = stem.split_once('_').map_or(stem, |(n, _)| n);
        if number.len() >= 6 && number.bytes().all(|b| b.is_ascii_digit()) {
            let path = entry.path();
            std::fs::remove_file(&path)
                .map_err(|e| Error::io(format!("cannot remove old {}", path.display()), e))?;
        }
    }
    Ok(())
}

#[derive(Serialize)]
struct RegionsLine<'a> {
    frame: u64,
    skipped: bool,
    k: Option<u64>,
    regions: &'a [Region],
}

/// An indicator column: its name and how to get it; it gives `<name>` and `<name>_mean`.
type Column = (String, Box<dyn Fn(&Indicators) -> Indicator>);

/// Indicator columns in order.
fn indicator_columns() -> Vec<Column> {
    let mut cols: Vec<Column> = vec![
        ("sharpness".into(), Box::new(|i| i.sharpness)),
        ("motion".into(), Box::new(|i| i.motion)),
        ("foreground".into(), Box::new(|i| i.foreground)),
    ];
    for (c, plane) in PLANE_NAMES.iter().enumerate() {
        cols.push((
            format!("uninitialised_{plane}"),
            Box::new(move |i| i.uninitialised[c]),
        ));
    }
    for (c, plane) in PLANE_NAMES.iter().enumerate() {
        cols.push((
            format!("temporal_{plane}"),
            Box::new(move |i| i.temporal[c]),
        ));
    }
    for (c, plane) in PLANE_NAMES.iter().enumerate() {
        let dropped = move |i: &Indicators| Indicator {
            percent: if i.dropped[c] { 100.0 } else { 0.0 },
            mean: i.dropped_mean[c],
        };
        cols.push((format!("dropped_{plane}"), Box::new(dropped)));
    }
    cols.push(("damage".into(), Box::new(|i| i.damage)));
    cols
}

/// `frame,skipped,k,update,` then `<indicator>,<indicator>_mean` for every indicator, then
/// the net motion: `motion_dx,motion_dy` in pixels and `motion_confidence` in permille
/// (empty on skipped frames).
/// `dropped_<plane>` is 100 when overshoot exclusion dropped the plane, else 0.
pub fn csv_header() -> String {
    let mut h = String::from("frame,skipped,k,update");
    for (name, _) in indicator_columns() {
        write!(h, ",{name},{name}_mean").unwrap();
    }
    h.push_str(",motion_dx,motion_dy,motion_confidence");
    h.push('\n');
    h
}

/// One row; percentages with six decimals.
pub fn csv_row(r: &FrameResult, pixels: u64) -> String {
    let k = r.k.map(|k| k.to_string()).unwrap_or_default();
    let mut row = format!("{},{},{},{}", r.index, r.skipped as u8, k, r.update as u8);
    for (name, get) in indicator_columns() {
        match &r.indicators {
            Some(ind) => {
                let i = get(ind);
                write!(row, ",{:.6},{:.6}", i.percent, i.mean).unwrap();
            }
            // A skipped frame still has the motion that made it a duplicate.
            None if name == "motion" => write!(row, ",{:.6},", percent(r.motion, pixels)).unwrap(),
            None => row.push_str(",,"),
        }
    }
    match &r.net_motion {
        Some(m) => write!(row, ",{},{},{}", m.dx, m.dy, m.confidence).unwrap(),
        None => row.push_str(",,,"),
    }
    row.push('\n');
    row
}

/// Every stage image with its file-name suffix: masks as 0/255, planes as grey.
pub fn stage_images(s: &StageImages) -> Vec<(String, Plane)> {
    let mask = |m: &BitMask| Plane::from_vec(m.width, m.height, m.to_luma());
    let mut out = Vec::new();
    let per_plane = |out: &mut Vec<(String, Plane)>, name: &str, planes: Vec<Plane>| {
        for (plane, p) in PLANE_NAMES.iter().zip(planes) {
            out.push((format!("{name}_{plane}"), p));
        }
    };
    per_plane(&mut out, "filtered", s.filtered.clone());
    out.push(("lspd".into(), mask(&s.lspd)));
    out.push(("single_difference".into(), mask(&s.single_difference)));
    out.push(("blocking".into(), mask(&s.blocking)));
    per_plane(&mut out, "background", s.background.clone());
    per_plane(&mut out, "smoothed", s.smoothed.clone());
    per_plane(&mut out, "temporal", s.temporal.iter().map(mask).collect());
    out.push(("temporal_foreground".into(), mask(&s.temporal_foreground)));
    out
}

/// Writes `bytes` to a temporary file beside `path`, then renames it over `path`.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<()> {
    let name = path.file_name().unwrap_or_default().to_string_lossy();
    let tmp = path.with_file_name(format!(".{name}.{}.tmp", std::process::id()));
    let context = || format!("cannot write {}", path.display());
    std::fs::write(&tmp, bytes).map_err(|e| Error::io(context(), e))?;
    std::fs::rename(&tmp, path).map_err(|e| {
        let _ = std::fs::remove_file(&tmp);
        Error::io(context(), e)
    })
}

fn png(width: usize, height: usize, data: &[u8], color: ExtendedColorType) -> Vec<u8> {
    let mut buf = Vec::new();
    PngEncoder::new(&mut buf)
        .write_image(data, width as u32, height as u32, color)
        .expect("PNG encoding into memory");
    buf
}

/// An 8-bit grey PNG.
pub fn write_gray_png(path: &Path, width: usize, height: usize, data: &[u8]) -> Result<()> {
    write_atomic(path, &png(width, height, data, ExtendedColorType::L8))
}

/// A mask as an 8-bit PNG, 255 = set.
pub fn write_mask_png(path: &Path, mask: &BitMask) -> Result<()> {
    write_gray_png(path, mask.width, mask.height, &mask.to_luma())
}

/// An RGB PNG.
pub fn write_rgb_png(path: &Path, frame: &RgbFrame) -> Result<()> {
    let bytes = png(
        frame.width,
        frame.height,
        &frame.data,
        ExtendedColorType::Rgb8,
    );
    write_atomic(path, &bytes)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::contract::Counts;

    fn result(index: u64, skipped: bool) -> FrameResult {
        FrameResult {
            index,
            skipped,
            k: (!skipped).then_some(index),
            update: index == 0,
            motion: 3,
            counts: (!skipped).then(Counts::default),
            indicators: (!skipped).then(Indicators::default),
            net_motion: (!skipped).then_some(crate::pipeline::NetMotion {
                dx: -3,
                dy: 7,
                confidence: 420,
                lost: false,
            }),
            regions: Vec::new(),
            damage: None,
            foreground: None,
            stages: None,
        }
    }

    #[test]
    fn save_lists_parse() {
        assert_eq!("damage,overlay".parse::<Save>(), Ok(Save::default()));
        let s: Save = "fg, stages".parse().unwrap();
        assert!(s.fg && s.stages && !s.damage && !s.overlay);
        assert_eq!("none".parse::<Save>(), Ok(Save::NONE));
        assert!("damage,holes"
            .parse::<Save>()
            .unwrap_err()
            .contains("holes"));
    }

    #[test]
    fn csv_rows_match_the_header_and_skipped_rows_keep_motion() {
        let columns = csv_header().trim_end().split(',').count();
        assert_eq!(columns, 4 + 2 * (3 + 3 * 5 + 1) + 3);
        let accepted = csv_row(&result(0, false), 100);
        assert_eq!(accepted.trim_end().split(',').count(), columns);
        assert!(
            accepted.starts_with("0,0,0,1,0.000000,0.000000,"),
            "{accepted}"
        );
        assert!(accepted.ends_with(",-3,7,420\n"), "{accepted}");
        let skipped = csv_row(&result(4, true), 100);
        let cells: Vec<&str> = skipped.trim_end().split(',').collect();
        assert_eq!(cells.len(), columns);
        assert_eq!(&cells[..8], ["4", "1", "", "0", "", "", "3.000000", ""]);
        assert!(cells[8..].iter().all(|c| c.is_empty()));
    }

    #[test]
    fn atomic_writes_leave_no_temporary_files() {
        let dir = std::env::temp_dir().join(format!("nettear-output-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("m.png");
        write_mask_png(&path, &BitMask::from_fn(5, 3, |x, _| x == 2)).unwrap();
        write_mask_png(&path, &BitMask::from_fn(5, 3, |x, _| x == 1)).unwrap();
        let img = image::open(&path).unwrap().into_luma8();
        assert_eq!(img.get_pixel(1, 0).0, [255]);
        assert_eq!(img.get_pixel(2, 0).0, [0]);
        assert_eq!(std::fs::read_dir(&dir).unwrap().count(), 1);
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
