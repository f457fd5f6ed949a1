//! Prints TrackletNet inference throughput and training step times on this machine.
//!
//! `cargo run --release -p tnt-nn --example bench [-- cuda]` (the argument is a device: `cpu`,
//! `cuda`, `cuda:N`; CUDA needs `--features cuda`).

use tnt_nn::{bench_pairs_per_second, bench_train_step_seconds, DeviceSpec, TrackletNetConfig};

fn load() -> String {
    std::fs::read_to_string("/proc/loadavg")
        .unwrap_or_default()
        .trim()
        .to_string()
}

fn main() -> Result<(), tnt_nn::NnError> {
    let spec: DeviceSpec = std::env::args()
        .nth(1)
        .unwrap_or_else(|| "cpu".into())
        .parse()?;
    let device = tnt_nn::open_device(spec)?;
    println!("device {spec}; load average before: {}", load());
    let cases: Vec<(&str, TrackletNetConfig, usize, usize)> = vec![
        ("paper(d=0)", TrackletNetConfig::paper(0), 256, 8),
        ("paper(d=512)", TrackletNetConfig::paper(512), 4, 2),
        ("fast(d=0)", TrackletNetConfig::fast(0), 1024, 30),
        ("fast(d=0)", TrackletNetConfig::fast(0), 256, 120),
        ("fast(d=32)", TrackletNetConfig::fast(32), 256, 20),
    ];
    for (name, cfg, batch, n) in cases {
        let pps = bench_pairs_per_second(&cfg, batch, n, &device);
        println!(
            "{name:13} inference: {pps:9.1} pairs/s  (batch {batch:4}, {n:3} passes, {:8.2} MMAC/pair)",
            cfg.macs_per_pair() as f64 / 1e6
        );
    }
    for (name, cfg, n) in [
        ("paper(d=0)", TrackletNetConfig::paper(0), 3),
        ("fast(d=0)", TrackletNetConfig::fast(0), 30),
    ] {
        let s = bench_train_step_seconds(&cfg, 32, n, &device);
        println!("{name:13} train step (batch 32): {:8.1} ms", s * 1e3);
    }
    println!("load average after: {}", load());
    Ok(())
}
