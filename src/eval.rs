//! Scoring damage masks against ground truth (e.g. from [`crate::synth`]).
//!
//! Three views of one result, because they answer different questions:
//!
//! * **pixel IoU**, Σ|GT ∩ P| / Σ|GT ∪ P| over all evaluated frames: how well the outline fits;
//! * **tear recall**: of the ground-truth 8-connected components (one per tear and frame), the
//!   share covered at least [`MIN_COVERAGE_PERCENT`] % by predicted pixels: would an operator
//!   have been shown the tear? (Detected damage is the part of a hole that holds the disc, so
//!   it is usually smaller than the hole; a low bar is the fair one.)
//! * **region precision**: of the predicted 8-connected regions (what [`crate::regions`]
//!   reports), the share touching any ground-truth pixel; the others are **false regions**,
//!   also given per 100 frames (fish, segmentation gaps).
//!
//! A ratio whose denominator is 0 (no union, no tear, no predicted region) is undefined and
//! reported as `None` (`null` in JSON, `n/a` in text); the raw counts are always there.

use std::collections::BTreeMap;
use std::fmt;
use std::path::{Path, PathBuf};

use serde::Serialize;

use crate::error::{Error, Result};
use crate::frame::BitMask;
use crate::regions::{labelled_regions, UNLABELLED};

/// A ground-truth component counts as found when at least this share of it is predicted.
pub const MIN_COVERAGE_PERCENT: u64 = 20;

/// Accumulates per-frame comparisons; [`Evaluator::report`] summarises them.
#[derive(Clone, Debug, Default)]
pub struct Evaluator {
    frames: u64,
    missing: u64,
    intersection: u64,
    union: u64,
    gt_pixels: u64,
    pred_pixels: u64,
    gt_components: u64,
    recalled: u64,
    pred_regions: u64,
    true_regions: u64,
}

/// The scores and the counts behind them.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct EvalReport {
    /// Frames compared.
    pub frames: u64,
    /// Ground-truth frames without a prediction (not compared; e.g. skipped duplicates).
    pub missing_frames: u64,
    /// Frames ignored at the start (background warm-up); set by [`evaluate_dirs`].
    pub warmup_frames: u64,
    /// Prediction files without a ground-truth file (ignored); set by [`evaluate_dirs`].
    pub unmatched_predictions: u64,
    pub pixel_iou: Option<f64>,
    pub tear_recall: Option<f64>,
    pub region_precision: Option<f64>,
    pub false_regions_per_100_frames: Option<f64>,
    pub intersection_pixels: u64,
    pub union_pixels: u64,
    pub gt_pixels: u64,
    pub predicted_pixels: u64,
    pub gt_components: u64,
    pub recalled_components: u64,
    pub predicted_regions: u64,
    pub true_regions: u64,
    pub false_regions: u64,
}

fn ratio(num: u64, den: u64) -> Option<f64> {
    (den > 0).then(|| num as f64 / den as f64)
}

impl Evaluator {
    pub fn new() -> Self {
        Self::default()
    }

    /// Compares one frame's prediction with its ground truth; the sizes must agree.
    pub fn add(&mut self, gt: &BitMask, pred: &BitMask) -> Result<()> {
        if (gt.width, gt.height) != (pred.width, pred.height) {
            return Err(Error::Eval(format!(
                "ground truth is {}x{} but the prediction is {}x{}",
                gt.width, gt.height, pred.width, pred.height
            )));
        }
        let (gt_labels, gt_regions) = labelled_regions(gt);
        let (pred_labels, pred_regions) = labelled_regions(pred);
        let mut covered = vec![0u64; gt_regions.len()];
        let mut touched = vec![false; pred_regions.len()];
        for y in 0..gt.height {
            for wx in 0..gt.stride {
                let i = y * gt.stride + wx;
                let (g, p) = (gt.words[i], pred.words[i]);
                self.intersection += (g & p).count_ones() as u64;
                self.union += (g | p).count_ones() as u64;
                let mut both = g & p;
                while both != 0 {
                    let px = y * gt.width + wx * 32 + both.trailing_zeros() as usize;
                    both &= both - 1;
                    debug_assert!(gt_labels[px] != UNLABELLED && pred_labels[px] != UNLABELLED);
                    covered[gt_labels[px] as usize] += 1;
                    touched[pred_labels[px] as usize] = true;
                }
            }
        }
        self.frames += 1;
        self.gt_pixels += gt.count();
        self.pred_pixels += pred.count();
        self.gt_components += gt_regions.len() as u64;
        self.recalled += gt_regions
            .iter()
            .zip(&covered)
            .filter(|(r, &c)| 100 * c >= MIN_COVERAGE_PERCENT * r.area)
            .count() as u64;
        self.pred_regions += pred_regions.len() as u64;
        self.true_regions += touched.iter().filter(|&&t| t).count() as u64;
        Ok(())
    }

