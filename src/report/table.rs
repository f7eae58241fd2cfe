//! The terminal table of a sweep, in the style of Table 1 of the 2023 thesis: direction, exact %,
//! raster %, difference; with the thesis's zenith (= 90° − θ) and the Smith predictions.

use std::fmt::Write;

use crate::study::sweep::SweepRecord;

pub fn sweep_table(rec: &SweepRecord) -> String {
    let mut s = String::new();
    let _ = writeln!(
        s,
        "{:>7} {:>7} {:>8}  {:>10} {:>10} {:>9}  {:>9} {:>9} {:>9}",
        "θ (°)",
        "φ (°)",
        "zenith°",
        "exact %",
        "raster %",
        "diff pp",
        "Smith %",
        "Beckm. %",
        "GGX %"
    );
    let mut k = 0;
    while k < rec.rows.len() {
        let d = rec.rows[k].direction;
        let group: Vec<_> = rec.rows[k..]
            .iter()
            .take_while(|r| r.direction == d)
            .collect();
        k += group.len();
        let pct = |m: &str| {
            group
                .iter()
                .find(|r| r.method == m)
                .and_then(|r| r.g1)
                .map(|g| 100.0 * g)
        };
        let (e, r) = (pct("exact"), pct("raster"));
        let f = |v: Option<f64>| v.map_or("—".to_string(), |x| format!("{x:.4}"));
        let diff = match (e, r) {
            (Some(a), Some(b)) => format!("{:+.4}", b - a),
            _ => "—".into(),
        };
        let g = group[0];
        let _ = writeln!(
            s,
            "{:>7.2} {:>7.2} {:>8.2}  {:>10} {:>10} {:>9}  {:>9.4} {:>9.4} {:>9.4}",
            g.theta_deg,
            g.phi_deg,
            90.0 - g.theta_deg,
            f(e),
            f(r),
            diff,
            100.0 * g.smith_mesh,
            100.0 * g.smith_beckmann,
            100.0 * g.smith_ggx
        );
    }
    s
}
