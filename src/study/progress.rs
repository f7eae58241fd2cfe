//! How a study tells its caller how far it has come: a callback the driver supplies (a bar on a
//! terminal, nothing in a batch log or a test). Studies never draw anything themselves.

/// Told when a study starts, after each unit of its work (one direction or one light), and at
/// its end.
pub trait Progress {
    fn begin(&self, _what: &str, _total: usize) {}
    fn step(&self) {}
    fn end(&self) {}
}

/// Progress nobody watches.
pub struct Silent;

impl Progress for Silent {}

#[cfg(test)]
mod tests {
    use super::*;
    use std::cell::Cell;

    /// Counts the calls, to show the trait's default methods can be overridden piecewise.
    struct Count(Cell<usize>);
    impl Progress for Count {
        fn step(&self) {
            self.0.set(self.0.get() + 1);
        }
    }

    #[test]
    fn defaults_do_nothing_and_overrides_are_called() {
        Silent.begin("x", 3);
        Silent.step();
        Silent.end();
        let c = Count(Cell::new(0));
        c.begin("x", 2);
        c.step();
        c.step();
        c.end();
        assert_eq!(c.0.get(), 2);
    }
}