    /// Records a ground-truth frame that has no prediction.
    pub fn add_missing(&mut self) {
        self.missing += 1;
    }

    pub fn report(&self) -> EvalReport {
        let false_regions = self.pred_regions - self.true_regions;
        EvalReport {
            frames: self.frames,
            missing_frames: self.missing,
            warmup_frames: 0,
            unmatched_predictions: 0,
            pixel_iou: ratio(self.intersection, self.union),
            tear_recall: ratio(self.recalled, self.gt_components),
            region_precision: ratio(self.true_regions, self.pred_regions),
            false_regions_per_100_frames: ratio(100 * false_regions, self.frames),
            intersection_pixels: self.intersection,
            union_pixels: self.union,
            gt_pixels: self.gt_pixels,
            predicted_pixels: self.pred_pixels,
            gt_components: self.gt_components,
            recalled_components: self.recalled,
            predicted_regions: self.pred_regions,
            true_regions: self.true_regions,
            false_regions,
        }
    }
}

impl EvalReport {
    pub fn to_json(&self) -> String {
        serde_json::to_string_pretty(self).expect("report serialises")
    }
}

impl fmt::Display for EvalReport {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let r = |v: Option<f64>| v.map_or_else(|| "n/a".to_string(), |v| format!("{v:.3}"));
        writeln!(
            f,
            "frames evaluated   {} (warm-up skipped {}, without prediction {}, predictions without ground truth {})",
            self.frames, self.warmup_frames, self.missing_frames, self.unmatched_predictions
        )?;
        writeln!(
            f,
            "pixel IoU          {} ({} / {} px; ground truth {} px, predicted {} px)",
            r(self.pixel_iou),
            self.intersection_pixels,
            self.union_pixels,
            self.gt_pixels,
            self.predicted_pixels
        )?;
        writeln!(
            f,
            "tear recall        {} ({} of {} ground-truth components ≥ {MIN_COVERAGE_PERCENT} % covered)",
            r(self.tear_recall),
            self.recalled_components,
            self.gt_components
        )?;
        writeln!(
            f,
            "region precision   {} ({} of {} predicted regions touch ground truth)",
            r(self.region_precision),
            self.true_regions,
            self.predicted_regions
        )?;
        write!(
            f,
            "false regions      {} ({} per 100 frames)",
            self.false_regions,
            self.false_regions_per_100_frames
                .map_or_else(|| "n/a".to_string(), |v| format!("{v:.2}"))
        )
    }
}

/// A tear in the ground truth followed over frames: its components linked by overlapping
/// boxes from one frame to the next (tears lie apart on the net, so two never link).
#[derive(Clone, Debug, Default)]
struct TrueTear {
    /// Per frame it is visible in: (frame, box, area, pixels covered by the prediction,
    /// box clear of the frame border).
    frames: Vec<(u64, [usize; 4], u64, u64, bool)>,
}

/// Scores confirmed damage and sites against ground truth (issue 9): per tear, when it was
/// confirmed, how many of its later frames show it, and how many sites it got.
#[derive(Clone, Debug, Default)]
pub struct SiteEvaluator {
    tears: Vec<TrueTear>,
    /// Tears seen in the last frame, with their boxes there.
    last: Vec<(usize, [usize; 4])>,
    /// Frames added.
    frames: u64,
}

