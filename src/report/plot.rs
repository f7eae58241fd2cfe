//! PNG plots (plotters, drawn into memory, then encoded and written atomically by the caller).
//! Text uses DejaVu Sans embedded from `assets/` (its licence beside it), so plots need no
//! system fonts.

use std::sync::Once;

use plotters::prelude::*;

use crate::error::{Error, Result};
use crate::study::resolution::StudyRecord;
use crate::study::sweep::SweepRecord;

/// Plot size in pixels.
pub const SIZE: (u32, u32) = (1200, 800);

static FONT: &[u8] = include_bytes!("../../assets/DejaVuSans.ttf");

fn fonts() {
    static ONCE: Once = Once::new();
    ONCE.call_once(|| {
        let _ = plotters::style::register_font("sans-serif", FontStyle::Normal, FONT);
    });
}

fn err<E: std::fmt::Display>(what: &str) -> impl Fn(E) -> Error + '_ {
    move |e| Error::new(what, format!("cannot draw the plot ({e})"))
}

fn encode(buf: Vec<u8>, what: &str) -> Result<Vec<u8>> {
    let img = image::RgbImage::from_raw(SIZE.0, SIZE.1, buf)
        .ok_or_else(|| Error::new(what, "plot buffer of the wrong size"))?;
    let mut out = std::io::Cursor::new(Vec::new());
    img.write_to(&mut out, image::ImageFormat::Png)
        .map_err(err(what))?;
    Ok(out.into_inner())
}

/// A Smith curve's legend, value per row, and dash pattern (dash, gap).
type SmithCurve = (
    &'static str,
    fn(&crate::study::sweep::SweepRow) -> f64,
    u32,
    u32,
);

/// G1 against θ for each φ and method, with the Smith curves (mesh slopes, Beckmann, GGX).
pub fn sweep_png(rec: &SweepRecord) -> Result<Vec<u8>> {
    fonts();
    let what = "sweep.png";
    let mut buf = vec![0u8; (SIZE.0 * SIZE.1 * 3) as usize];
    {
        let root = BitMapBackend::with_buffer(&mut buf, SIZE).into_drawing_area();
        root.fill(&WHITE).map_err(err(what))?;
        let ys = rec.rows.iter().flat_map(|r| {
            [
                r.g1.unwrap_or(1.0),
                r.smith_mesh,
                r.smith_beckmann,
                r.smith_ggx,
            ]
        });
        let ylo = ys.fold(1.0f64, f64::min).max(0.0);
        let ylo = (ylo - 0.05 * (1.0 - ylo)).max(0.0);
        let mut chart = ChartBuilder::on(&root)
            .caption(
                format!(
                    "G1 of {} ({})",
                    rec.info.surface.surface,
                    crate_boundary(rec)
                ),
                ("sans-serif", 24),
            )
            .margin(15)
            .x_label_area_size(50)
            .y_label_area_size(70)
            .build_cartesian_2d(0f64..90f64, ylo..1.005f64)
            .map_err(err(what))?;
        chart
            .configure_mesh()
            .x_desc("θ (degrees)")
            .y_desc("G1")
            .label_style(("sans-serif", 16))
            .draw()
            .map_err(err(what))?;
        let mut phis: Vec<f64> = rec.rows.iter().map(|r| r.phi_deg).collect();
        phis.sort_by(f64::total_cmp);
        phis.dedup();
        for (i, &phi) in phis.iter().enumerate() {
            let c = Palette99::pick(i).to_rgba();
            let at = |m: &str| -> Vec<(f64, f64)> {
                rec.rows
                    .iter()
                    .filter(|r| r.phi_deg == phi && r.method == m)
                    .filter_map(|r| r.g1.map(|g| (r.theta_deg, g)))
                    .collect()
            };
            let smith = |f: fn(&crate::study::sweep::SweepRow) -> f64| -> Vec<(f64, f64)> {
                let mut v: Vec<(f64, f64)> = rec
                    .rows
                    .iter()
                    .filter(|r| r.phi_deg == phi)
                    .map(|r| (r.theta_deg, f(r)))
                    .collect();
                v.dedup_by(|a, b| a.0 == b.0);
                v
            };
            let exact = at("exact");
            if !exact.is_empty() {
                chart
                    .draw_series(LineSeries::new(exact.clone(), c.stroke_width(3)))
                    .map_err(err(what))?
                    .label(format!("exact, φ = {phi}°"))
                    .legend(move |(x, y)| {
                        PathElement::new(vec![(x, y), (x + 20, y)], c.stroke_width(3))
                    });
            }
            let raster = at("raster");
            if !raster.is_empty() {
                chart
                    .draw_series(raster.iter().map(|&p| Cross::new(p, 6, c.stroke_width(2))))
                    .map_err(err(what))?
                    .label(format!(
                        "raster R = {}, φ = {phi}°",
                        rec.info.resolutions.first().copied().unwrap_or(0)
                    ))
                    .legend(move |(x, y)| Cross::new((x + 10, y), 6, c.stroke_width(2)));
            }
            // Smith curves dashed in the φ's colour: long dashes for the mesh's own slopes,
            // short for Beckmann, dots for GGX.
            let models: [SmithCurve; 3] = [
                ("Smith, mesh slopes (dashed)", |r| r.smith_mesh, 12, 6),
                ("Smith Beckmann (short dashes)", |r| r.smith_beckmann, 5, 5),
                ("Smith GGX (dots)", |r| r.smith_ggx, 2, 5),
            ];
            for (name, f, dash, gap) in models {
                let series = chart
                    .draw_series(DashedLineSeries::new(
                        smith(f),
                        dash,
                        gap,
                        c.stroke_width(2),
                    ))
                    .map_err(err(what))?;
                if i == 0 {
                    series.label(name).legend(move |(x, y)| {
                        PathElement::new(vec![(x, y), (x + 20, y)], BLACK.stroke_width(1))
                    });
                }
            }
        }
        chart
            .configure_series_labels()
            .position(SeriesLabelPosition::LowerLeft)
            .label_font(("sans-serif", 16))
            .background_style(WHITE.mix(0.85))
            .border_style(BLACK)
            .draw()
            .map_err(err(what))?;
        root.present().map_err(err(what))?;
    }
    encode(buf, what)
}

