//! `cargo bench`: the quick pass of `tessera bench` (the thesis' Table 7.1) on the default
//! adapter. The full table: `cargo run --release -- bench`.

fn main() {
    // `cargo bench` passes `--bench`; the table takes no other arguments here.
    let args = tessera::bench::BenchOptions {
        frames: None,
        runs: None,
        quick: true,
        width: None,
        height: None,
        msaa: 4,
        anisotropy: 8,
        json: None,
        force: false,
        vt: tessera::bench::BenchVt::On,
        models: Vec::new(),
        adaptive: false,
        techniques: false,
        plot: None,
        report: None,
    };
    if let Err(e) = tessera::bench::run(&args) {
        eprintln!("error: {e:#}");
        std::process::exit(2);
    }
}
