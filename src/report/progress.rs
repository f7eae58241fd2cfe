//! A progress bar with ETA on stderr for the drivers, or nothing when stderr is not a terminal.

use std::sync::Mutex;

use crate::study::progress::Progress;

/// The terminal's progress bar (indicatif), created when a study begins.
#[derive(Default)]
pub struct Bar(Mutex<Option<indicatif::ProgressBar>>);

impl Progress for Bar {
    fn begin(&self, what: &str, total: usize) {
        use std::io::IsTerminal;
        let pb = if std::io::stderr().is_terminal() {
            let pb = indicatif::ProgressBar::new(total as u64);
            let style = indicatif::ProgressStyle::with_template(
                "{msg} [{bar:40}] {pos}/{len} directions, ETA {eta}",
            )
            .expect("valid template")
            .progress_chars("=> ");
            pb.set_style(style);
            pb.set_message(what.to_string());
            pb
        } else {
            indicatif::ProgressBar::hidden()
        };
        *self.0.lock().expect("not poisoned") = Some(pb);
    }

    fn step(&self) {
        if let Some(pb) = &*self.0.lock().expect("not poisoned") {
            pb.inc(1);
        }
    }

    fn end(&self) {
        if let Some(pb) = self.0.lock().expect("not poisoned").take() {
            pb.finish_and_clear();
        }
    }
}
