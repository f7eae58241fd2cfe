use clap::Parser;

/// mimalloc: the exact method allocates and frees small piece vectors at a high rate, where
/// glibc malloc took ~9 % of its instructions. Built with `no_thp` (Cargo.toml): its default
/// advice of transparent huge pages on every region had the kernel zero 2 MB per first touch,
/// 1–2 s of system time a 2 M-facet direction here, where 4 KB pages took 0.1 s. And its v2
/// (`v2`): v3 keeps freed memory for 1 s before returning it, v2 for 10 ms, so the exact
/// method's short-lived horizon buffers no longer add to its peak (2 M facets at 85°: 317–349 →
/// 265–268 MB, as fast).
#[global_allocator]
static GLOBAL: mimalloc::MiMalloc = mimalloc::MiMalloc;

fn main() {
    // Mesa's device-select layer warns about XDG_RUNTIME_DIR on headless machines; harmless.
    if std::env::var_os("NODEVICE_SELECT").is_none() {
        std::env::set_var("NODEVICE_SELECT", "1");
    }
    let cli = facetvis::cli::Cli::parse();
    let stdout = std::io::stdout();
    let mut out = stdout.lock();
    if let Err(e) = facetvis::cli::run(cli, &mut out) {
        eprintln!("facetvis: error: {}", facetvis::cli::message(&e));
        std::process::exit(2);
    }
}
