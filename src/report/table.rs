//! The terminal table of a sweep, in the style of Table 1 of the 2023 thesis: direction, exact %,
//! raster %, difference; with the thesis's zenith (= 90° − θ) and the Smith predictions.

use std::fmt::Write;

use crate::method::Method;
use crate::study::sweep::SweepRecord;
use crate::surface::stats::Info;

/// With fitted models (`--models`), two more columns: the fitted Beckmann and GGX, beside the
/// moment-matched ones.
pub fn sweep_table(rec: &SweepRecord) -> String {
    let mut s = String::new();
    let fitted = rec.models.is_some();
    let _ = write!(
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
    let _ = if fitted {
        writeln!(s, "  {:>9} {:>9}", "Bk fit %", "GGX fit %")
    } else {
        writeln!(s)
    };
    let mut k = 0;
    while k < rec.rows.len() {
        let d = rec.rows[k].direction;
        let group: Vec<_> = rec.rows[k..]
            .iter()
            .take_while(|r| r.direction == d)
            .collect();
        k += group.len();
        let pct = |m: Method| {
            group
                .iter()
                .find(|r| r.method == m)
                .and_then(|r| r.g1)
                .map(|g| 100.0 * g)
        };
        let (e, r) = (pct(Method::Exact), pct(Method::Raster));
        let f = |v: Option<f64>| v.map_or("—".to_string(), |x| format!("{x:.4}"));
        let diff = match (e, r) {
            (Some(a), Some(b)) => format!("{:+.4}", b - a),
            _ => "—".into(),
        };
        let g = group[0];
        let _ = write!(
            s,
            "{:>7.2} {:>7.2} {:>8.2}  {:>10} {:>10} {:>9}  {:>9.4} {:>9.4} {:>9.4}",
            g.theta_deg,
            g.phi_deg,
            crate::direction::thesis_zenith(g.theta_deg),
            f(e),
            f(r),
            diff,
            100.0 * g.smith_mesh,
            100.0 * g.smith_beckmann,
            100.0 * g.smith_ggx
        );
        let _ = if fitted {
            let p = |v: Option<f64>| f(v.map(|x| 100.0 * x));
            writeln!(s, "  {:>9} {:>9}", p(g.fit_beckmann), p(g.fit_ggx))
        } else {
            writeln!(s)
        };
    }
    let estimated: Vec<f64> = rec.rows.iter().filter_map(|r| r.estimated_error).collect();
    if !estimated.is_empty() {
        let rms = (estimated.iter().map(|e| e * e).sum::<f64>() / estimated.len() as f64).sqrt();
        let _ = writeln!(
            s,
            "raster |ΔG1| estimated from the grid moved half a pixel, on {} rows: rms {rms:.1e}, largest {:.1e} (estimates, not bounds)",
            estimated.len(),
            estimated.iter().fold(0.0f64, |a, &b| a.max(b))
        );
    }
    if let Some(c) = &rec.method_choice {
        let _ = writeln!(
            s,
            "method auto: {} (predicted {:.3} s a direction exact, {:.3} s raster)",
            c.chosen, c.exact_seconds, c.raster_seconds
        );
    }
    if let Some(m) = &rec.error_model {
        let _ = write!(
            s,
            "target |ΔG1| ≤ {:.1e}: R = {}, predicted {:.1e} at most on {} calibration directions{}",
            m.target_error,
            m.resolution,
            m.predicted_error,
            m.calibration.len(),
            if m.predicted_directions > 0 {
                format!(
                    " and, at {:.0} %, the {} others",
                    100.0 * crate::study::run_error::RUN_CONFIDENCE,
                    m.predicted_directions
                )
            } else {
                String::new()
            }
        );
        let measured: Vec<f64> = rec.rows.iter().filter_map(|r| r.measured_error).collect();
        let over = measured.iter().filter(|&&e| e > m.target_error).count();
        let refined = rec
            .rows
            .iter()
            .filter(|r| r.resolution.is_some_and(|x| x != m.resolution))
            .count();
        let _ = if measured.is_empty() {
            // Raster only: the rows carry the prediction, and at most their own estimates.
            writeln!(
                s,
                "; the rows are not measured against exact (a run of both methods measures each){}",
                if rec.rows.iter().any(|r| r.estimated_error.is_some()) {
                    format!("; {refined} rows estimated above the target measured again finer")
                } else {
                    String::new()
                }
            )
        } else {
            writeln!(
                s,
                "; measured on {} rows: largest {:.1e}, {over} above the target ({refined} measured again finer)",
                measured.len(),
                measured.iter().fold(0.0f64, |a, &b| a.max(b))
            )
        };
    }
    s
}

/// A fit's terminal table: per model its parameters with their standard errors, misfit, and
/// the moment-matched start's misfit.
pub fn fit_table(rec: &crate::study::fit::FitRecord) -> String {
    let mut s = String::new();
    let _ = writeln!(
        s,
        "{:<14} {:>30}  {:>9} {:>9} {:>16}  {:>9}  {:>9}",
        "model",
        "parameters (± 1 s.e.)",
        "RMSE pp",
        "max pp",
        "at (θ°, φ°)",
        "start pp",
        "converged"
    );
    let pm = |v: Option<f64>, e: Option<f64>, prec: usize| match (v, e) {
        (Some(v), Some(e)) => format!("{v:.prec$}±{e:.prec$}"),
        (Some(v), None) => format!("{v:.prec$}"),
        _ => String::new(),
    };
    for f in &rec.fits {
        let p = &f.params;
        let params = match p.alpha {
            Some(_) => format!("α {}", pm(p.alpha, f.alpha_se, 4)),
            None => format!(
                "αu {} αv {} ψ {}°",
                pm(p.alpha_u, f.alpha_u_se, 4),
                pm(p.alpha_v, f.alpha_v_se, 4),
                pm(p.angle_deg, f.angle_deg_se, 1)
            ),
        };
        let m = &f.misfit;
        let _ = writeln!(
            s,
            "{:<14} {:>30}  {:>9.4} {:>9.4} {:>16}  {:>9.4}  {:>9}",
            f.label(),
            params,
            100.0 * m.rmse,
            100.0 * m.max_abs_error,
            format!(
                "({}, {})",
                m.max_abs_error_at.theta_deg, m.max_abs_error_at.phi_deg
            ),
            100.0 * f.moment_matched.misfit.rmse,
            if f.converged { "yes" } else { "no" }
        );
    }
    let _ = writeln!(
        s,
        "measuring {:.2} s, fitting {:.2} s",
        rec.measure_seconds, rec.fit_seconds
    );
    if let Some(p) = &rec.patches {
        s.push_str(&patches_text(p));
    }
    s
}

/// Each fitted parameter's spread across a fit's patches, beside the whole's standard error.
pub fn patches_text(p: &crate::study::fit::PatchFits) -> String {
    let mut s = String::new();
    let _ = writeln!(
        s,
        "{} patches ({} facets each or so; G1 {}; partition to {:.0e}):",
        p.patches,
        p.rows.iter().map(|r| r.facets).sum::<usize>() / p.rows.len().max(1),
        if p.bounded {
            "certified per patch"
        } else {
            "per patch unbounded (raster: its predicted error is the whole's)"
        },
        p.partition_error.max(f64::MIN_POSITIVE)
    );
    let _ = writeln!(
        s,
        "  {:<14} {:<10} {:>9} {:>9}  {:>9} {:>9} {:>9}  {:>19}  {:>8}",
        "model",
        "parameter",
        "whole",
        "± s.e.",
        "mean",
        "sd",
        "s.e.m.",
        "bootstrap 95 %",
        "sd/s.e."
    );
    for q in &p.parameters {
        let f = q.form.word();
        let sp = &q.spread;
        let _ = writeln!(
            s,
            "  {:<14} {:<10} {:>9.4} {:>9} {:>9.4} {:>9.4} {:>9.4}  {:>19}  {:>8}",
            format!("{} {f}", q.model.label()),
            q.parameter,
            q.whole,
            q.whole_se.map_or("—".into(), |e| format!("{e:.4}")),
            sp.mean,
            sp.sd,
            sp.sem,
            format!("[{:.4}, {:.4}]", sp.ci95[0], sp.ci95[1]),
            q.whole_se
                .filter(|e| *e > 0.0)
                .map_or("—".into(), |e| format!("{:.1}", sp.sd / e)),
        );
    }
    s
}

/// What `info` prints: the surface, its grid and scan record, and its slope statistics.
pub fn info_text(i: &Info) -> String {
    let mut s = String::new();
    let _ = info_lines(i, &mut s);
    s
}

fn info_lines(i: &Info, s: &mut String) -> std::fmt::Result {
    let yes = |b: bool| if b { "yes" } else { "no" };
    writeln!(s, "surface      {}", i.surface)?;
    writeln!(s, "facets       {}", i.facets)?;
    writeln!(s, "vertices     {}", i.vertices)?;
    writeln!(
        s,
        "bounds       [{}, {}] × [{}, {}] × [{}, {}]",
        length(lo(i, 0)),
        length(hi(i, 0)),
        length(lo(i, 1)),
        length(hi(i, 1)),
        length(lo(i, 2)),
        length(hi(i, 2))
    )?;
    writeln!(s, "heightfield  {}", yes(i.heightfield))?;
    match i.period {
        Some([lx, ly]) => writeln!(s, "periodic     yes, period {lx} × {ly}")?,
        None => writeln!(s, "periodic     no")?,
    }
    if let Some(g) = &i.grid {
        writeln!(
            s,
            "grid         {} × {} points, dx {} dy {} ({}), split {}{}",
            g.nx,
            g.ny,
            g.dx,
            g.dy,
            if i.scan.is_some() {
                "metres"
            } else {
                "file units"
            },
            g.split.name(),
            if g.from_mesh {
                " (a grid heightfield detected in the mesh: measured as a grid)"
            } else {
                ""
            }
        )?;
        writeln!(
            s,
            "missing      {} points ({:.2} %), {} filled; {} facets left out ({:.2} %)",
            g.missing_points,
            100.0 * g.missing_points as f64 / (g.nx * g.ny) as f64,
            g.filled_points,
            g.left_out_facets,
            100.0 * g.left_out_share
        )?;
    }
    if let Some(sc) = &i.scan {
        if sc.format == "X3P" {
            writeln!(
                s,
                "x3p          {} (CZ type {}, checksum {}), offsets x {:e} y {:e} z {:e} m (reported, not applied)",
                sc.main_xml, sc.data_type, sc.checksum, sc.offset[0], sc.offset[1], sc.offset[2]
            )?;
        } else {
            writeln!(
                s,
                "format       {} ({} heights), offsets x {:e} y {:e} z {:e} m (reported, not applied)",
                sc.format, sc.data_type, sc.offset[0], sc.offset[1], sc.offset[2]
            )?;
        }
        for (k, v) in [
            ("instrument", &sc.instrument),
            ("probe", &sc.probing_system),
            ("date", &sc.date),
            ("creator", &sc.creator),
            ("comment", &sc.comment),
        ] {
            if let Some(v) = v {
                writeln!(s, "{k:<12} {v}")?;
            }
        }
        if let Some(m) = &sc.mask {
            writeln!(
                s,
                "mask         {} annotations ({}), background {}, image {} (ignored)",
                m.annotations.len(),
                m.annotations.join(", "),
                m.background.as_deref().unwrap_or("—"),
                m.image.as_deref().unwrap_or("—")
            )?;
        }
    }
    let st = &i.slopes;
    writeln!(
        s,
        "rms slope    x {:.6}  y {:.6}  (realized Beckmann α = {:.6})",
        st.rms_slope_x, st.rms_slope_y, st.alpha
    )?;
    let c = st.covariance;
    writeln!(
        s,
        "slope cov    σxx {:.6}  σxy {:.6}  σyy {:.6}; principal RMS {:.6} at {:.1}°, {:.6} across",
        c[0], c[1], c[2], st.principal_rms[0], st.principal_azimuth_deg, st.principal_rms[1]
    )?;
    if st.non_upward_facets > 0 {
        writeln!(
            s,
            "             {} facets with n_z ≤ 0 left out of the slope statistics",
            st.non_upward_facets
        )?;
    }
    Ok(())
}

/// A length for people: six decimals, or six significant digits when it is small (scans in
/// metres).
fn length(x: f64) -> String {
    if x != 0.0 && x.abs() < 1e-2 {
        format!("{x:.6e}")
    } else {
        format!("{x:.6}")
    }
}

fn lo(i: &Info, k: usize) -> f64 {
    i.bounds_min[k]
}
fn hi(i: &Info, k: usize) -> f64 {
    i.bounds_max[k]
}

/// The resolution study's summary: largest error and time per resolution, the fit, the target.
pub fn study_text(rec: &crate::study::resolution::StudyRecord) -> String {
    let sm = &rec.summary;
    let mut s = format!("{:>8} {:>14} {:>12}\n", "R", "largest |ΔG1|", "raster s");
    for (r, e, t) in &sm.per_resolution {
        let _ = writeln!(s, "{r:>8} {e:>14.3e} {t:>12.4}");
    }
    let _ = writeln!(
        s,
        "oracle: median {:.4} s per direction",
        sm.median_exact_seconds
    );
    let _ = match (sm.p, sm.c) {
        (Some(p), Some(c)) => writeln!(s, "fit: |ΔG1| ≈ {c:.3e} · R^-{p:.3}"),
        _ => writeln!(s, "fit: not enough non-zero errors"),
    };
    if let Some(e) = sm.target_error {
        let _ = match sm.resolution_for_target {
            Some(r) => writeln!(s, "target {e:e}: met from R = {r}"),
            None => writeln!(s, "target {e:e}: not met by any resolution studied"),
        };
    }
    s
}

/// Per method, how far the per-normal G1 strays from the Smith-independence ratio 1.
pub fn normals_text(rec: &crate::study::normals::NormalsRecord) -> String {
    let mut s = String::new();
    for (m, bins, worst) in rec.worst_ratios(10) {
        let _ = writeln!(
            s,
            "{m:<6} {bins} bins with front-facing facets; largest |G1(ωo, ωm)/G1(ωo) − 1| over bins of ≥ 10 facets: {worst:.4}"
        );
    }
    s
}

/// One G2 row on one line.
pub fn g2_line(r: &crate::study::g2::G2Row) -> String {
    let f = |x: Option<f64>| x.map_or("—".to_string(), |g| format!("{g:.6}"));
    let bound = match (r.error_bound, r.predicted_error, r.resolution) {
        (Some(b), _, _) => format!(" (bound {b:.1e})"),
        (_, Some(e), Some(res)) => format!(" ({res}², predicted |ΔG2| {e:.1e})"),
        _ => String::new(),
    };
    format!(
        "{:<6} G2={}{bound}  G1(view)={}  G1(light)={}  Smith separable={:.6}  height-correlated={:.6}  (light-facing share {:.4})  {:.3} s",
        r.method,
        f(r.g2),
        f(r.g1_view),
        f(r.g1_light),
        r.smith_separable,
        r.smith_correlated,
        r.light_facing,
        r.seconds
    )
}

/// Each G2 form's misfit on one line, then each renderer's (its form with the fitted GGX Λ).
pub fn g2_forms_text(rec: &crate::study::g2::G2Record) -> String {
    let mut s = String::new();
    for f in &rec.forms {
        let who = match &f.renderer {
            Some(r) => format!("{r} ({}, {} Λ)", f.form, f.lambda),
            None => format!("{} ({} Λ)", f.form, f.lambda),
        };
        let _ = writeln!(
            s,
            "{:<6} {who}: RMSE {:.3e} over {} pairs, worst {:.3e} at view ({}°, {}°), light ({}°, {}°)",
            f.method,
            f.rmse,
            f.pairs,
            f.max_abs_error,
            f.max_at_view.theta_deg,
            f.max_at_view.phi_deg,
            f.max_at_light.theta_deg,
            f.max_at_light.phi_deg
        );
    }
    s
}

/// One measurement on one line.
pub fn measurement_line(m: &crate::measurement::Measurement) -> String {
    let g1 =
        m.g1.map_or("undefined (nothing faces the viewer)".to_string(), |g| {
            format!("{g:.9}")
        });
    let extra = match (m.error_bound, m.resolution) {
        (Some(b), _) => format!("bound {b:.2e}"),
        (_, Some(r)) => format!(
            "{r}² on {}{}{}",
            m.adapter.as_deref().unwrap_or("?"),
            m.predicted_error
                .map_or(String::new(), |e| format!(" (predicted |ΔG1| {e:.1e})")),
            m.estimated_error.map_or(String::new(), |e| format!(
                " (estimated |ΔG1| {e:.1e}, grid moved half a pixel: not a bound)"
            ))
        ),
        _ => String::new(),
    };
    format!(
        "{:<6} θ={:<5} φ={:<5} G1={}  visible={:.9e} projected={:.9e}  {}  {:.3} s  [{}; {} facets]",
        m.method,
        m.theta_deg,
        m.phi_deg,
        g1,
        m.visible_area,
        m.projected_area,
        extra,
        m.seconds,
        m.boundary,
        m.counted_facets
    )
}

/// Each fitted parameter per scale, its trend and whether the scan's sampling has converged.
pub fn scales_text(r: &crate::study::scales::ScalesRecord) -> String {
    let mut s = String::new();
    let _ = writeln!(
        s,
        "scales (every s-th point): {}",
        r.scales
            .iter()
            .map(|k| format!("s = {} (dx {:.3e})", k.scale, k.dx))
            .collect::<Vec<_>>()
            .join(", ")
    );
    let _ = write!(s, "  {:<14} {:<10}", "model", "parameter");
    for k in &r.scales {
        let _ = write!(s, " {:>9}", format!("s = {}", k.scale));
    }
    let _ = writeln!(
        s,
        "  {:>14}  converged (|Δ 2→1| ≤ patches' s.e.m.)",
        "β (∝ s^β)"
    );
    for (n, t) in r.trends.iter().enumerate() {
        let f = t.form.word();
        let _ = write!(
            s,
            "  {:<14} {:<10}",
            format!("{} {f}", t.model.label()),
            t.parameter
        );
        for k in &r.scales {
            let _ = write!(s, " {:>9.4}", k.fits[n].value);
        }
        let beta = match (t.beta, t.beta_se) {
            (Some(b), Some(e)) => format!("{b:.3}±{e:.3}"),
            (Some(b), None) => format!("{b:.3}"),
            _ => "—".into(),
        };
        let conv = match (t.converged, t.change_2_to_1) {
            (Some(true), Some(c)) => format!("yes (Δ {c:.4})"),
            (Some(false), Some(c)) => format!("no (Δ {c:.4})"),
            (None, Some(c)) => format!("unknown without patches (Δ {c:.4})"),
            _ => "unknown without s = 2".into(),
        };
        let _ = writeln!(s, "  {beta:>14}  {conv}");
    }
    s
}

/// G1 over patches in one line: the direction with the largest spread, its mean, sd, s.e.m.
/// and interval beside the whole's, and what bounds a patch.
pub fn patch_g1_line(g: &crate::study::patches::PatchG1) -> String {
    let worst = g
        .directions
        .iter()
        .max_by(|a, b| a.spread.spread.sd.total_cmp(&b.spread.spread.sd));
    let Some(w) = worst else {
        return format!("{} patches ({}): no direction", g.patches, g.method);
    };
    let sp = &w.spread.spread;
    let bound = match w.spread.bound {
        Some(b) => format!("each patch's G1 bounded to {b:.1e}"),
        None => "no bound per patch (raster: its predicted error is the whole's)".into(),
    };
    format!(
        "{} patches ({}){}: G1 across patches, largest spread at (θ {}°, φ {}°): mean {:.4}, sd {:.4}, s.e.m. {:.4}, 95 % [{:.4}, {:.4}], whole {:.4}; {bound}",
        g.patches,
        g.method,
        if g.directions.len() > 1 {
            format!(", {} directions", g.directions.len())
        } else {
            String::new()
        },
        w.spread.theta_deg,
        w.spread.phi_deg,
        sp.mean,
        sp.sd,
        sp.sem,
        sp.ci95[0],
        sp.ci95[1],
        w.spread.whole
    )
}

/// The representative-area study: per window size the largest spread of G1 over the
/// directions, and the smallest size within the tolerance.
pub fn area_text(r: &crate::study::area::AreaRecord) -> String {
    let mut s = String::new();
    let _ = writeln!(
        s,
        "{:>10} {:>8}  {:>10}  at (θ°, φ°)",
        "area", "windows", "largest sd"
    );
    for row in &r.rows {
        let at = row
            .spread
            .iter()
            .zip(&r.directions)
            .filter_map(|(sp, d)| sp.map(|sp| (sp.sd, d)))
            .max_by(|a, b| a.0.total_cmp(&b.0));
        let _ = writeln!(
            s,
            "{:>10} {:>8}  {:>10}  {}",
            format!("1/{}", row.k * row.k),
            row.k * row.k,
            row.worst_sd.map_or("—".into(), |v| format!("{v:.4}")),
            at.map_or("(one window: no spread)".into(), |(_, d)| format!(
                "({}, {})",
                d.theta_deg, d.phi_deg
            )),
        );
    }
    let _ = match r.representative {
        Some(f) => writeln!(
            s,
            "representative area: 1/{:.0} of the surface (G1's sd ≤ {} across windows of that size); each window's G1 certified to {:.1e}",
            1.0 / f,
            r.tolerance,
            r.largest_bound
        ),
        None => writeln!(
            s,
            "no window smaller than the surface keeps G1's sd within {}: the field of view is too small for that tolerance",
            r.tolerance
        ),
    };
    s
}
