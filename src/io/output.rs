//! The files a detect run writes into its output folder OUT.
//!
//! * `regions.jsonl`: one JSON object per input frame (`frame`, `source`, `skipped`, `k`,
//!   `regions`); `source` is the image's file name or the video timestamp in seconds.
//! * `indicators.csv`: one row per input frame (`frame`, `source`, …) with every indicator and
//!   its running mean; skipped frames leave all but `motion` blank (the running means only
//!   see accepted frames).
//! * `summary.json`: written at the start, rewritten at the end, and on an error with `error`.
//! * With `--realtime`: a frame dropped to keep up is a line `{"frame":N,"dropped":true}` in
//!   `regions.jsonl` (no row in `indicators.csv`, no images), and `indicators.csv` gains a
//!   last column `latency_ms`, from the frame's arrival to its result.
//! * `.nettear.lock`: held while a run writes OUT ([`OutputLock`]), removed at its end.
//! * With `confirm.enabled` ([`crate::sites`]): each region in `regions.jsonl` gains
//!   `confirmed` and `site`, `indicators.csv` a last column `confirmed` (% of pixels), and
//!   `sites.json` lists the confirmed sites (written at the end, also when a run stops);
//!   `--save confirmed` writes `confirmed/NNNNNN.png` for every accepted frame.
//! * With `assess.enabled` (issue 13, [`crate::cpu::assessable`]): each region in
//!   `regions.jsonl` gains `edge` (it touches the assessable area's border) and `assessed`
//!   (some pixel of it is inside), `indicators.csv` a last column `assessable` (% of pixels),
//!   the overlay shades what was not assessed, `coverage.png` maps the pass's coverage of the
//!   net ([`crate::coverage`], written at the end), `--save assessable` writes
//!   `assessable/NNNNNN.png`.
//! * On request ([`Save`]): `damage/NNNNNN.png`, `fg/NNNNNN.png` (0/255), `overlay/NNNNNN.png`
//!   ([`super::overlay`](mod@super::overlay)), `stages/NNNNNN_<name>.png`, NNNNNN = input frame index. Skipped
//!   frames have no images: nothing was computed for them.
//!
//! Images and the summary are written atomically (a temporary file in the same folder, then a
//! rename), so a reader or a crash never sees half a file; a temporary file is removed when
//! its write fails, and stray ones of a killed run are removed by the next. A frame's outputs
//! land all or nothing: its images first, then its line in each log, each line written from
//! one buffer; if any of it fails (a full disk), the frame's images are removed and both logs
//! cut back to their last whole line. So the logs can be followed while a run goes on, and a
//! line in them means the frame's images are there.

use std::fmt::Write as _;
use std::fs::{File, OpenOptions};
use std::io::{Read, Seek, SeekFrom, Write};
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
use crate::regions::{Region, RegionAssess};
use crate::sites::{RegionStatus, Site};

use super::input::FrameSource;
use super::overlay::{overlay, overlay_confirmed, shade_unassessed};

/// Which images a run saves per frame (`--save damage,fg,overlay,stages`, or `none`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
pub struct Save {
    pub damage: bool,
    pub fg: bool,
    pub overlay: bool,
    pub stages: bool,
    /// Confirmed damage (issue 9); only with `confirm.enabled`.
    #[serde(skip_serializing_if = "std::ops::Not::not")]
    pub confirmed: bool,
    /// The assessable area (issue 13); only with `assess.enabled`.
    #[serde(skip_serializing_if = "std::ops::Not::not")]
    pub assessable: bool,
}

impl Default for Save {
    /// `damage,overlay`.
    fn default() -> Self {
        Self {
            damage: true,
            fg: false,
            overlay: true,
            stages: false,
            confirmed: false,
            assessable: false,
        }
    }
}

impl Save {
    pub const NONE: Save = Save {
        damage: false,
        fg: false,
        overlay: false,
        stages: false,
        confirmed: false,
        assessable: false,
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
                "confirmed" => save.confirmed = true,
                "assessable" => save.assessable = true,
                "none" => {}
                other => {
                    let kinds = "damage, fg, overlay, stages, confirmed, assessable, none";
                    return Err(format!("unknown image kind {other:?}; choose from {kinds}"));
                }
            }
        }
        Ok(save)
    }
}

