//! Prints the PTX that the CUDA build generates for TrackletNet's edge-cost kernel, without a GPU:
//! `cargo run --release -p tnt-nn --features cuda --example ptx -- [SM]` (default 90, an H100;
//! libdevice under `$CUDA_PATH`, see docs/gpu.md).

fn main() {
    let sm: u32 = match std::env::args().nth(1).map(|a| a.parse()) {
        None => 90,
        Some(Ok(sm)) => sm,
        Some(Err(_)) => {
            eprintln!("usage: ptx [SM]   (a compute capability as two digits, e.g. 80 or 90)");
            std::process::exit(2);
        }
    };
    match tnt_nn::ptx::edge_cost_ptx(sm) {
        Ok(ptx) => print!("{ptx}"),
        Err(e) => {
            eprintln!("error: {e}");
            std::process::exit(1);
        }
    }
}