/// A site as `sites.json` lists it (the fields scoring needs).
#[derive(Clone, Debug, PartialEq, serde::Deserialize)]
pub struct SiteRecord {
    pub id: u32,
    pub best_frame: u64,
    pub bbox: [usize; 4],
    pub confirmed_frame: u64,
}

/// Site scores and the counts behind them.
#[derive(Clone, Debug, Default, PartialEq, Serialize)]
pub struct SiteReport {
    /// Tears visible in at least [`MIN_SITE_FRAMES`] frames.
    pub tears: u64,
    /// Of those, tears with at least one site.
    pub found: u64,
    pub site_recall: Option<f64>,
    pub sites: u64,
    /// Sites meeting no tear.
    pub false_sites: u64,
    /// Sites beyond the first per tear, summed.
    pub duplicate_sites: u64,
    /// Sites meeting two or more of the tears (one alert for several tears).
    pub merged_sites: u64,
    /// Frames after each tear's confirmation in which it is ≥ [`MIN_COVERAGE_PERCENT`] %
    /// covered, over those in which it is visible.
    pub recall_after_confirmation: Option<f64>,
    pub frames_after_confirmation: u64,
    pub covered_after_confirmation: u64,
    /// Per tear seen in full view: accepted frames from the first full view (box clear of
    /// the border) to the first covered frame (0 = at once); a tear never covered after it
    /// came into full view counts as `None`.
    pub latency: Vec<Option<u64>>,
}

/// A tear visible for fewer frames need not become a site.
pub const MIN_SITE_FRAMES: usize = 8;

fn boxes_meet(a: &[usize; 4], b: &[usize; 4]) -> bool {
    a[0] <= b[2] && b[0] <= a[2] && a[1] <= b[3] && b[1] <= a[3]
}

impl SiteEvaluator {
    pub fn new() -> Self {
        Self::default()
    }

    /// One accepted frame: its ground truth and its confirmed damage (same size).
    pub fn add(&mut self, frame: u64, gt: &BitMask, confirmed: &BitMask) -> Result<()> {
        if (gt.width, gt.height) != (confirmed.width, confirmed.height) {
            return Err(Error::Input(format!(
                "ground truth is {}x{} but the confirmed mask is {}x{}",
                gt.width, gt.height, confirmed.width, confirmed.height
            )));
        }
        self.frames += 1;
        let (labels, comps) = labelled_regions(gt);
        let mut covered = vec![0u64; comps.len()];
        for (i, &l) in labels.iter().enumerate() {
            if l != UNLABELLED && confirmed.get(i % gt.width, i / gt.width) {
                covered[l as usize] += 1;
            }
        }
        // Components of one tear in this frame: those meeting the same tear's last box. A
        // component meeting several goes to the oldest: a piece of a tear cut off for a frame
        // (a fish over it) starts a track of its own, and the tear must not continue as that
        // one when the piece joins it again.
        let mut now: Vec<(usize, [usize; 4], u64, u64)> = Vec::new();
        for (c, cov) in comps.iter().zip(&covered) {
            let tear = self
                .last
                .iter()
                .filter(|(_, b)| boxes_meet(b, &c.bbox))
                .map(|&(t, _)| t)
                .min()
                .or_else(|| {
                    now.iter()
                        .filter(|n| boxes_meet(&n.1, &c.bbox))
                        .map(|n| n.0)
                        .min()
                });
            let tear = tear.unwrap_or_else(|| {
                self.tears.push(TrueTear::default());
                self.tears.len() - 1
            });
            match now.iter_mut().find(|n| n.0 == tear) {
                Some(n) => {
                    n.1 = [
                        n.1[0].min(c.bbox[0]),
                        n.1[1].min(c.bbox[1]),
                        n.1[2].max(c.bbox[2]),
                        n.1[3].max(c.bbox[3]),
                    ];
                    n.2 += c.area;
                    n.3 += cov;
                }
                None => now.push((tear, c.bbox, c.area, *cov)),
            }
        }
        for &(t, b, area, cov) in &now {
            let clear = b[0] > 0 && b[1] > 0 && b[2] + 1 < gt.width && b[3] + 1 < gt.height;
            self.tears[t].frames.push((frame, b, area, cov, clear));
        }
        self.last = now.iter().map(|n| (n.0, n.1)).collect();
        Ok(())
    }