/// Sub-folders of OUT holding per-frame images.
const IMAGE_DIRS: [&str; 6] = [
    "damage",
    "fg",
    "overlay",
    "stages",
    "confirmed",
    "assessable",
];

/// The lock file of an output folder.
pub const LOCK_FILE: &str = ".nettear.lock";

/// Exclusive use of an output folder for one run: an OS lock (`flock`) on `OUT/.nettear.lock`,
/// which holds the process id. The OS drops the lock when its process ends, however it ends,
/// so a lock file left by a killed run is stale and taken over; the file is removed when the
/// lock is dropped.
#[derive(Debug)]
pub struct OutputLock {
    path: PathBuf,
    _file: File,
    /// The process id a stale lock file named (a run that was killed), if any.
    pub stale: Option<String>,
}

impl OutputLock {
    /// Takes the lock of `dir` (which must exist), or fails naming the process holding it.
    pub fn acquire(dir: &Path) -> Result<Self> {
        let path = dir.join(LOCK_FILE);
        let context = || format!("cannot lock {}", path.display());
        loop {
            let mut file = OpenOptions::new()
                .read(true)
                .write(true)
                .create(true)
                .truncate(false)
                .open(&path)
                .map_err(|e| Error::io(context(), e))?;
            let mut pid = String::new();
            match file.try_lock() {
                Ok(()) => {}
                Err(std::fs::TryLockError::WouldBlock) => {
                    let _ = file.read_to_string(&mut pid);
                    return Err(Error::Locked {
                        dir: dir.display().to_string(),
                        // Empty only in the instant between its lock and its write.
                        pid: Some(pid.trim())
                            .filter(|p| !p.is_empty())
                            .unwrap_or("unknown")
                            .to_string(),
                        lock: path.display().to_string(),
                    });
                }
                Err(std::fs::TryLockError::Error(e)) => return Err(Error::io(context(), e)),
            }
            // The run before may have removed the file between our open and our lock: then
            // we hold a lock on a file nobody else sees, and must lock the new one.
            if !same_file(&file, &path) {
                continue;
            }
            file.read_to_string(&mut pid)
                .map_err(|e| Error::io(context(), e))?;
            file.set_len(0)
                .and_then(|_| file.seek(SeekFrom::Start(0)))
                .and_then(|_| writeln!(file, "{}", std::process::id()))
                .map_err(|e| Error::io(context(), e))?;
            let stale = Some(pid.trim().to_string()).filter(|p| !p.is_empty());
            return Ok(Self {
                path,
                _file: file,
                stale,
            });
        }
    }
}

impl Drop for OutputLock {
    fn drop(&mut self) {
        // Removed while still locked; the lock itself goes with the file handle after this.
        let _ = std::fs::remove_file(&self.path);
    }
}

#[cfg(unix)]
fn same_file(file: &File, path: &Path) -> bool {
    use std::os::unix::fs::MetadataExt;
    match (file.metadata(), std::fs::metadata(path)) {
        (Ok(a), Ok(b)) => (a.dev(), a.ino()) == (b.dev(), b.ino()),
        _ => false,
    }
}

#[cfg(not(unix))]
fn same_file(_: &File, path: &Path) -> bool {
    path.exists()
}

/// An append-only log of whole lines that can be cut back to its last whole line.
struct Log {
    path: PathBuf,
    file: File,
    /// Bytes of whole lines written.
    len: u64,
}

impl Log {
    fn create(path: PathBuf) -> Result<Self> {
        let file = File::create(&path)
            .map_err(|e| Error::io(format!("cannot create {}", path.display()), e))?;
        Ok(Self { path, file, len: 0 })
    }

    /// Appends one line from one buffer; a short write is cut back off.
    fn append(&mut self, line: &str) -> Result<()> {
        match write_bytes(&mut self.file, line.as_bytes()) {
            Ok(()) => {
                self.len += line.len() as u64;
                Ok(())
            }
            Err(e) => {
                self.cut(self.len);
                Err(Error::io(
                    format!("cannot write {}", self.path.display()),
                    e,
                ))
            }
        }
    }

