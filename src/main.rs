fn main() {
    env_logger::Builder::from_env(env_logger::Env::default().default_filter_or("tessera=info,warn"))
        .format_timestamp_millis()
        .init();
    std::process::exit(tessera::cli::main());
}
