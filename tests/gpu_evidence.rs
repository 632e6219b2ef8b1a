//! The evidence stage (issue 9) on the device equals its CPU mirror bit for bit: random
//! damage sequences, motions in every direction (also past the frame and lost, with and
//! without roll and zoom), every window,
//! frame widths around the word sizes and the tile size, gated by random assessable tiles.
//! The motion reaches the shader through the counts buffer, as the net motion stage leaves
//! it there in the engine's plan; the tiles as the assessable stage leaves them, which the
//! CPU mirror takes expanded (every pixel of an assessable tile).

mod common;

use nettear::contract::NetMotion;
use nettear::cpu::evidence::{evidence, EvidenceParams};
use nettear::gpu::stages::evidence::{build, pack_plane, run_once};
use nettear::{BitMask, Plane};

#[test]
fn evidence_matches_the_cpu_mirror() {
    let Some(ctx) = common::gpu() else { return };
    let stage = build(&ctx.device).unwrap();
    let mut rng = common::Rng(0x9e37_79b9);
    let sizes = [
        (1, 1),
        (3, 2),
        (4, 5),
        (31, 3),
        (32, 4),
        (33, 7),
        (37, 9),
        (64, 2),
        (70, 11),
        (129, 40),
    ];
    for (n, &(w, h)) in sizes.iter().enumerate() {
        let window = 1 + (n as u32 % 8);
        let (mut cpu, mut gpu) = (Plane::new(w, h), Plane::new(w, h));
        for frame in 0..6 {
            // Blobs of damage: about a third of the pixels.
            let damage = BitMask::from_fn(w, h, |_, _| rng.next().is_multiple_of(3));
            let span = (w as i32 + 3).max(4);
            let p = EvidenceParams::new(window, w, h);
            // Roll and zoom on every other frame, up to ±0.1 (the sources of a word's bytes
            // then lie in different words and rows).
            let similar = |rng: &mut common::Rng| {
                if frame % 2 == 0 {
                    (rng.next() % 13107) as i32 - 6553
                } else {
                    0
                }
            };
            let m = NetMotion {
                dx: (rng.next() % (2 * span as u32)) as i32 - span,
                dy: (rng.next() % 9) as i32 - 4,
                confidence: (rng.next() % 1001) as u16,
                lost: frame == 0 || rng.next().is_multiple_of(7),
                scale: similar(&mut rng),
                rotation: similar(&mut rng),
            };
            // Every other frame gated by assessable tiles (issue 13): random, 16×16 px each.
            let tiles = (frame % 2 == 1).then(|| {
                let (tw, th) = (w.div_ceil(16), h.div_ceil(16));
                (0..tw * th).map(|_| rng.next() % 3).collect::<Vec<u32>>()
            });
            let gate = tiles
                .as_ref()
                .map(|t| BitMask::from_fn(w, h, |x, y| t[(y / 16) * w.div_ceil(16) + x / 16] != 0));
            let want = evidence(&p, &damage, gate.as_ref(), &m, &cpu);
            let got = run_once(
                &ctx.device,
                &ctx.queue,
                &stage,
                &p,
                &damage,
                tiles.as_deref(),
                &m,
                &gpu,
            )
            .unwrap();
            assert_eq!(got, want, "{w}x{h}, frame {frame}, {p:?}, {m:?}");
            if let Some(g) = &gate {
                // Nothing new outside the gate.
                assert!((0..w * h).all(|i| got.data[i] & 1 == 0 || g.get(i % w, i / w)));
            }
            // Padding bytes stay 0 on the device, as in the packed reference.
            assert_eq!(pack_plane(&got), pack_plane(&want));
            (cpu, gpu) = (want, got);
        }
    }
}

#[test]
fn small_shifts_at_every_byte_offset() {
    let Some(ctx) = common::gpu() else { return };
    let stage = build(&ctx.device).unwrap();
    let (w, h) = (45, 6);
    let mut rng = common::Rng(12345);
    let prev = Plane::from_vec(w, h, (0..w * h).map(|_| rng.next() as u8).collect());
    let damage = BitMask::from_fn(w, h, |x, y| (x + 2 * y) % 5 == 0);
    for dx in -9..=9 {
        for dy in -2..=2 {
            let p = EvidenceParams::new(8, w, h);
            let m = NetMotion {
                dx,
                dy,
                confidence: 500,
                lost: false,
                ..Default::default()
            };
            let want = evidence(&p, &damage, None, &m, &prev);
            let got = run_once(
                &ctx.device,
                &ctx.queue,
                &stage,
                &p,
                &damage,
                None,
                &m,
                &prev,
            )
            .unwrap();
            assert_eq!(got, want, "dx {dx}, dy {dy}");
        }
    }
}