    /// Cuts the log back to `len` bytes (best effort: this runs after a write failed).
    fn cut(&mut self, len: u64) {
        let _ = self.file.set_len(len);
        let _ = self.file.seek(SeekFrom::Start(len));
        self.len = len;
    }
}

/// An output folder being written.
pub struct OutputDir {
    dir: PathBuf,
    save: Save,
    regions: Log,
    indicators: Log,
    /// Last, so that it is released after everything else is closed.
    lock: OutputLock,
    /// Confirmation is on: the extra column and `sites.json`.
    confirm: bool,
    /// The mesh pitch is on: its columns ([`PITCH_COLUMNS`]).
    pitch: bool,
    /// The assessable stage is on: its column, region marks, `coverage.png`.
    assess: bool,
    /// `--realtime`: the `latency_ms` column.
    latency: bool,
}

/// The optional outputs of a run, beyond the thesis's columns.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Columns {
    /// `confirm.enabled`: the `confirmed` column and `sites.json`.
    pub confirm: bool,
    /// `pitch.enabled`: [`PITCH_COLUMNS`].
    pub pitch: bool,
    /// `assess.enabled`: the `assessable` column, region marks, `coverage.png`.
    pub assess: bool,
    /// `--realtime`: the `latency_ms` column, milliseconds from a frame's arrival (read from
    /// its source) to its result.
    pub latency: bool,
}

impl OutputDir {
    /// Creates OUT (and the image folders asked for), takes its lock ([`OutputLock`]),
    /// removes the files of an earlier run (only names this module writes, temporary files
    /// of a killed run included), and starts both logs.
    pub fn create(dir: &Path, save: Save) -> Result<Self> {
        Self::create_with(dir, save, false)
    }

    /// [`OutputDir::create`]; `confirm` adds the confirmation outputs (module docs).
    pub fn create_with(dir: &Path, save: Save, confirm: bool) -> Result<Self> {
        Self::create_columns(dir, save, confirm, false, false)
    }

    /// [`OutputDir::create_with`]; `pitch` adds the mesh pitch's columns to `indicators.csv`,
    /// `assess` the outputs of the assessable area (module docs).
    pub fn create_columns(
        dir: &Path,
        save: Save,
        confirm: bool,
        pitch: bool,
        assess: bool,
    ) -> Result<Self> {
        let columns = Columns {
            confirm,
            pitch,
            assess,
            latency: false,
        };
        Self::create_for(dir, save, columns)
    }

    /// [`OutputDir::create`] with the optional outputs of `columns` (module docs).
    pub fn create_for(dir: &Path, save: Save, columns: Columns) -> Result<Self> {
        let Columns {
            confirm,
            pitch,
            assess,
            latency,
        } = columns;
        let mkdir = |d: &Path| {
            std::fs::create_dir_all(d)
                .map_err(|e| Error::io(format!("cannot create folder {}", d.display()), e))
        };
        mkdir(dir)?;
        let lock = OutputLock::acquire(dir)?;
        remove_temporary_files(dir)?;
        for sub in IMAGE_DIRS {
            remove_frame_pngs(&dir.join(sub))?;
            remove_temporary_files(&dir.join(sub))?;
        }
        let wanted = [
            save.damage,
            save.fg,
            save.overlay,
            save.stages,
            save.confirmed && confirm,
            save.assessable && assess,
        ];
        for (sub, on) in IMAGE_DIRS.iter().zip(wanted) {
            if on {
                mkdir(&dir.join(sub))?;
            }
        }
        let mut out = Self {
            dir: dir.to_path_buf(),
            save,
            regions: Log::create(dir.join("regions.jsonl"))?,
            indicators: Log::create(dir.join("indicators.csv"))?,
            lock,
            confirm,
            pitch,
            assess,
            latency,
        };
        if confirm {
            remove_file_if_any(&dir.join("sites.json"))?;
        }
        if assess {
            remove_file_if_any(&dir.join("coverage.png"))?;
        }
        let mut header = csv_header();
        if confirm {
            header.insert_str(header.len() - 1, ",confirmed");
        }
        if pitch {
            header.insert_str(header.len() - 1, PITCH_COLUMNS);
        }
        if assess {
            header.insert_str(header.len() - 1, ",assessable");
        }
        if latency {
            header.insert_str(header.len() - 1, ",latency_ms");
        }
        out.indicators.append(&header)?;
        Ok(out)
    }