    /// The scores, given the run's sites.
    pub fn report(&self, sites: &[SiteRecord]) -> SiteReport {
        let mut r = SiteReport {
            sites: sites.len() as u64,
            ..SiteReport::default()
        };
        let mut matched = vec![false; sites.len()];
        // Per site, the tears (visible ≥ MIN_SITE_FRAMES frames) it meets.
        let mut tears_met = vec![0u64; sites.len()];
        let covered =
            |f: &(u64, [usize; 4], u64, u64, bool)| 100 * f.3 >= MIN_COVERAGE_PERCENT * f.2;
        for tear in &self.tears {
            let mut mine = 0u64;
            let long = tear.frames.len() >= MIN_SITE_FRAMES;
            for ((s, m), n) in sites.iter().zip(matched.iter_mut()).zip(&mut tears_met) {
                let meets = tear
                    .frames
                    .iter()
                    .any(|f| f.0 == s.best_frame && boxes_meet(&f.1, &s.bbox));
                if meets {
                    *m = true;
                    mine += 1;
                    *n += long as u64;
                }
            }
            if !long {
                continue;
            }
            r.tears += 1;
            r.found += (mine > 0) as u64;
            r.duplicate_sites += mine.saturating_sub(1);
            if let Some(first) = tear.frames.iter().position(covered) {
                let after = &tear.frames[first..];
                r.frames_after_confirmation += after.len() as u64;
                r.covered_after_confirmation += after.iter().filter(|f| covered(f)).count() as u64;
            }
            if let Some(full) = tear.frames.iter().position(|f| f.4) {
                r.latency.push(
                    tear.frames[full..]
                        .iter()
                        .position(covered)
                        .map(|d| d as u64),
                );
            }
        }
        r.false_sites = matched.iter().filter(|&&m| !m).count() as u64;
        r.merged_sites = tears_met.iter().filter(|&&n| n >= 2).count() as u64;
        r.site_recall = ratio(r.found, r.tears);
        r.recall_after_confirmation =
            ratio(r.covered_after_confirmation, r.frames_after_confirmation);
        r
    }
}

impl fmt::Display for SiteReport {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let r = |v: Option<f64>| v.map_or_else(|| "n/a".to_string(), |v| format!("{v:.3}"));
        let latency: Vec<String> = self
            .latency
            .iter()
            .map(|l| l.map_or_else(|| "never".to_string(), |l| l.to_string()))
            .collect();
        writeln!(
            f,
            "site recall        {} ({} of {} tears visible ≥ {MIN_SITE_FRAMES} frames have a site)",
            r(self.site_recall),
            self.found,
            self.tears
        )?;
        writeln!(
            f,
            "sites              {} ({} false, {} duplicates, {} for several tears)",
            self.sites, self.false_sites, self.duplicate_sites, self.merged_sites
        )?;
        writeln!(
            f,
            "recall after conf. {} ({} of {} tear frames from each tear's confirmation on)",
            r(self.recall_after_confirmation),
            self.covered_after_confirmation,
            self.frames_after_confirmation
        )?;
        write!(
            f,
            "confirmation lag   [{}] accepted frames after full view",
            latency.join(", ")
        )
    }
}

/// Reads `sites.json` of a detect run.
pub fn read_sites(path: &Path) -> Result<Vec<SiteRecord>> {
    #[derive(serde::Deserialize)]
    struct File {
        sites: Vec<SiteRecord>,
    }
    let text = std::fs::read_to_string(path)
        .map_err(|e| Error::io(format!("cannot read {}", path.display()), e))?;
    let file: File = serde_json::from_str(&text)
        .map_err(|e| Error::Input(format!("{}: {e}", path.display())))?;
    Ok(file.sites)
}

