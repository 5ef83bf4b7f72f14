/// Counts the bytes Rust code holds, for the soak's memory readings.
#[global_allocator]
static ALLOCATOR: tessera::soak::CountingAllocator = tessera::soak::CountingAllocator;

fn main() {
    return_large_blocks_when_freed();
    env_logger::Builder::from_env(env_logger::Env::default().default_filter_or("tessera=info,warn"))
        .format_timestamp_millis()
        .init();
    std::process::exit(tessera::cli::main());
}

/// Fixes glibc's mmap threshold at 1 MiB. Left to itself, glibc raises the threshold to the
/// size of each large block freed (up to 32 MiB), so that later blocks of that size come
/// from the heap and stay resident when freed: textures, images and staging memory of a
/// scene that was replaced. With it fixed, a replaced scene's memory goes back to the system,
/// and resident memory follows what the program holds (docs/tests.md, Soak).
fn return_large_blocks_when_freed() {
    #[cfg(all(target_os = "linux", target_env = "gnu"))]
    {
        const M_MMAP_THRESHOLD: std::ffi::c_int = -3;
        unsafe extern "C" {
            fn mallopt(param: std::ffi::c_int, value: std::ffi::c_int) -> std::ffi::c_int;
        }
        // SAFETY: mallopt takes two integers and only sets the allocator's parameters; it is
        // called before any thread starts.
        unsafe {
            mallopt(M_MMAP_THRESHOLD, 1 << 20);
        }
    }
}
