//! `nettear bench` on the GPU: timestamps give every stage a time, the recorded passes give
//! dispatch and traffic counts, and the JSON has the documented fields.

mod common;

use nettear::bench::{run, BenchOptions};

#[test]
fn gpu_bench_reports_stages_dispatches_and_memory() {
    let Some(_ctx) = common::gpu() else { return };
    let opts = BenchOptions {
        backends: vec!["gpu".into(), "cpu".into()],
        sizes: vec![(96, 64)],
        frames: 10,
        runs: 2,
        ..Default::default()
    };
    let report = run(&opts, &mut |_| {}).unwrap();
    let gpu = &report.results[0];
    assert_eq!(gpu.backend, "gpu");
    assert!(gpu.adapter.is_some());
    // 14 dispatches every frame (gauss, pixel_masks, frame_error, 3 for the net motion, whose
    // pool pass makes LSPD_k, foreground, 6 for the damage chain's three dilations, evidence;
    // the frame state's step is taken by the next frame's frame_error), 12 more on update
    // frames (8 blocking filter, tmcsu_update, 2 smoothing, subtract_ddt), 1 frame in m = 5:
    // 16.4 on average, and no more. Counted from the passes that ran, so a pass added or lost
    // shows here.
    let d = gpu.dispatches_per_frame.unwrap();
    assert!((d - 16.4).abs() < 1e-9, "{d}");
    // The shaders' compulsory traffic: 64.525 bytes per pixel per frame at 1280×720, 64.55625
    // at this size (mask bytes round up; the net motion adds 3/8 + its pooled masks, the
    // evidence 2 + 1/8: E_(k−1) in, E_k out, damage_k in), and no more.
    let b = gpu.bytes_per_pixel_per_frame.unwrap();
    assert!((40.0..=64.55625 + 1e-9).contains(&b), "{b}");
    assert!(gpu.device_bytes.unwrap() > 10 * 96 * 64);
    let names: Vec<&str> = gpu.stages.iter().map(|s| s.name.as_str()).collect();
    for stage in [
        "gauss",
        "pixel_masks",
        "frame_error",
        "blocking filter",
        "tmcsu_update",
        "median_smooth",
        "subtract_ddt",
        "foreground",
        "damage",
        "net_motion",
        "evidence",
    ] {
        assert!(names.contains(&stage), "{stage} in {names:?}");
    }
    // With the net motion on, its pool pass makes LSPD_k: the LSPD stage runs no pass.
    assert!(!names.contains(&"lspd"), "{names:?}");
    let json = serde_json::to_value(&report).unwrap();
    for field in [
        "backend",
        "adapter",
        "width",
        "height",
        "frames",
        "fps_median",
        "fps_min",
        "fps_max",
        "ms_per_frame_median",
        "device_bytes",
        "dispatches_per_frame",
        "bytes_per_pixel_per_frame",
        "stages",
    ] {
        assert!(json["results"][0].get(field).is_some(), "{field}");
    }
    assert!(format!("{report}").contains("gpu/cpu at 96x64"));
}
