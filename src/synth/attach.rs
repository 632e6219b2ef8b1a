//! Smooth objects fixed to the net beside the tears: dark marker plates, round buoys and a
//! tether cable. They move with the net like a tear, but show no water: what tells them
//! apart is their appearance (issue "Beyond the thesis, 2"). They are never placed over a
//! tear, so the ground truth is that of the same clip without them.

use std::f64::consts::TAU;

use serde::Serialize;

use super::camera::Camera;
use super::rng::{band_coverage, Rng};
use super::tear::Tear;
use super::SynthParams;

/// What kind of object, for `meta.json`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum AttachmentKind {
    Plate,
    Buoy,
    Tether,
}

/// One object as placed on the net, net units.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct AttachmentInfo {
    pub kind: AttachmentKind,
    pub centre: [f64; 2],
    /// `[u_min, v_min, u_max, v_max]` (a tether crosses the whole view: ±1e9).
    pub bbox: [f64; 4],
}

enum Shape {
    /// A rectangle of half sizes `half`, turned by (cos, sin).
    Plate {
        half: [f64; 2],
        cos: f64,
        sin: f64,
    },
    Buoy {
        radius: f64,
    },
    /// A gently curving cable of half width `half` along `dir`.
    Tether {
        dir: [f64; 2],
        half: f64,
        sway: f64,
        period: f64,
    },
}

pub(super) struct Attachment {
    centre: [f64; 2],
    shape: Shape,
    colour: [f64; 3],
    /// Where it can cover anything (a tether: everywhere).
    bbox: [f64; 4],
}

impl Attachment {
    pub(super) fn info(&self) -> AttachmentInfo {
        AttachmentInfo {
            kind: match self.shape {
                Shape::Plate { .. } => AttachmentKind::Plate,
                Shape::Buoy { .. } => AttachmentKind::Buoy,
                Shape::Tether { .. } => AttachmentKind::Tether,
            },
            centre: self.centre,
            bbox: self.bbox,
        }
    }

    /// Signed distance of net point `p` outside the object's outline (negative inside), net
    /// units, and a shading factor.
    #[inline]
    fn distance(&self, p: [f64; 2]) -> (f64, f64) {
        let (du, dv) = (p[0] - self.centre[0], p[1] - self.centre[1]);
        match self.shape {
            Shape::Plate { half, cos, sin } => {
                let (lx, ly) = (cos * du + sin * dv, -sin * du + cos * dv);
                let d = (lx.abs() - half[0]).max(ly.abs() - half[1]);
                (d, 1.0 - 0.08 * ly / half[1])
            }
            Shape::Buoy { radius } => {
                let r = du.hypot(dv);
                // Lit from above: a smooth sphere's shading.
                let k = 1.0 - 0.3 * (r / radius).powi(2) - 0.15 * dv / radius;
                (r - radius, k)
            }
            Shape::Tether {
                dir,
                half,
                sway,
                period,
            } => {
                let along = du * dir[0] + dv * dir[1];
                let across = -du * dir[1] + dv * dir[0] - sway * (TAU * along / period).sin();
                (
                    across.abs() - half,
                    1.0 - 0.3 * (across / half).powi(2).min(1.0),
                )
            }
        }
    }

    /// Coverage of the pixel whose centre is net point `p`, and the colour there.
    #[inline]
    pub(super) fn sample(&self, p: [f64; 2], ppu: f64) -> (f64, [f64; 3]) {
        let b = &self.bbox;
        if p[0] < b[0] || p[0] > b[2] || p[1] < b[1] || p[1] > b[3] {
            return (0.0, [0.0; 3]);
        }
        let (d, k) = self.distance(p);
        let cov = band_coverage(0.0, d * ppu);
        if cov == 0.0 {
            return (0.0, [0.0; 3]);
        }
        (cov, self.colour.map(|c| c * k))
    }
}

/// Half the diagonal of a tear's bounding box: a circle around its centre that holds it.
fn reach(t: &Tear) -> f64 {
    let b = &t.info.bbox;
    0.5 * (b[2] - b[0]).hypot(b[3] - b[1])
}