fn crate_boundary(rec: &SweepRecord) -> String {
    match rec.info.boundary {
        crate::boundary::BoundaryMode::None => "finite patch".into(),
        crate::boundary::BoundaryMode::Window { fraction } => format!("window {fraction}"),
        crate::boundary::BoundaryMode::Periodic => "periodic".into(),
    }
}

/// Error against resolution (log-log), and raster time against error (the speed/accuracy curve)
/// with the oracle's median time marked.
pub fn study_pngs(rec: &StudyRecord) -> Result<(Vec<u8>, Vec<u8>)> {
    fonts();
    let floor = 1e-9;
    let (rmin, rmax) = rec
        .info
        .resolutions
        .iter()
        .fold((u32::MAX, 0), |(a, b), &r| (a.min(r), b.max(r)));
    let errs: Vec<f64> = rec.rows.iter().map(|r| r.abs_error.max(floor)).collect();
    let (elo, ehi) = errs
        .iter()
        .fold((f64::INFINITY, 0f64), |(a, b), &e| (a.min(e), b.max(e)));
    let (elo, ehi) = if errs.is_empty() {
        (floor, 1.0)
    } else {
        (elo / 2.0, ehi * 2.0)
    };

    let what = "study_error.png";
    let mut buf = vec![0u8; (SIZE.0 * SIZE.1 * 3) as usize];
    {
        let root = BitMapBackend::with_buffer(&mut buf, SIZE).into_drawing_area();
        root.fill(&WHITE).map_err(err(what))?;
        let mut chart = ChartBuilder::on(&root)
            .caption(
                format!("|G1 raster − G1 exact| on {}", rec.info.surface.surface),
                ("sans-serif", 24),
            )
            .margin(15)
            .x_label_area_size(50)
            .y_label_area_size(80)
            .build_cartesian_2d(
                ((rmin as f64) / 1.5..(rmax as f64) * 1.5).log_scale(),
                (elo..ehi).log_scale(),
            )
            .map_err(err(what))?;
        chart
            .configure_mesh()
            .x_desc("resolution R")
            .y_desc("absolute error")
            .label_style(("sans-serif", 16))
            .draw()
            .map_err(err(what))?;
        chart
            .draw_series(rec.rows.iter().map(|r| {
                Circle::new(
                    (r.resolution as f64, r.abs_error.max(floor)),
                    4,
                    BLUE.mix(0.5).filled(),
                )
            }))
            .map_err(err(what))?
            .label("each direction")
            .legend(|(x, y)| Circle::new((x + 10, y), 4, BLUE.mix(0.5).filled()));
        let worst: Vec<(f64, f64)> = rec
            .summary
            .per_resolution
            .iter()
            .map(|&(r, e, _)| (r as f64, e.max(floor)))
            .collect();
        chart
            .draw_series(LineSeries::new(worst, RED.stroke_width(2)))
            .map_err(err(what))?
            .label("largest over directions")
            .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], RED.stroke_width(2)));
        if let (Some(p), Some(c)) = (rec.summary.p, rec.summary.c) {
            let fit: Vec<(f64, f64)> = [rmin as f64, rmax as f64]
                .iter()
                .map(|&r| (r, (c * r.powf(-p)).max(floor)))
                .collect();
            chart
                .draw_series(LineSeries::new(fit, BLACK.stroke_width(1)))
                .map_err(err(what))?
                .label(format!("fit C·R^-p, p = {p:.2}"))
                .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], BLACK));
        }
        chart
            .configure_series_labels()
            .label_font(("sans-serif", 16))
            .background_style(WHITE.mix(0.85))
            .border_style(BLACK)
            .draw()
            .map_err(err(what))?;
        root.present().map_err(err(what))?;
    }
    let error_png = encode(buf, what)?;

    let what = "study_tradeoff.png";
    let mut buf = vec![0u8; (SIZE.0 * SIZE.1 * 3) as usize];
    {
        let root = BitMapBackend::with_buffer(&mut buf, SIZE).into_drawing_area();
        root.fill(&WHITE).map_err(err(what))?;
        let times: Vec<f64> = rec
            .summary
            .per_resolution
            .iter()
            .map(|x| x.2)
            .chain([rec.summary.median_exact_seconds])
            .filter(|t| t.is_finite() && *t > 0.0)
            .collect();
        let (tlo, thi) = times
            .iter()
            .fold((f64::INFINITY, 0f64), |(a, b), &t| (a.min(t), b.max(t)));
        let (tlo, thi) = if times.is_empty() {
            (1e-3, 1.0)
        } else {
            (tlo / 2.0, thi * 2.0)
        };
        let mut chart = ChartBuilder::on(&root)
            .caption(
                "speed against accuracy (raster by resolution; oracle marked)",
                ("sans-serif", 24),
            )
            .margin(15)
            .x_label_area_size(50)
            .y_label_area_size(80)
            .build_cartesian_2d((tlo..thi).log_scale(), (elo..ehi).log_scale())
            .map_err(err(what))?;
        chart
            .configure_mesh()
            .x_desc("seconds per direction")
            .y_desc("largest absolute error")
            .label_style(("sans-serif", 16))
            .draw()
            .map_err(err(what))?;
        let pts: Vec<(f64, f64)> = rec
            .summary
            .per_resolution
            .iter()
            .map(|&(_, e, t)| (t.max(tlo), e.max(floor)))
            .collect();
        chart
            .draw_series(LineSeries::new(pts.clone(), BLUE.stroke_width(2)))
            .map_err(err(what))?
            .label("raster")
            .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], BLUE.stroke_width(2)));
        chart
            .draw_series(
                rec.summary
                    .per_resolution
                    .iter()
                    .zip(&pts)
                    .map(|(&(r, _, _), &p)| {
                        EmptyElement::at(p)
                            + Circle::new((0, 0), 4, BLUE.filled())
                            + Text::new(format!("R = {r}"), (6, -18), ("sans-serif", 14))
                    }),
            )
            .map_err(err(what))?;
        let t = rec.summary.median_exact_seconds;
        if t.is_finite() && t > 0.0 {
            chart
                .draw_series(LineSeries::new(
                    vec![(t, elo), (t, ehi)],
                    RED.stroke_width(2),
                ))
                .map_err(err(what))?
                .label(format!("exact oracle ({t:.3} s, error ≤ bound)"))
                .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], RED.stroke_width(2)));
        }
        chart
            .configure_series_labels()
            .label_font(("sans-serif", 16))
            .background_style(WHITE.mix(0.85))
            .border_style(BLACK)
            .draw()
            .map_err(err(what))?;
        root.present().map_err(err(what))?;
    }
    Ok((error_png, encode(buf, what)?))
}