/// [`SiteEvaluator`] over folders: ground truth and confirmed masks matched by frame number
/// (frames below `skip` are still followed, only not scored in the pixel report), and the
/// sites of `sites.json`.
pub fn evaluate_sites(gt: &Path, confirmed: &Path, sites: &Path) -> Result<SiteReport> {
    let gt_files = numbered_pngs(gt, "ground-truth")?;
    let pred_files = numbered_pngs(confirmed, "confirmed")?;
    let mut eval = SiteEvaluator::new();
    for (&n, gt_path) in &gt_files {
        if let Some(p) = pred_files.get(&n) {
            eval.add(
                n,
                &read_mask(gt_path, "ground-truth")?,
                &read_mask(p, "confirmed")?,
            )
            .map_err(|e| Error::Input(format!("frame {}: {e}", p.display())))?;
        }
    }
    if eval.frames == 0 {
        return Err(Error::Input(format!(
            "no ground-truth frame in {} has a confirmed mask in {}",
            gt.display(),
            confirmed.display()
        )));
    }
    Ok(eval.report(&read_sites(sites)?))
}

/// The frame number of a file named `<digits>.png` (e.g. `000042.png` → 42).
pub(crate) fn frame_number(path: &Path) -> Option<u64> {
    let name = path.file_name()?.to_str()?;
    let digits = name.strip_suffix(".png")?;
    if digits.is_empty() || !digits.bytes().all(|b| b.is_ascii_digit()) {
        return None;
    }
    digits.parse().ok()
}

/// The numbered PNGs of a folder, by frame number.
fn numbered_pngs(dir: &Path, what: &str) -> Result<BTreeMap<u64, PathBuf>> {
    if !dir.is_dir() {
        return Err(Error::Eval(format!(
            "{what} folder {} does not exist",
            dir.display()
        )));
    }
    let entries =
        std::fs::read_dir(dir).map_err(|e| Error::io(format!("reading {}", dir.display()), e))?;
    let mut out = BTreeMap::new();
    for entry in entries {
        let path = entry
            .map_err(|e| Error::io(format!("reading {}", dir.display()), e))?
            .path();
        if let Some(n) = frame_number(&path) {
            out.insert(n, path);
        }
    }
    Ok(out)
}

/// Reads a mask PNG: 8-bit grey holding only 0 and 255 (what `detect` and `synth` write).
/// Anything else (an RGB overlay, a grey stage image) is refused, naming the folder, rather
/// than scored as if every non-zero pixel were set.
fn read_mask(path: &Path, what: &str) -> Result<BitMask> {
    let img = image::open(path).map_err(|e| Error::Eval(format!("{}: {e}", path.display())))?;
    let (w, h) = (img.width() as usize, img.height() as usize);
    let folder = path.parent().unwrap_or(Path::new(".")).display();
    let name = path.file_name().unwrap_or_default().to_string_lossy();
    let wrong = |why: String| {
        Error::Eval(format!(
            "the {what} folder {folder} does not look like damage masks: {name} {why}; a mask \
             is an 8-bit grey PNG of 0 and 255 (OUT/damage, not OUT/overlay)"
        ))
    };
    let image::DynamicImage::ImageLuma8(grey) = img else {
        return Err(wrong(format!("is {:?}, not 8-bit grey", img.color())));
    };
    if let Some((x, y, p)) = grey
        .enumerate_pixels()
        .find(|(_, _, p)| !matches!(p.0[0], 0 | 255))
    {
        return Err(wrong(format!(
            "has the grey value {} at ({x}, {y})",
            p.0[0]
        )));
    }
    Ok(BitMask::from_luma(w, h, grey.as_raw()))
}

