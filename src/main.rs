use clap::Parser;

fn main() {
    let cli = facetvis::cli::Cli::parse();
    let stdout = std::io::stdout();
    let mut out = stdout.lock();
    if let Err(e) = facetvis::cli::run(cli, &mut out) {
        eprintln!("facetvis: error: {e}");
        std::process::exit(2);
    }
}