    /// The lock this run holds.
    pub fn lock(&self) -> &OutputLock {
        &self.lock
    }

    /// Writes everything for one input frame, all or nothing: the images asked for, then a
    /// line in each log. On an error nothing of the frame is left.
    pub fn write_frame(
        &mut self,
        frame: &RgbFrame,
        r: &FrameResult,
        source: &FrameSource,
    ) -> Result<()> {
        self.write_frame_timed(frame, r, source, None)
    }

    /// [`OutputDir::write_frame`] with the frame's latency (ms) for the `latency_ms` column
    /// (left empty without one).
    pub fn write_frame_timed(
        &mut self,
        frame: &RgbFrame,
        r: &FrameResult,
        source: &FrameSource,
        latency_ms: Option<f64>,
    ) -> Result<()> {
        let mut written = Vec::new();
        let logs = (self.regions.len, self.indicators.len);
        let result = self.write_frame_files(frame, r, source, latency_ms, &mut written);
        if result.is_err() {
            for path in &written {
                let _ = std::fs::remove_file(path);
            }
            self.regions.cut(logs.0);
            self.indicators.cut(logs.1);
        }
        result
    }

    fn write_frame_files(
        &mut self,
        frame: &RgbFrame,
        r: &FrameResult,
        source: &FrameSource,
        latency_ms: Option<f64>,
        written: &mut Vec<PathBuf>,
    ) -> Result<()> {
        let name = format!("{:06}.png", r.index);
        let mut image = |path: PathBuf, bytes: Vec<u8>| {
            write_atomic(&path, &bytes)?;
            written.push(path);
            Ok::<_, Error>(())
        };
        if let Some(damage) = &r.damage {
            if self.save.damage {
                image(self.dir.join("damage").join(&name), mask_png(damage))?;
            }
            if self.save.overlay {
                let mut img = match &r.confirmation {
                    Some(c) => overlay_confirmed(frame, damage, &r.regions, c),
                    None => overlay(frame, damage, &r.regions),
                };
                if let Some(area) = &r.assessable {
                    shade_unassessed(&mut img, area);
                }
                image(self.dir.join("overlay").join(&name), rgb_png(&img))?;
            }
        }
        if let (true, Some(c)) = (self.save.confirmed, &r.confirmation) {
            image(
                self.dir.join("confirmed").join(&name),
                mask_png(&c.confirmed),
            )?;
        }
        if let (true, Some(area)) = (self.save.assessable, &r.assessable) {
            image(self.dir.join("assessable").join(&name), mask_png(area))?;
        }
        if let (true, Some(fg)) = (self.save.fg, &r.foreground) {
            image(self.dir.join("fg").join(&name), mask_png(fg))?;
        }
        if let (true, Some(stages)) = (self.save.stages, &r.stages) {
            for (stage, img) in stage_images(stages) {
                let path = self
                    .dir
                    .join("stages")
                    .join(format!("{:06}_{stage}.png", r.index));
                let bytes = png(img.width, img.height, &img.data, ExtendedColorType::L8);
                image(path, bytes)?;
            }
        }
        let status = |i: usize| r.confirmation.as_ref().map(|c| c.regions[i]);
        let assess = |i: usize| r.region_assess.as_ref().map(|a| a[i]);
        let line = RegionsLine {
            frame: r.index,
            source,
            skipped: r.skipped,
            k: r.k,
            regions: r
                .regions
                .iter()
                .enumerate()
                .map(|(i, region)| RegionLine {
                    region,
                    status: status(i),
                    assess: assess(i),
                })
                .collect(),
        };
        let mut json = serde_json::to_string(&line).expect("regions serialise");
        json.push('\n');
        self.regions.append(&json)?;
        let pixels = (frame.width * frame.height) as u64;
        let mut row = csv_row(r, pixels, source);
        if self.confirm {
            let cell = r.confirmation.as_ref().map_or_else(String::new, |c| {
                format!("{:.6}", percent(c.confirmed.count(), pixels))
            });
            row.insert_str(row.len() - 1, &format!(",{cell}"));
        }
        if self.pitch {
            row.insert_str(row.len() - 1, &pitch_cells(r));
        }
        if self.assess {
            let cell = r.assessable.as_ref().map_or_else(String::new, |a| {
                format!("{:.6}", percent(a.count(), pixels))
            });
            row.insert_str(row.len() - 1, &format!(",{cell}"));
        }
        if self.latency {
            let cell = latency_ms.map_or_else(String::new, |ms| format!("{ms:.3}"));
            row.insert_str(row.len() - 1, &format!(",{cell}"));
        }
        self.indicators.append(&row)
    }

