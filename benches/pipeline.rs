//! `cargo bench`: the same measurement as `nettear bench` (see `src/bench.rs`), so the
//! README's numbers can be reproduced without the CLI. Sizes from `NETTEAR_BENCH_SIZES`
//! (default 640x360,1280x720), engines from `NETTEAR_BENCH_BACKENDS` (default gpu,cpu).

fn main() {
    let mut opts = nettear::bench::BenchOptions::default();
    let sizes = std::env::var("NETTEAR_BENCH_SIZES").unwrap_or_else(|_| "640x360,1280x720".into());
    opts.sizes = nettear::bench::parse_sizes(&sizes).expect("NETTEAR_BENCH_SIZES as WxH,WxH");
    if let Ok(b) = std::env::var("NETTEAR_BENCH_BACKENDS") {
        opts.backends = b.split(',').map(|s| s.trim().to_string()).collect();
    }
    // `cargo bench --bench pipeline -- --quick` keeps it short (10 frames, 2 runs).
    if std::env::args().any(|a| a == "--quick") {
        opts.frames = 10;
        opts.runs = 2;
    }
    match nettear::bench::run(&opts, &mut |what| eprintln!("bench: {what}")) {
        Ok(report) => print!("{report}"),
        Err(e) => {
            eprintln!("error: {e}");
            std::process::exit(1);
        }
    }
}
