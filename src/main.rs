use clap::Parser;

/// mimalloc: the exact method allocates and frees small piece vectors at a high rate, which
/// glibc malloc does slowly. Built without transparent huge pages (`no_thp`: zeroing 2 MB per
/// first touch cost seconds of system time) and as v2 (which returns freed memory sooner, so
/// short-lived buffers add nothing to the peak); the measurements are in `docs/design.md`
/// ("The allocator").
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