    /// Records input frame `index` as dropped (`--realtime` could not keep up with it):
    /// `{"frame":N,"dropped":true}` in `regions.jsonl`; it has no row in `indicators.csv`
    /// and no images.
    pub fn write_dropped(&mut self, index: u64) -> Result<()> {
        self.regions
            .append(&format!("{{\"frame\":{index},\"dropped\":true}}\n"))
    }

    /// Rewrites `sites.json` atomically: `{"sites": [...]}` (format in [`Site`]).
    pub fn write_sites(&self, sites: &[Site]) -> Result<()> {
        #[derive(Serialize)]
        struct File<'a> {
            sites: &'a [Site],
        }
        let mut text = serde_json::to_string_pretty(&File { sites }).expect("sites serialise");
        text.push('\n');
        write_atomic(&self.dir.join("sites.json"), text.as_bytes())
    }

    /// Rewrites `coverage.png`, the pass's coverage map ([`crate::coverage`]).
    pub fn write_coverage(&self, map: &RgbFrame) -> Result<()> {
        write_atomic(&self.dir.join("coverage.png"), &rgb_png(map))
    }

    /// Rewrites `summary.json` atomically. Where that fails (a full disk has no room for
    /// the temporary copy), the file is overwritten in place, so that it still says why the
    /// run stopped.
    pub fn write_summary(&self, summary: &impl Serialize) -> Result<()> {
        write_summary(&self.dir, summary)
    }
}

/// [`OutputDir::write_summary`] for `dir/summary.json`, from any thread while another one
/// writes the frames.
pub fn write_summary(dir: &Path, summary: &impl Serialize) -> Result<()> {
    let mut text = serde_json::to_string_pretty(summary).expect("summary serialises");
    text.push('\n');
    let path = dir.join("summary.json");
    write_atomic(&path, text.as_bytes()).or_else(|e| {
        OpenOptions::new()
            .write(true)
            .truncate(true)
            .open(&path)
            .and_then(|mut f| write_bytes(&mut f, text.as_bytes()))
            .map_err(|_| e)
    })
}

/// Writes all of `bytes`. In unit tests a byte quota ([`tests::QUOTA`]) makes it stop short
/// with "no space left", as a full disk does.
fn write_bytes(w: &mut impl Write, bytes: &[u8]) -> std::io::Result<()> {
    #[cfg(test)]
    if let Some(left) = tests::QUOTA.get() {
        let n = left.min(bytes.len() as u64) as usize;
        tests::QUOTA.set(Some(left - n as u64));
        w.write_all(&bytes[..n])?;
        if n < bytes.len() {
            return Err(std::io::ErrorKind::StorageFull.into());
        }
        return Ok(());
    }
    w.write_all(bytes)
}

/// Removes `.<name>.<pid>.tmp` files that [`write_atomic`] of a killed run left behind.
fn remove_temporary_files(dir: &Path) -> Result<()> {
    let Ok(entries) = std::fs::read_dir(dir) else {
        return Ok(());
    };
    for entry in entries.flatten() {
        let name = entry.file_name();
        let Some(stem) = name
            .to_str()
            .and_then(|n| n.strip_prefix('.'))
            .and_then(|n| n.strip_suffix(".tmp"))
        else {
            continue;
        };
        let pid = stem.rsplit_once('.').map_or("", |(_, pid)| pid);
        if !pid.is_empty() && pid.bytes().all(|b| b.is_ascii_digit()) {
            let path = entry.path();
            std::fs::remove_file(&path)
                .map_err(|e| Error::io(format!("cannot remove old {}", path.display()), e))?;
        }
    }
    Ok(())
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
    source: &'a FrameSource,
    skipped: bool,
    k: Option<u64>,
    regions: Vec<RegionLine<'a>>,
}

