//! `cargo bench`: the quick pass of `tessera bench` (the thesis' Table 7.1) on the default
//! adapter. The full table: `cargo run --release -- bench`.

fn main() {
    // `cargo bench` passes `--bench`; the table takes no other arguments here.
    let args = tessera::bench::BenchOptions { quick: true, ..Default::default() };
    if let Err(e) = tessera::bench::run(&args) {
        eprintln!("error: {e:#}");
        std::process::exit(2);
    }
}