/// `plates` plates and `buoys` buoys, each beside a tear (cycling through them) or, without
/// tears, where the camera looks at a random moment; and a tether passing beside the first
/// tear. None overlaps a tear (with a mesh pitch to spare).
pub(super) fn place(
    rng: &mut Rng,
    params: &SynthParams,
    camera: &Camera,
    tears: &[Tear],
    pitch: f64,
) -> Vec<Attachment> {
    let (w, h, frames) = (params.width, params.height, params.frames);
    let clear = |centre: [f64; 2], radius: f64| {
        tears.iter().all(|t| {
            (centre[0] - t.info.centre[0]).hypot(centre[1] - t.info.centre[1])
                > reach(t) + radius + pitch
        })
    };
    let mut out: Vec<Attachment> = Vec::new();
    let shapes = (0..params.plates)
        .map(|_| true)
        .chain((0..params.buoys).map(|_| false));
    for (j, plate) in shapes.enumerate() {
        for _ in 0..50 {
            let (shape, radius, colour) = if plate {
                let (a, b) = (rng.range(14.0, 25.0), rng.range(9.0, 16.0));
                let angle = rng.range(0.0, TAU);
                let g = rng.range(30.0, 60.0);
                let shape = Shape::Plate {
                    half: [a, b],
                    cos: angle.cos(),
                    sin: angle.sin(),
                };
                (shape, a.hypot(b), [g * 0.9, g, g])
            } else {
                let r = rng.range(12.0, 20.0);
                let colour = if rng.chance(0.5) {
                    [225.0, 120.0, 35.0]
                } else {
                    [215.0, 215.0, 205.0]
                };
                (Shape::Buoy { radius: r }, r, colour)
            };
            let centre = match tears.get(j % tears.len().max(1)) {
                Some(t) => {
                    let a = rng.range(0.0, TAU);
                    let d = reach(t) + radius + pitch * rng.range(1.5, 3.0);
                    [
                        t.info.centre[0] + d * a.cos(),
                        t.info.centre[1] + d * a.sin(),
                    ]
                }
                None => camera
                    .view(rng.range(0.2, 0.9) * frames as f64, w, h)
                    .to_net(
                        rng.range(0.2, 0.8) * w as f64,
                        rng.range(0.2, 0.8) * h as f64,
                    ),
            };
            let apart = out.iter().all(|o| {
                let c = o.centre;
                (c[0] - centre[0]).hypot(c[1] - centre[1]) > radius + 25.0
            });
            if clear(centre, radius) && apart {
                let m = radius + 1.0;
                out.push(Attachment {
                    centre,
                    shape,
                    colour,
                    bbox: [centre[0] - m, centre[1] - m, centre[0] + m, centre[1] + m],
                });
                break;
            }
        }
    }
    if params.tether {
        for _ in 0..50 {
            let angle = rng.range(0.0, TAU);
            let dir = [angle.cos(), angle.sin()];
            let half = rng.range(1.8, 3.0);
            let (sway, period) = (rng.range(3.0, 8.0), rng.range(150.0, 300.0));
            let centre = match tears.first() {
                Some(t) => {
                    // Beside the tear, on a line that passes it.
                    let d = (reach(t) + half + sway + pitch * rng.range(1.5, 3.0)) * rng.sign();
                    [t.info.centre[0] - dir[1] * d, t.info.centre[1] + dir[0] * d]
                }
                None => camera.view(0.5 * frames as f64, w, h).centre,
            };
            let misses = tears.iter().all(|t| {
                let (du, dv) = (t.info.centre[0] - centre[0], t.info.centre[1] - centre[1]);
                (-du * dir[1] + dv * dir[0]).abs() > reach(t) + half + sway + pitch
            });
            if misses {
                let far = 1e9;
                out.push(Attachment {
                    centre,
                    shape: Shape::Tether {
                        dir,
                        half,
                        sway,
                        period,
                    },
                    colour: if rng.chance(0.5) {
                        [28.0, 28.0, 30.0]
                    } else {
                        [205.0, 180.0, 45.0]
                    },
                    bbox: [-far, -far, far, far],
                });
                break;
            }
        }
    }
    out
}