/// A region, with `confirmed` and `site` when confirmation is on.
#[derive(Serialize)]
struct RegionLine<'a> {
    #[serde(flatten)]
    region: &'a Region,
    #[serde(flatten)]
    status: Option<RegionStatus>,
    /// `edge` and `assessed`, with the assessable area.
    #[serde(flatten)]
    assess: Option<RegionAssess>,
}

fn remove_file_if_any(path: &Path) -> Result<()> {
    match std::fs::remove_file(path) {
        Err(e) if e.kind() != std::io::ErrorKind::NotFound => Err(Error::io(
            format!("cannot remove old {}", path.display()),
            e,
        )),
        _ => Ok(()),
    }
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

/// `frame,source,skipped,k,update,` then `<indicator>,<indicator>_mean` for every indicator,
/// then the net motion: `motion_dx,motion_dy` in pixels, `motion_confidence` in permille,
/// `motion_lost` (1: no motion known, the stages below held or restarted) and the roll and zoom
/// the evidence is carried with (`motion.similarity`): `motion_roll_deg` in degrees and
/// `motion_zoom_percent` in % a frame, 0 when not measured; all empty on skipped frames.
/// `dropped_<plane>` is 100 when overshoot exclusion dropped the plane, else 0.
pub fn csv_header() -> String {
    let mut h = String::from("frame,source,skipped,k,update");
    for (name, _) in indicator_columns() {
        write!(h, ",{name},{name}_mean").unwrap();
    }
    h.push_str(
        ",motion_dx,motion_dy,motion_confidence,motion_lost,motion_roll_deg,motion_zoom_percent",
    );
    h.push('\n');
    h
}

/// The mesh pitch's columns (`pitch.enabled`): the smoothed pitch in pixels (empty until one
/// is measured) and its confidence in permille, then this frame's own, then the damage
/// disc's radius R in pixels and `radius_auto` (1: R came from the pitch, `damage.radius =
/// "auto"`; 0: the fixed radius or, with "auto", the fallback); empty on skipped frames.
pub const PITCH_COLUMNS: &str =
    ",pitch_px,pitch_confidence,frame_pitch_px,frame_pitch_confidence,radius,radius_auto";

/// The cells of [`PITCH_COLUMNS`].
fn pitch_cells(r: &FrameResult) -> String {
    let px = |p: Option<f64>| p.map(|p| format!("{p:.4}")).unwrap_or_default();
    match (&r.mesh_pitch, &r.counts) {
        (Some(m), Some(c)) => format!(
            ",{},{},{},{},{},{}",
            px(m.pitch_px()),
            m.confidence,
            px(m.frame_pitch_px()),
            m.frame_confidence,
            c.radius,
            c.radius_auto as u8
        ),
        _ => ",,,,,,".into(),
    }
}

/// One row; percentages with six decimals.
pub fn csv_row(r: &FrameResult, pixels: u64, source: &FrameSource) -> String {
    let k = r.k.map(|k| k.to_string()).unwrap_or_default();
    let mut row = format!(
        "{},{},{},{},{}",
        r.index,
        source.csv_cell(),
        r.skipped as u8,
        k,
        r.update as u8
    );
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
        Some(m) => write!(
            row,
            ",{},{},{},{},{:.4},{:.4}",
            m.dx,
            m.dy,
            m.confidence,
            m.lost as u8,
            (m.rotation as f64 / 65536.0).to_degrees(),
            m.scale as f64 * 100.0 / 65536.0
        )
        .unwrap(),
        None => row.push_str(",,,,,,"),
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

/// Writes `bytes` to a temporary file beside `path`, then renames it over `path`; on a
/// failure the temporary file is removed.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<()> {
    let name = path.file_name().unwrap_or_default().to_string_lossy();
    let tmp = path.with_file_name(format!(".{name}.{}.tmp", std::process::id()));
    File::create(&tmp)
        .and_then(|mut f| write_bytes(&mut f, bytes))
        .and_then(|_| std::fs::rename(&tmp, path))
        .map_err(|e| {
            let _ = std::fs::remove_file(&tmp);
            Error::io(format!("cannot write {}", path.display()), e)
        })
}

fn png(width: usize, height: usize, data: &[u8], color: ExtendedColorType) -> Vec<u8> {
    let mut buf = Vec::new();
    PngEncoder::new(&mut buf)
        .write_image(data, width as u32, height as u32, color)
        .expect("PNG encoding into memory");
    buf
}

fn mask_png(mask: &BitMask) -> Vec<u8> {
    png(
        mask.width,
        mask.height,
        &mask.to_luma(),
        ExtendedColorType::L8,
    )
}

fn rgb_png(frame: &RgbFrame) -> Vec<u8> {
    png(
        frame.width,
        frame.height,
        &frame.data,
        ExtendedColorType::Rgb8,
    )
}

/// A mask as an 8-bit PNG, 255 = set.
pub fn write_mask_png(path: &Path, mask: &BitMask) -> Result<()> {
    write_atomic(path, &mask_png(mask))
}

/// An RGB PNG.
pub fn write_rgb_png(path: &Path, frame: &RgbFrame) -> Result<()> {
    write_atomic(path, &rgb_png(frame))
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;
    use crate::contract::Counts;
    use std::cell::Cell;

    thread_local! {
        /// Bytes this thread may still write ([`write_bytes`]); `None` = no limit.
        pub(crate) static QUOTA: Cell<Option<u64>> = const { Cell::new(None) };
    }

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
                // About 0.5° of roll and 1 % of shrinking a frame, in 1/65536.
                rotation: 571,
                scale: -655,
            }),
            mesh_pitch: None,
            regions: Vec::new(),
            damage: None,
            assessable: None,
            region_assess: None,
            foreground: None,
            stages: None,
            confirmation: None,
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
        assert_eq!(columns, 5 + 2 * (3 + 3 * 5 + 1) + 6);
        let file = FrameSource::File("f_0.png".into());
        let accepted = csv_row(&result(0, false), 100, &file);
        assert_eq!(accepted.trim_end().split(',').count(), columns);
        assert!(
            accepted.starts_with("0,f_0.png,0,0,1,0.000000,0.000000,"),
            "{accepted}"
        );
        assert!(
            accepted.ends_with(",-3,7,420,0,0.4992,-0.9995\n"),
            "{accepted}"
        );
        let skipped = csv_row(&result(4, true), 100, &FrameSource::Seconds(0.4));
        let cells: Vec<&str> = skipped.trim_end().split(',').collect();
        assert_eq!(cells.len(), columns);
        assert_eq!(
            &cells[..9],
            ["4", "0.4", "1", "", "0", "", "", "3.000000", ""]
        );
        assert!(cells[9..].iter().all(|c| c.is_empty()));
        let odd = FrameSource::File("a,\"b\".png".into());
        assert_eq!(odd.csv_cell(), "\"a,\"\"b\"\".png\"");
        assert_eq!(FrameSource::None.csv_cell(), "");
    }

    fn scratch(name: &str) -> PathBuf {
        let dir = std::env::temp_dir().join(format!("nettear-{name}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).unwrap();
        dir
    }

    /// A result with a damage mask and a region, as an accepted frame has.
    fn damaged(index: u64) -> FrameResult {
        let damage = BitMask::from_fn(40, 30, |x, y| (5..15).contains(&x) && y < 9);
        FrameResult {
            regions: crate::regions::regions(&damage),
            damage: Some(damage),
            assessable: None,
            region_assess: None,
            foreground: Some(BitMask::from_fn(40, 30, |x, _| x == 3)),
            ..result(index, false)
        }
    }

    /// Every whole line of a log; panics on a torn last line.
    fn whole_lines(path: &Path) -> Vec<String> {
        let text = std::fs::read_to_string(path).unwrap();
        assert!(
            text.is_empty() || text.ends_with('\n'),
            "torn line in {path:?}"
        );
        text.lines().map(str::to_string).collect()
    }

    fn files_in(dir: &Path) -> Vec<String> {
        let mut names: Vec<String> = std::fs::read_dir(dir)
            .map(|d| {
                d.flatten()
                    .map(|e| e.file_name().to_string_lossy().into_owned())
                    .collect()
            })
            .unwrap_or_default();
        names.sort();
        names
    }

    /// A full disk at every byte offset of a run: each frame lands whole (its images and a
    /// line in each log) or not at all, no log ends in a torn line and no temporary file is
    /// left; the summary can still be written where the frame's bytes were freed.
    #[test]
    fn a_full_disk_at_any_point_leaves_whole_frames() {
        let frame = RgbFrame::new(40, 30, vec![77; 40 * 30 * 3]);
        let save = Save {
            fg: true,
            ..Save::default()
        };
        let dir = scratch("full-disk");
        // Bytes one run of three frames writes, to find every point it can stop at.
        let total = {
            let mut out = OutputDir::create(&dir, save).unwrap();
            QUOTA.set(Some(u64::MAX));
            for i in 0..3 {
                out.write_frame(&frame, &damaged(i), &FrameSource::None)
                    .unwrap();
            }
            u64::MAX - QUOTA.take().unwrap()
        };
        for quota in (0..=total).step_by(97).chain([total - 1]) {
            let mut out = OutputDir::create(&dir, save).unwrap();
            QUOTA.set(Some(quota));
            let mut done = 0;
            for i in 0..3 {
                match out.write_frame(&frame, &damaged(i), &FrameSource::Seconds(i as f64)) {
                    Ok(()) => done += 1,
                    Err(e) => {
                        assert!(e.to_string().contains("cannot write"), "{e}");
                        break;
                    }
                }
            }
            QUOTA.set(None);
            if quota == total - 1 {
                assert_eq!(done, 2, "one byte short: the last frame is dropped whole");
            }
            let regions = whole_lines(&dir.join("regions.jsonl"));
            let csv = whole_lines(&dir.join("indicators.csv"));
            assert_eq!(regions.len(), done, "quota {quota}");
            assert_eq!(csv.len(), done + 1, "quota {quota}: header and rows");
            let want: Vec<String> = (0..done).map(|i| format!("{i:06}.png")).collect();
            for sub in ["damage", "overlay", "fg"] {
                assert_eq!(files_in(&dir.join(sub)), want, "quota {quota}: {sub}");
            }
            let tmp: Vec<_> = files_in(&dir)
                .into_iter()
                .filter(|n| n.ends_with(".tmp"))
                .collect();
            assert!(tmp.is_empty(), "quota {quota}: {tmp:?}");
            out.write_summary(&serde_json::json!({ "done": done }))
                .unwrap();
        }
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn old_temporary_files_are_removed_and_others_kept() {
        let dir = scratch("old-tmp");
        std::fs::create_dir_all(dir.join("damage")).unwrap();
        for name in [
            ".summary.json.123.tmp",
            "damage/.000001.png.9.tmp",
            "mine.tmp",
        ] {
            std::fs::write(dir.join(name), "x").unwrap();
        }
        let _out = OutputDir::create(&dir, Save::default()).unwrap();
        assert!(!dir.join(".summary.json.123.tmp").exists());
        assert!(!dir.join("damage/.000001.png.9.tmp").exists());
        assert!(dir.join("mine.tmp").exists(), "not ours: kept");
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn a_second_writer_is_refused_and_a_stale_lock_taken_over() {
        let dir = scratch("lock");
        let first = OutputDir::create(&dir, Save::NONE).unwrap();
        let pid = std::fs::read_to_string(dir.join(LOCK_FILE)).unwrap();
        assert_eq!(pid.trim(), std::process::id().to_string());
        let err = OutputDir::create(&dir, Save::NONE)
            .err()
            .unwrap()
            .to_string();
        assert!(err.contains(&dir.display().to_string()), "{err}");
        assert!(
            err.contains(&format!("process {}", std::process::id())),
            "{err}"
        );
        drop(first);
        assert!(!dir.join(LOCK_FILE).exists(), "removed at the end");
        // A lock file nobody holds (its run was killed) is stale.
        std::fs::write(dir.join(LOCK_FILE), "999999999\n").unwrap();
        let out = OutputDir::create(&dir, Save::NONE).unwrap();
        assert_eq!(out.lock().stale.as_deref(), Some("999999999"));
        drop(out);
        std::fs::remove_dir_all(&dir).unwrap();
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
