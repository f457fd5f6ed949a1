//! Prints TrackletNet inference throughput and training step times on this machine.
//!
//! `cargo run --release -p tnt-nn --example bench [quick]`

use tnt_nn::{bench_pairs_per_second, bench_train_step_seconds, TrackletNetConfig};

fn main() {
    let quick = std::env::args().any(|a| a == "quick");
    let load = std::fs::read_to_string("/proc/loadavg").unwrap_or_default();
    println!("load average before: {}", load.trim());
    let cases: Vec<(&str, TrackletNetConfig, usize, usize)> = vec![
        (
            "paper(d=0)",
            TrackletNetConfig::paper(0),
            1024,
            if quick { 1 } else { 3 },
        ),
        ("paper(d=512)", TrackletNetConfig::paper(512), 8, 1),
        (
            "fast(d=0)",
            TrackletNetConfig::fast(0),
            8192,
            if quick { 3 } else { 10 },
        ),
        (
            "fast(d=32)",
            TrackletNetConfig::fast(32),
            1024,
            if quick { 2 } else { 5 },
        ),
    ];
    for (name, cfg, batch, n) in cases {
        if quick && name == "paper(d=512)" {
            continue;
        }
        let pps = bench_pairs_per_second(&cfg, batch, n);
        println!(
            "{name:14} inference: {pps:10.0} pairs/s (batch {batch}, {n} passes, {:.1} MMAC/pair)",
            cfg.macs_per_pair() as f64 / 1e6
        );
    }
    for (name, cfg) in [
        ("paper(d=0)", TrackletNetConfig::paper(0)),
        ("fast(d=0)", TrackletNetConfig::fast(0)),
    ] {
        let s = bench_train_step_seconds(&cfg, 32, if quick { 2 } else { 5 });
        println!("{name:14} train step, batch 32: {:.1} ms", s * 1e3);
    }
    let load = std::fs::read_to_string("/proc/loadavg").unwrap_or_default();
    println!("load average after: {}", load.trim());
}