/// Scores the masks in `pred` against those in `gt`, both folders of `NNNNNN.png` (8-bit,
/// non-zero = set) matched by frame number; other files are ignored.
///
/// * Frames numbered below `skip` are ignored (background warm-up).
/// * A ground-truth frame without a prediction is not compared but counted in
///   [`EvalReport::missing_frames`]: the pipeline writes no mask for a frame it skips as a
///   duplicate, and a duplicate's ground truth repeats the frame before it, so leaving it out
///   loses nothing; a large count points at a broken or mismatched run instead.
/// * Predictions without ground truth are counted in [`EvalReport::unmatched_predictions`].
///
/// Errors: a missing folder, no ground-truth frame at or after `skip`, no prediction for any of
/// them, an unreadable file, or a prediction whose size differs from its ground truth.
pub fn evaluate_dirs(gt: &Path, pred: &Path, skip: usize) -> Result<EvalReport> {
    let gt_files = numbered_pngs(gt, "ground-truth")?;
    let pred_files = numbered_pngs(pred, "prediction")?;
    if gt_files.is_empty() {
        return Err(Error::Eval(format!(
            "no NNNNNN.png masks in {}",
            gt.display()
        )));
    }
    let skip = skip as u64;
    let mut eval = Evaluator::new();
    let mut warmup = 0;
    for (&n, gt_path) in &gt_files {
        if n < skip {
            warmup += 1;
            continue;
        }
        let Some(pred_path) = pred_files.get(&n) else {
            eval.add_missing();
            continue;
        };
        let (g, p) = (
            read_mask(gt_path, "ground-truth")?,
            read_mask(pred_path, "prediction")?,
        );
        eval.add(&g, &p).map_err(|e| match e {
            Error::Eval(m) => Error::Eval(format!("{}: {m}", pred_path.display())),
            other => other,
        })?;
    }
    let mut report = eval.report();
    report.warmup_frames = warmup;
    report.unmatched_predictions = pred_files
        .keys()
        .filter(|n| !gt_files.contains_key(n))
        .count() as u64;
    if report.frames == 0 {
        return Err(Error::Eval(if report.missing_frames == 0 {
            format!(
                "all {} ground-truth frames in {} are below skip = {skip}",
                gt_files.len(),
                gt.display()
            )
        } else {
            format!(
                "none of the {} ground-truth frames from {skip} on has a prediction in {}",
                report.missing_frames,
                pred.display()
            )
        }));
    }
    Ok(report)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A w×h mask with the given inclusive rectangles set.
    fn rects(w: usize, h: usize, rs: &[[usize; 4]]) -> BitMask {
        BitMask::from_fn(w, h, |x, y| {
            rs.iter()
                .any(|r| (r[0]..=r[2]).contains(&x) && (r[1]..=r[3]).contains(&y))
        })
    }

    fn score(pairs: &[(BitMask, BitMask)]) -> EvalReport {
        let mut e = Evaluator::new();
        for (g, p) in pairs {
            e.add(g, p).unwrap();
        }
        e.report()
    }

    /// One site whose box takes in two tears is one alert for both: counted as merged, while
    /// both tears count as found; a site per tear is not.
    #[test]
    fn a_site_over_two_tears_is_merged() {
        let gt = rects(100, 60, &[[5, 5, 20, 20], [60, 30, 80, 50]]);
        let mut e = SiteEvaluator::new();
        for _ in 0..MIN_SITE_FRAMES {
            e.add(0, &gt, &gt).unwrap();
        }
        let site = |id, bbox| SiteRecord {
            id,
            best_frame: 0,
            bbox,
            confirmed_frame: 0,
        };
        let one = e.report(&[site(0, [5, 5, 80, 50])]);
        assert_eq!(
            (one.found, one.duplicate_sites, one.merged_sites),
            (2, 0, 1)
        );
        let two = e.report(&[site(0, [5, 5, 20, 20]), site(1, [60, 30, 80, 50])]);
        assert_eq!(
            (two.found, two.duplicate_sites, two.merged_sites),
            (2, 0, 0)
        );
    }

    /// A piece of a tear cut off for one frame (a fish over the tear) and joined again the
    /// next is one tear, not a second one that the tear then continues as (`rolling` seed 1
    /// scored 3 tears for 2): the joined component goes to the older track.
    #[test]
    fn a_piece_cut_off_for_a_frame_stays_part_of_its_tear() {
        let (w, h) = (100, 60);
        let tear = rects(w, h, &[[10, 20, 40, 50]]);
        let cut = rects(w, h, &[[10, 20, 40, 50], [12, 10, 16, 14]]);
        let joined = rects(w, h, &[[10, 10, 40, 50]]);
        let mut e = SiteEvaluator::new();
        let frames = [tear.clone(), tear, cut]
            .into_iter()
            .chain(std::iter::repeat_n(joined, MIN_SITE_FRAMES));
        for (i, gt) in frames.enumerate() {
            e.add(i as u64, &gt, &gt).unwrap();
        }
        let site = SiteRecord {
            id: 0,
            best_frame: 0,
            bbox: [10, 20, 40, 50],
            confirmed_frame: 0,
        };
        let r = e.report(&[site]);
        assert_eq!((r.tears, r.found, r.false_sites), (1, 1, 0));
    }

    #[test]
    fn perfect_prediction_scores_one() {
        let gt = rects(70, 40, &[[2, 3, 20, 30], [40, 5, 65, 12]]);
        let r = score(&[(gt.clone(), gt.clone()), (gt.clone(), gt)]);
        assert_eq!(
            (r.pixel_iou, r.tear_recall, r.region_precision),
            (Some(1.0), Some(1.0), Some(1.0))
        );
        assert_eq!(
            (r.gt_components, r.recalled_components, r.false_regions),
            (4, 4, 0)
        );
        assert_eq!(r.false_regions_per_100_frames, Some(0.0));
    }

    #[test]
    fn empty_prediction_recalls_nothing() {
        let gt = rects(40, 30, &[[5, 5, 20, 20]]);
        let r = score(&[(gt, BitMask::new(40, 30))]);
        assert_eq!(
            (r.pixel_iou, r.tear_recall, r.region_precision),
            (Some(0.0), Some(0.0), None)
        );
        assert_eq!((r.gt_components, r.predicted_regions), (1, 0));
    }

    #[test]
    fn a_blob_away_from_the_truth_is_one_false_region() {
        let gt = rects(64, 40, &[[2, 2, 11, 11]]);
        let pred = rects(64, 40, &[[2, 2, 11, 11], [40, 20, 45, 30]]);
        let r = score(&[(gt.clone(), pred), (gt.clone(), gt)]);
        assert_eq!(
            (r.predicted_regions, r.true_regions, r.false_regions),
            (3, 2, 1)
        );
        assert_eq!(r.region_precision, Some(2.0 / 3.0));
        assert_eq!(r.false_regions_per_100_frames, Some(50.0));
        assert_eq!(r.tear_recall, Some(1.0));
        assert_eq!(r.pixel_iou, Some(200.0 / 266.0));
    }

    #[test]
    fn recall_needs_twenty_percent_coverage() {
        // A 10×10 component; the prediction covers 19 or 20 of its pixels (and 5 outside,
        // in the same predicted region, so precision stays 1).
        let gt = rects(40, 20, &[[5, 5, 14, 14]]);
        let cover = |n: usize| {
            BitMask::from_fn(40, 20, |x, y| {
                let inside = (5..15).contains(&x) && (5..15).contains(&y);
                inside && (y - 5) * 10 + (x - 5) < n || x == 15 && (5..10).contains(&y)
            })
        };
        let low = score(&[(gt.clone(), cover(19))]);
        assert_eq!(
            (low.recalled_components, low.region_precision),
            (0, Some(1.0))
        );
        let enough = score(&[(gt, cover(20))]);
        assert_eq!(
            (enough.recalled_components, enough.tear_recall),
            (1, Some(1.0))
        );
    }

    #[test]
    fn nothing_to_find_and_nothing_found_is_undefined_not_perfect() {
        let r = score(&[(BitMask::new(8, 8), BitMask::new(8, 8))]);
        assert_eq!(
            (r.pixel_iou, r.tear_recall, r.region_precision),
            (None, None, None)
        );
        assert_eq!(r.false_regions_per_100_frames, Some(0.0));
        assert!(r.to_string().contains("n/a"));
        let json: serde_json::Value = serde_json::from_str(&r.to_json()).unwrap();
        assert!(json["pixel_iou"].is_null() && json["frames"] == 1);
    }

    #[test]
    fn size_mismatch_is_an_error() {
        assert!(Evaluator::new()
            .add(&BitMask::new(8, 8), &BitMask::new(9, 8))
            .is_err());
    }

    fn write_masks(dir: &Path, masks: &[(u64, BitMask)]) {
        std::fs::create_dir_all(dir).unwrap();
        for (n, m) in masks {
            image::save_buffer(
                dir.join(format!("{n:06}.png")),
                &m.to_luma(),
                m.width as u32,
                m.height as u32,
                image::ExtendedColorType::L8,
            )
            .unwrap();
        }
    }

    #[test]
    fn folders_are_matched_by_frame_number() {
        let root = std::env::temp_dir().join(format!("nettear-eval-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&root);
        let (gt, pred) = (root.join("gt"), root.join("pred"));
        let blob = rects(32, 16, &[[4, 4, 12, 12]]);
        let empty = BitMask::new(32, 16);
        // Frame 0 is warm-up; frame 2 has no prediction; frame 7 has no ground truth.
        write_masks(
            &gt,
            &[
                (0, blob.clone()),
                (1, blob.clone()),
                (2, blob.clone()),
                (3, blob.clone()),
            ],
        );
        write_masks(
            &pred,
            &[(0, empty.clone()), (1, blob.clone()), (3, empty), (7, blob)],
        );
        std::fs::write(gt.join("notes.txt"), "ignored").unwrap();
        let r = evaluate_dirs(&gt, &pred, 1).unwrap();
        assert_eq!(
            (
                r.frames,
                r.warmup_frames,
                r.missing_frames,
                r.unmatched_predictions
            ),
            (2, 1, 1, 1)
        );
        assert_eq!((r.gt_components, r.recalled_components), (2, 1));

        let err = |g: &Path, p: &Path, skip| evaluate_dirs(g, p, skip).unwrap_err().to_string();
        assert!(err(&root.join("nope"), &pred, 0).contains("does not exist"));
        assert!(err(&gt, &root.join("nope"), 0).contains("does not exist"));
        assert!(err(&gt, &pred, 10).contains("below skip"));
        let blank = root.join("blank");
        std::fs::create_dir_all(&blank).unwrap();
        assert!(err(&blank, &pred, 0).contains("no NNNNNN.png"));
        assert!(err(&gt, &blank, 0).contains("has a prediction"));
        write_masks(&root.join("small"), &[(1, BitMask::new(16, 16))]);
        let small = err(&gt, &root.join("small"), 0);
        assert!(
            small.contains("32x16") && small.contains("000001.png"),
            "{small}"
        );
        assert!(!small.contains("input:"), "{small}");
        std::fs::remove_dir_all(&root).unwrap();
    }

    /// Overlays (RGB) or grey images that are not 0/255 are refused, naming the folder;
    /// before, an overlay folder as the prediction scored recall 1.0 and precision 1.0.
    #[test]
    fn images_that_are_not_masks_are_refused() {
        let root = std::env::temp_dir().join(format!("nettear-notmask-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&root);
        let gt = root.join("gt");
        write_masks(&gt, &[(0, rects(32, 16, &[[4, 4, 12, 12]]))]);
        let overlay = root.join("overlay");
        std::fs::create_dir_all(&overlay).unwrap();
        image::RgbImage::from_pixel(32, 16, image::Rgb([90, 140, 120]))
            .save(overlay.join("000000.png"))
            .unwrap();
        let e = evaluate_dirs(&gt, &overlay, 0).unwrap_err().to_string();
        assert!(
            e.contains("prediction folder") && e.contains("overlay"),
            "{e}"
        );
        assert!(e.contains("Rgb8"), "{e}");
        let grey = root.join("grey");
        std::fs::create_dir_all(&grey).unwrap();
        image::GrayImage::from_fn(32, 16, |x, _| image::Luma([if x == 7 { 128 } else { 0 }]))
            .save(grey.join("000000.png"))
            .unwrap();
        let e = evaluate_dirs(&grey, &gt, 0).unwrap_err().to_string();
        assert!(
            e.contains("ground-truth folder") && e.contains("grey value 128 at (7, 0)"),
            "{e}"
        );
        std::fs::remove_dir_all(&root).unwrap();
    }
}
