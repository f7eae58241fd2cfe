//! PNG plots (plotters, drawn into memory, then encoded and written atomically by the caller).
//! Text uses DejaVu Sans embedded from `assets/` (its licence beside it), so plots need no
//! system fonts.

use std::sync::Once;

use plotters::element::DashedPathElement;
use plotters::prelude::*;

use crate::error::{Error, Result};
use crate::method::Method;
use crate::study::model::Roughness;
use crate::study::resolution::StudyRecord;
use crate::study::sweep::SweepRecord;

/// Plot size in pixels.
pub const SIZE: (u32, u32) = (1200, 800);

static FONT: &[u8] = include_bytes!("../../assets/DejaVuSans.ttf");

pub(crate) fn fonts() {
    static ONCE: Once = Once::new();
    ONCE.call_once(|| {
        let _ = plotters::style::register_font("sans-serif", FontStyle::Normal, FONT);
    });
}

fn err<E: std::fmt::Display>(what: &str) -> impl Fn(E) -> Error + '_ {
    move |e| Error::new(what, format!("cannot draw the plot ({e})"))
}

/// Draws on a white plot-sized canvas and returns it encoded as PNG.
fn canvas(
    what: &str,
    draw: impl FnOnce(&DrawingArea<BitMapBackend<'_>, plotters::coord::Shift>) -> Result<()>,
) -> Result<Vec<u8>> {
    canvas_of(what, SIZE, draw)
}

/// Draws on a white canvas of `size` pixels and returns it encoded as PNG.
fn canvas_of(
    what: &str,
    size: (u32, u32),
    draw: impl FnOnce(&DrawingArea<BitMapBackend<'_>, plotters::coord::Shift>) -> Result<()>,
) -> Result<Vec<u8>> {
    let mut buf = vec![0u8; (size.0 * size.1 * 3) as usize];
    {
        let root = BitMapBackend::with_buffer(&mut buf, size).into_drawing_area();
        root.fill(&WHITE).map_err(err(what))?;
        draw(&root)?;
        root.present().map_err(err(what))?;
    }
    encode(buf, size, what)
}

fn encode(buf: Vec<u8>, size: (u32, u32), what: &str) -> Result<Vec<u8>> {
    let img = image::RgbImage::from_raw(size.0, size.1, buf)
        .ok_or_else(|| Error::new(what, "plot buffer of the wrong size"))?;
    let mut out = std::io::Cursor::new(Vec::new());
    img.write_to(&mut out, image::ImageFormat::Png)
        .map_err(err(what))?;
    Ok(out.into_inner())
}

/// A Smith curve: its name, value per row, and dash pattern (dash, gap) in pixels.
type SmithCurve = (
    &'static str,
    fn(&crate::study::sweep::SweepRow) -> f64,
    u32,
    u32,
);

/// The three Smith predictions: long dashes with hollow circles for the mesh's own slopes
/// (which on periodic surfaces coincides with exact, so the markers keep it visible), short
/// dashes for Beckmann, dots for GGX.
const SMITH: [SmithCurve; 3] = [
    ("Smith (mesh slopes)", |r| r.smith_mesh, 12, 6),
    ("Smith Beckmann", |r| r.smith_beckmann, 6, 5),
    ("Smith GGX", |r| r.smith_ggx, 2, 4),
];

/// The same with fitted Beckmann and GGX (`sweep --models FIT.json`).
const FITTED: [SmithCurve; 3] = [
    SMITH[0],
    (
        "Beckmann, fitted",
        |r| r.fit_beckmann.unwrap_or(r.smith_beckmann),
        6,
        5,
    ),
    ("GGX, fitted", |r| r.fit_ggx.unwrap_or(r.smith_ggx), 2, 4),
];

/// The most φ the sweep's legend names, each by its colour (beyond, every k-th): with the
/// series' five entries they fill the upper panel's height.
pub const MAX_PHI_LABELS: usize = 14;

/// One series of the difference panel: φ index, series name, dash pattern, (θ, pp) points.
type Difference = (usize, &'static str, u32, u32, Vec<(f64, f64)>);

/// A quiet grid: no light lines, pale bold lines, so the data stays in front.
const GRID: RGBAColor = RGBAColor(0, 0, 0, 0.08);
const NO_LINES: RGBAColor = RGBAColor(255, 255, 255, 0.0);

/// The sweep's chart (θ in degrees against G1).
type SweepChart<'a> = ChartContext<
    'a,
    BitMapBackend<'a>,
    Cartesian2d<plotters::coord::types::RangedCoordf64, plotters::coord::types::RangedCoordf64>,
>;

/// A legend entry that stands for no series of its own: `label`, drawn by `sample`.
fn legend_entry<'a, E>(
    chart: &mut SweepChart<'a>,
    what: &str,
    label: impl Into<String>,
    sample: impl Fn((i32, i32)) -> E + 'a,
) -> Result<()>
where
    E: IntoDynElement<'a, BitMapBackend<'a>, (i32, i32)>,
{
    chart
        .draw_series(std::iter::empty::<Circle<(f64, f64), i32>>())
        .map_err(err(what))?
        .label(label)
        .legend(sample);
    Ok(())
}

/// G1 against θ for each φ and method, with the Smith curves, and under it the difference to
/// exact in percentage points (what a reader of such a plot is looking for). The legend names
/// each φ by its colour and each series by its style (a solid line for exact, crosses for
/// raster, the dash pattern and markers of each Smith model, in black): an entry per φ and
/// series ran off the image with a dozen φ. Beyond [`MAX_PHI_LABELS`] φ, every k-th is named.
pub fn sweep_png(rec: &SweepRecord) -> Result<Vec<u8>> {
    fonts();
    let what = "sweep.png";
    // Fitted models (`--models`) are drawn where the moment-matched ones would be.
    let curves = if rec.models.is_some() { FITTED } else { SMITH };
    let png = canvas(what, |root| {
        let (top, bottom) = root.split_vertically(SIZE.1 * 68 / 100);
        let ys = rec.rows.iter().flat_map(|r| {
            [
                r.g1.unwrap_or(1.0),
                r.smith_mesh,
                r.fit_beckmann.unwrap_or(r.smith_beckmann),
                r.fit_ggx.unwrap_or(r.smith_ggx),
            ]
        });
        let caption = format!(
            "G1 of {} ({})",
            rec.info.surface.surface,
            rec.info.boundary.description()
        );
        let mut chart = g1_panel(&top, what, &caption, ys.fold(1.0f64, f64::min))?;
        let mut phis: Vec<f64> = rec.rows.iter().map(|r| r.phi_deg).collect();
        phis.sort_by(f64::total_cmp);
        phis.dedup();
        let every = phis.len().div_ceil(MAX_PHI_LABELS);
        // Differences to exact (pp), drawn below once the ranges are known.
        let mut diffs: Vec<Difference> = vec![];
        for (i, &phi) in phis.iter().enumerate() {
            diffs.extend(sweep_phi(
                &mut chart,
                rec,
                curves,
                (i, phi),
                i % every == 0,
            )?);
        }
        sweep_legend(&mut chart, rec, curves)?;

        sweep_differences(&bottom, curves, diffs)
    })?;
    Ok(png)
}

/// One φ's series on the sweep's chart: exact (a line), raster (crosses), and the Smith
/// curves (dashed), in the φ's colour, with its legend entry where `named`; returns their
/// differences to exact for the lower panel.
fn sweep_phi(
    chart: &mut SweepChart<'_>,
    rec: &SweepRecord,
    curves: [SmithCurve; 3],
    (i, phi): (usize, f64),
    named: bool,
) -> Result<Vec<Difference>> {
    let what = "sweep.png";
    let exact_of = |phi: f64, theta: f64| {
        rec.rows
            .iter()
            .find(|r| r.phi_deg == phi && r.theta_deg == theta && r.method == Method::Exact)
            .and_then(|r| r.g1)
    };
    let mut diffs: Vec<Difference> = vec![];
    let c = Palette99::pick(i).to_rgba();
    let at = |m: Method| -> Vec<(f64, f64)> {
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
    let minus_exact = |v: &[(f64, f64)]| -> Vec<(f64, f64)> {
        v.iter()
            .filter_map(|&(t, g)| exact_of(phi, t).map(|e| (t, 100.0 * (g - e))))
            .collect()
    };
    let exact = at(Method::Exact);
    if !exact.is_empty() {
        chart
            .draw_series(LineSeries::new(exact.clone(), c.stroke_width(3)))
            .map_err(err(what))?;
    }
    let raster = at(Method::Raster);
    if !raster.is_empty() {
        chart
            .draw_series(raster.iter().map(|&p| Cross::new(p, 6, c.stroke_width(2))))
            .map_err(err(what))?;
        diffs.push((i, "raster", 0, 0, minus_exact(&raster)));
    }
    // The φ's entry: its colour.
    if named {
        legend_entry(chart, what, format!("φ = {phi}°"), move |(x, y)| {
            PathElement::new(vec![(x, y), (x + 24, y)], c.stroke_width(5))
        })?;
    }
    for (k, (name, f, dash, gap)) in curves.into_iter().enumerate() {
        let pts = smith(f);
        chart
            .draw_series(DashedLineSeries::new(
                pts.clone(),
                dash,
                gap,
                c.stroke_width(2),
            ))
            .map_err(err(what))?;
        if k == 0 {
            chart
                .draw_series(pts.iter().map(|&p| Circle::new(p, 5, c.stroke_width(2))))
                .map_err(err(what))?;
        }
        diffs.push((i, name, dash, gap, minus_exact(&pts)));
    }
    Ok(diffs)
}

/// The sweep's style entries (exact, raster, each Smith curve) in black, and the legend box.
fn sweep_legend(
    chart: &mut SweepChart<'_>,
    rec: &SweepRecord,
    curves: [SmithCurve; 3],
) -> Result<()> {
    let what = "sweep.png";
    // The series' entries: their styles, in black.
    let ink = BLACK.to_rgba();
    let methods = [Method::Exact, Method::Raster].map(|m| rec.rows.iter().any(|r| r.method == m));
    if methods[0] {
        legend_entry(chart, what, "exact", move |(x, y)| {
            PathElement::new(vec![(x, y), (x + 24, y)], ink.stroke_width(3))
        })?;
    }
    if methods[1] {
        let r = rec.info.resolutions.first().copied().unwrap_or(0);
        legend_entry(chart, what, format!("raster R = {r}"), move |(x, y)| {
            Cross::new((x + 12, y), 6, ink.stroke_width(2))
        })?;
    }
    for (k, (name, _, dash, gap)) in curves.into_iter().enumerate() {
        legend_entry(chart, what, name, move |(x, y)| {
            let line =
                DashedPathElement::new(vec![(x, y), (x + 24, y)], dash, gap, ink.stroke_width(2));
            let mark = Circle::new((x + 12, y), if k == 0 { 5 } else { 0 }, ink.stroke_width(2));
            EmptyElement::at((0, 0)) + line + mark
        })?;
    }
    chart
        .configure_series_labels()
        .position(SeriesLabelPosition::LowerLeft)
        .label_font(("sans-serif", 15))
        .legend_area_size(36)
        .background_style(WHITE.mix(0.9))
        .border_style(BLACK.mix(0.4))
        .draw()
        .map_err(err(what))?;

    Ok(())
}

/// The sweep's lower panel: each series' difference to exact, in percentage points.
fn sweep_differences(
    bottom: &DrawingArea<BitMapBackend<'_>, plotters::coord::Shift>,
    curves: [SmithCurve; 3],
    diffs: Vec<Difference>,
) -> Result<()> {
    let what = "sweep.png";
    // The difference panel.
    let span = diffs
        .iter()
        .flat_map(|d| d.4.iter().map(|p| p.1.abs()))
        .fold(0.0f64, f64::max)
        .max(1e-3)
        * 1.1;
    let mut lower = difference_panel(bottom, what, span, "− exact (pp)")?;
    for (i, name, dash, gap, pts) in diffs {
        let c = Palette99::pick(i).to_rgba();
        if name == "raster" {
            lower
                .draw_series(pts.iter().map(|&p| Cross::new(p, 6, c.stroke_width(2))))
                .map_err(err(what))?;
        } else {
            lower
                .draw_series(DashedLineSeries::new(
                    pts.clone(),
                    dash,
                    gap,
                    c.stroke_width(2),
                ))
                .map_err(err(what))?;
            if name == curves[0].0 {
                lower
                    .draw_series(pts.iter().map(|&p| Circle::new(p, 5, c.stroke_width(2))))
                    .map_err(err(what))?;
            }
        }
    }
    Ok(())
}

/// The upper panel of a chart against θ: G1 from a little below `lowest` to 1, captioned.
fn g1_panel<'a>(
    top: &DrawingArea<BitMapBackend<'a>, plotters::coord::Shift>,
    what: &str,
    caption: &str,
    lowest: f64,
) -> Result<SweepChart<'a>> {
    let ylo = lowest.max(0.0);
    let ylo = (ylo - 0.05 * (1.0 - ylo)).max(0.0);
    let mut chart = ChartBuilder::on(top)
        .caption(caption, ("sans-serif", 24))
        .margin(15)
        .x_label_area_size(35)
        .y_label_area_size(70)
        .build_cartesian_2d(0f64..90f64, ylo..1.005f64)
        .map_err(err(what))?;
    chart
        .configure_mesh()
        .light_line_style(NO_LINES)
        .bold_line_style(GRID)
        .label_style(("sans-serif", 16))
        .x_labels(10)
        .y_labels(8)
        .y_desc("G1")
        .draw()
        .map_err(err(what))?;
    Ok(chart)
}

/// The lower panel of a chart against θ: differences in percentage points within ±`span`,
/// with the zero line, labelled `y_desc`.
fn difference_panel<'a>(
    bottom: &DrawingArea<BitMapBackend<'a>, plotters::coord::Shift>,
    what: &str,
    span: f64,
    y_desc: &str,
) -> Result<SweepChart<'a>> {
    let mut lower = ChartBuilder::on(bottom)
        .margin(15)
        .margin_top(0)
        .x_label_area_size(45)
        .y_label_area_size(70)
        .build_cartesian_2d(0f64..90f64, -span..span)
        .map_err(err(what))?;
    lower
        .configure_mesh()
        .light_line_style(NO_LINES)
        .bold_line_style(GRID)
        .label_style(("sans-serif", 16))
        .x_labels(10)
        .y_labels(5)
        .x_desc("θ (degrees)")
        .y_desc(y_desc)
        .draw()
        .map_err(err(what))?;
    lower
        .draw_series(LineSeries::new(
            [(0.0, 0.0), (90.0, 0.0)],
            BLACK.stroke_width(1),
        ))
        .map_err(err(what))?;
    Ok(lower)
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

    let error_png = study_error_png(rec, (rmin, rmax), (elo, ehi), floor)?;
    let tradeoff_png = study_tradeoff_png(rec, (elo, ehi), floor)?;
    Ok((error_png, tradeoff_png))
}

/// The study's error against resolution, log-log: each direction, the largest, the fit.
fn study_error_png(
    rec: &StudyRecord,
    (rmin, rmax): (u32, u32),
    (elo, ehi): (f64, f64),
    floor: f64,
) -> Result<Vec<u8>> {
    let what = "study_error.png";
    canvas(what, |root| {
        let mut chart = ChartBuilder::on(root)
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
            .light_line_style(NO_LINES)
            .bold_line_style(GRID)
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
        Ok(())
    })
}

/// The study's speed against accuracy: the raster by resolution, the oracle's time marked.
fn study_tradeoff_png(rec: &StudyRecord, (elo, ehi): (f64, f64), floor: f64) -> Result<Vec<u8>> {
    let what = "study_tradeoff.png";
    canvas(what, |root| {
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
        let mut chart = ChartBuilder::on(root)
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
            .light_line_style(NO_LINES)
            .bold_line_style(GRID)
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
        Ok(())
    })
}

/// How a heat map's values map to colours.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum HeatScale {
    /// Low to high on viridis, over the values' range.
    Sequential,
    /// Blue below `centre`, white at it, red above, over a range symmetric about it: where a
    /// value is telling by how far and which way it leaves `centre` (Smith's ratio, 1).
    Diverging { centre: f64 },
}

/// A heat map over the normal bins: φm across, θm up, colour by value (blank: no value).
pub fn heatmap_png(
    title: &str,
    bins: crate::study::normals::NormalBins,
    values: &[Option<f64>],
    scale: HeatScale,
) -> Result<Vec<u8>> {
    fonts();
    let what = "heat map";
    let finite: Vec<f64> = values
        .iter()
        .flatten()
        .copied()
        .filter(|v| v.is_finite())
        .collect();
    let (lo, hi) = finite
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &v| {
            (a.min(v), b.max(v))
        });
    let (lo, hi) = if finite.is_empty() {
        (0.0, 1.0)
    } else if hi > lo {
        (lo, hi)
    } else {
        (lo - 0.5, hi + 0.5)
    };
    let (lo, hi, colour): (f64, f64, fn(f64) -> RGBColor) = match scale {
        HeatScale::Sequential => (lo, hi, colour),
        HeatScale::Diverging { centre } => {
            let half = (centre - lo).abs().max((hi - centre).abs()).max(1e-12);
            (centre - half, centre + half, diverging)
        }
    };
    let png = canvas(what, |root| {
        let (main, bar) = root.split_horizontally(SIZE.0 - 160);
        let mut chart = ChartBuilder::on(&main)
            .caption(title, ("sans-serif", 24))
            .margin(15)
            .x_label_area_size(50)
            .y_label_area_size(70)
            .build_cartesian_2d(-180f64..180f64, 0f64..90f64)
            .map_err(err(what))?;
        chart
            .configure_mesh()
            .light_line_style(NO_LINES)
            .bold_line_style(GRID)
            .disable_mesh()
            .x_desc("φm (degrees)")
            .y_desc("θm (degrees)")
            .label_style(("sans-serif", 16))
            .draw()
            .map_err(err(what))?;
        let (dt, dp) = (90.0 / bins.n_theta as f64, 360.0 / bins.n_phi as f64);
        let cells = (0..bins.n_theta)
            .flat_map(|i| (0..bins.n_phi).map(move |j| (i, j)))
            .filter_map(|(i, j)| {
                let v = values[i * bins.n_phi + j]?;
                let x0 = -180.0 + j as f64 * dp;
                let y0 = i as f64 * dt;
                Some(Rectangle::new(
                    [(x0, y0), (x0 + dp, y0 + dt)],
                    colour((v - lo) / (hi - lo)).filled(),
                ))
            });
        chart.draw_series(cells).map_err(err(what))?;
        // Colour bar with its range.
        let bar = bar.margin(60, 60, 20, 20);
        let middle = match scale {
            HeatScale::Diverging { centre } => Some(format!("{centre}")),
            HeatScale::Sequential => None,
        };
        colour_bar(
            &bar,
            what,
            colour,
            30,
            [format!("{hi:.4}"), format!("{lo:.4}")],
            middle,
        )?;
        Ok(())
    })?;
    Ok(png)
}

/// The colour at t of a ramp linear between its stops (t from 0 to 1, the stops' t rising
/// from 0 to 1): the one interpolation behind every colour map of the reports.
pub(crate) fn ramp(stops: &[(f64, [f64; 3])], t: f64) -> [u8; 3] {
    let t = t.clamp(0.0, 1.0);
    let k = stops
        .iter()
        .position(|s| s.0 >= t)
        .unwrap_or(stops.len() - 1)
        .max(1);
    let (a, b) = (stops[k - 1], stops[k]);
    let u = (t - a.0) / (b.0 - a.0);
    [0, 1, 2].map(|i| (a.1[i] + u * (b.1[i] - a.1[i])).round() as u8)
}

fn rgb(c: [u8; 3]) -> RGBColor {
    RGBColor(c[0], c[1], c[2])
}

/// Blue (0) through white (½) to red (1): a diverging map, its middle the centre value.
fn diverging(t: f64) -> RGBColor {
    const STOPS: [(f64, [f64; 3]); 5] = [
        (0.0, [33.0, 102.0, 172.0]),
        (0.25, [103.0, 169.0, 207.0]),
        (0.5, [247.0, 247.0, 247.0]),
        (0.75, [239.0, 138.0, 98.0]),
        (1.0, [178.0, 24.0, 43.0]),
    ];
    rgb(ramp(&STOPS, t))
}

/// A perceptually ordered colour ramp (dark blue → teal → yellow) for t in [0, 1].
fn colour(t: f64) -> RGBColor {
    const STOPS: [(f64, [f64; 3]); 4] = [
        (0.0, [68.0, 1.0, 84.0]),
        (0.33, [59.0, 82.0, 139.0]),
        (0.66, [33.0, 145.0, 140.0]),
        (1.0, [253.0, 231.0, 37.0]),
    ];
    rgb(ramp(&STOPS, t))
}

/// G2 against the light's θ for each light φ and method, with both Smith forms.
pub fn g2_png(title: &str, rows: &[crate::study::g2::G2Row]) -> Result<Vec<u8>> {
    fonts();
    let what = "g2.png";
    // The θ axis ends where the lights do.
    let tmax = rows
        .iter()
        .map(|r| r.light_theta_deg)
        .fold(0.0f64, f64::max)
        .max(1.0);
    let png = canvas(what, |root| {
        let mut chart = ChartBuilder::on(root)
            .caption(title, ("sans-serif", 24))
            .margin(15)
            .x_label_area_size(50)
            .y_label_area_size(70)
            .build_cartesian_2d(0f64..tmax, 0f64..1.02f64)
            .map_err(err(what))?;
        chart
            .configure_mesh()
            .light_line_style(NO_LINES)
            .bold_line_style(GRID)
            .x_label_formatter(&|v| format!("{v:.0}"))
            .x_desc("light θ (degrees)")
            .y_desc("G2")
            .label_style(("sans-serif", 16))
            .draw()
            .map_err(err(what))?;
        let mut phis: Vec<f64> = rows.iter().map(|r| r.light_phi_deg).collect();
        phis.sort_by(f64::total_cmp);
        phis.dedup();
        for (i, &phi) in phis.iter().enumerate() {
            let c = Palette99::pick(i).to_rgba();
            for (m, dash) in [(Method::Exact, None), (Method::Raster, Some(()))] {
                let pts: Vec<(f64, f64)> = rows
                    .iter()
                    .filter(|r| r.light_phi_deg == phi && r.method == m)
                    .filter_map(|r| r.g2.map(|g| (r.light_theta_deg, g)))
                    .collect();
                if pts.is_empty() {
                    continue;
                }
                if dash.is_none() {
                    chart
                        .draw_series(LineSeries::new(pts, c.stroke_width(3)))
                        .map_err(err(what))?
                        .label(format!("exact, light φ = {phi}°"))
                        .legend(move |(x, y)| {
                            PathElement::new(vec![(x, y), (x + 20, y)], c.stroke_width(3))
                        });
                } else {
                    chart
                        .draw_series(pts.iter().map(|&p| Cross::new(p, 6, c.stroke_width(2))))
                        .map_err(err(what))?
                        .label(format!("raster, light φ = {phi}°"))
                        .legend(move |(x, y)| Cross::new((x + 10, y), 6, c.stroke_width(2)));
                }
            }
            let mut first: Vec<&crate::study::g2::G2Row> =
                rows.iter().filter(|r| r.light_phi_deg == phi).collect();
            first.dedup_by(|a, b| a.light_theta_deg == b.light_theta_deg);
            let sep: Vec<(f64, f64)> = first
                .iter()
                .map(|r| (r.light_theta_deg, r.smith_separable))
                .collect();
            let cor: Vec<(f64, f64)> = first
                .iter()
                .map(|r| (r.light_theta_deg, r.smith_correlated))
                .collect();
            let dir: Vec<(f64, f64)> = first
                .iter()
                .map(|r| (r.light_theta_deg, r.smith_direction_correlated))
                .collect();
            // Each legend sample is drawn as its series: the φ's colour and the dash pattern.
            for (name, pts, dash, gap) in [
                ("Smith separable", sep, 5u32, 5u32),
                ("Smith height-correlated", cor, 12, 6),
                ("Smith direction-correlated", dir, 2, 3),
            ] {
                chart
                    .draw_series(DashedLineSeries::new(pts, dash, gap, c.stroke_width(2)))
                    .map_err(err(what))?
                    .label(format!("{name}, light φ = {phi}°"))
                    .legend(move |(x, y)| {
                        DashedPathElement::new(
                            vec![(x, y), (x + 24, y)],
                            dash,
                            gap,
                            c.stroke_width(2),
                        )
                    });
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
        Ok(())
    })?;
    Ok(png)
}

/// The fit picture's size: a row of two panels for each fitted model.
const FIT_ROW: (u32, u32) = (1600, 420);

/// At most this many azimuths drawn as curves in a fit's panels (spread over those measured).
const FIT_CURVES: usize = 4;

/// A fit, a row per model (small multiples): on the left measured G1 (markers) and the model
/// (lines) against θ for a few azimuths; on the right model − measured over θ × φ, in
/// percentage points on a diverging scale centred on 0 and shared by every row, the RMSE in
/// the row's title. The axes end where the measured directions end.
pub fn fit_png(rec: &crate::study::fit::FitRecord) -> Result<Vec<u8>> {
    fonts();
    let what = "fit.png";
    let rows = &rec.directions;
    let mut phis: Vec<f64> = rows.iter().map(|r| r.phi_deg).collect();
    phis.sort_by(f64::total_cmp);
    phis.dedup();
    let mut thetas: Vec<f64> = rows.iter().map(|r| r.theta_deg).collect();
    thetas.sort_by(f64::total_cmp);
    thetas.dedup();
    let step = phis.len().div_ceil(FIT_CURVES).max(1);
    let shown: Vec<f64> = phis.iter().step_by(step).copied().collect();
    let tmax = thetas.last().copied().unwrap_or(90.0).max(1.0);
    let diff = |f: &crate::study::fit::ModelFit, r: &crate::study::fit::FitRow| {
        let dir = crate::direction::Direction {
            theta_deg: r.theta_deg,
            phi_deg: r.phi_deg,
        };
        100.0 * (f.model.g1(&f.roughness(), dir) - r.g1)
    };
    let span = rec
        .fits
        .iter()
        .flat_map(|f| rows.iter().map(move |r| diff(f, r).abs()))
        .fold(0.0f64, f64::max)
        .max(1e-3);
    let size = (FIT_ROW.0, FIT_ROW.1 * rec.fits.len().max(1) as u32);
    canvas_of(what, size, |root| {
        let panels = root.split_evenly((rec.fits.len().max(1), 1));
        for (f, area) in rec.fits.iter().zip(&panels) {
            let (left, right) = area.split_horizontally(FIT_ROW.0 * 55 / 100);
            let title = format!(
                "{}: {} (RMSE {:.2} pp, max {:.2} pp)",
                f.label(),
                short_params(&f.roughness(), f.form),
                100.0 * f.misfit.rmse,
                100.0 * f.misfit.max_abs_error
            );
            fit_curves(&left, what, rec, f, &shown, tmax, &title)?;
            fit_heat(&right, what, rec, f, (&thetas, &phis), span, &diff)?;
        }
        Ok(())
    })
}

/// A fit row's left panel: measured G1 (markers) and the model (line) against θ, one colour
/// per azimuth in `shown`.
fn fit_curves(
    area: &DrawingArea<BitMapBackend<'_>, plotters::coord::Shift>,
    what: &str,
    rec: &crate::study::fit::FitRecord,
    f: &crate::study::fit::ModelFit,
    shown: &[f64],
    tmax: f64,
    title: &str,
) -> Result<()> {
    use crate::direction::Direction;
    let lowest = rec.directions.iter().map(|r| r.g1).fold(1.0f64, f64::min);
    let ylo = (lowest - 0.05 * (1.0 - lowest)).max(0.0);
    let mut chart = ChartBuilder::on(area)
        .caption(title, ("sans-serif", 19))
        .margin(12)
        .x_label_area_size(40)
        .y_label_area_size(60)
        .build_cartesian_2d(0f64..tmax, ylo..1.005f64)
        .map_err(err(what))?;
    chart
        .configure_mesh()
        .light_line_style(NO_LINES)
        .bold_line_style(GRID)
        .label_style(("sans-serif", 15))
        .x_label_formatter(&|v| format!("{v:.0}"))
        .x_desc("θ (degrees)")
        .y_desc("G1")
        .draw()
        .map_err(err(what))?;
    let r = f.roughness();
    for (i, &phi) in shown.iter().enumerate() {
        let c = Palette99::pick(i).to_rgba();
        let measured = rec.directions.iter().filter(|d| d.phi_deg == phi);
        chart
            .draw_series(measured.map(|d| Circle::new((d.theta_deg, d.g1), 4, c.stroke_width(2))))
            .map_err(err(what))?
            .label(format!("φ = {phi}°"))
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], c.stroke_width(4)));
        let n = 200;
        let model = (0..=n).map(|k| {
            let t = tmax * k as f64 / n as f64;
            let dir = Direction {
                theta_deg: t,
                phi_deg: phi,
            };
            (t, f.model.g1(&r, dir))
        });
        chart
            .draw_series(LineSeries::new(model, c.stroke_width(2)))
            .map_err(err(what))?;
    }
    chart
        .configure_series_labels()
        .position(SeriesLabelPosition::LowerLeft)
        .label_font(("sans-serif", 14))
        .background_style(WHITE.mix(0.9))
        .border_style(BLACK.mix(0.4))
        .draw()
        .map_err(err(what))?;
    Ok(())
}

/// A fit row's right panel: model − measured (pp) over θ × φ, each measured direction a cell,
/// on a diverging scale from −`span` to `span`, with its colour bar.
fn fit_heat(
    area: &DrawingArea<BitMapBackend<'_>, plotters::coord::Shift>,
    what: &str,
    rec: &crate::study::fit::FitRecord,
    f: &crate::study::fit::ModelFit,
    (thetas, phis): (&[f64], &[f64]),
    span: f64,
    diff: &dyn Fn(&crate::study::fit::ModelFit, &crate::study::fit::FitRow) -> f64,
) -> Result<()> {
    let (w, _) = area.dim_in_pixel();
    let (map, bar) = area.split_horizontally(w - 110);
    // Cell edges halfway between the measured values, the outer ones a half step out.
    let edges = |v: &[f64]| -> Vec<f64> {
        let mut e = vec![];
        for k in 0..=v.len() {
            e.push(match (k.checked_sub(1).map(|j| v[j]), v.get(k)) {
                (Some(a), Some(&b)) => 0.5 * (a + b),
                (None, Some(&b)) => b - 0.5 * v.get(1).map_or(1.0, |c| c - b),
                (Some(a), None) => a + 0.5 * (a - v[v.len().saturating_sub(2)]).max(1e-9),
                (None, None) => 0.0,
            });
        }
        e
    };
    let (te, pe) = (edges(thetas), edges(phis));
    let (x0, x1) = (pe[0], pe[pe.len() - 1]);
    let (y0, y1) = (te[0].max(0.0), te[te.len() - 1]);
    let mut chart = ChartBuilder::on(&map)
        .caption("model − measured (pp)", ("sans-serif", 17))
        .margin(12)
        .x_label_area_size(40)
        .y_label_area_size(55)
        .build_cartesian_2d(x0..x1, y0..y1)
        .map_err(err(what))?;
    chart
        .configure_mesh()
        .disable_mesh()
        .label_style(("sans-serif", 15))
        .x_label_formatter(&|v| format!("{v:.0}"))
        .y_label_formatter(&|v| format!("{v:.0}"))
        .x_desc("φ (degrees)")
        .y_desc("θ (degrees)")
        .draw()
        .map_err(err(what))?;
    let cells = rec.directions.iter().filter_map(|r| {
        let i = thetas.iter().position(|&t| t == r.theta_deg)?;
        let j = phis.iter().position(|&p| p == r.phi_deg)?;
        let t = 0.5 + 0.5 * diff(f, r) / span;
        Some(Rectangle::new(
            [(pe[j], te[i].max(0.0)), (pe[j + 1], te[i + 1])],
            diverging(t).filled(),
        ))
    });
    chart.draw_series(cells).map_err(err(what))?;
    let bar = bar.margin(50, 50, 10, 10);
    colour_bar(
        &bar,
        what,
        diverging,
        24,
        [format!("+{span:.2}"), format!("−{span:.2}")],
        Some("0".into()),
    )?;
    Ok(())
}

/// A vertical colour bar `width` pixels wide, `colour` from 1 at the top to 0 at the bottom,
/// labelled with `[top, bottom]` and, where given, its middle.
fn colour_bar(
    bar: &DrawingArea<BitMapBackend<'_>, plotters::coord::Shift>,
    what: &str,
    colour: fn(f64) -> RGBColor,
    width: i32,
    [top, bottom]: [String; 2],
    middle: Option<String>,
) -> Result<()> {
    let (_, h) = bar.dim_in_pixel();
    for k in 0..h {
        let t = 1.0 - k as f64 / h.max(1) as f64;
        bar.draw(&Rectangle::new(
            [(0, k as i32), (width, k as i32 + 1)],
            colour(t).filled(),
        ))
        .map_err(err(what))?;
    }
    let h = h as i32;
    let labels = [(Some(top), 0), (Some(bottom), h - 14), (middle, h / 2 - 7)];
    for (label, y) in labels {
        if let Some(l) = label {
            bar.draw(&Text::new(l, (width + 6, y), ("sans-serif", 14)))
                .map_err(err(what))?;
        }
    }
    Ok(())
}

/// "α 0.231" or "αu 0.30 αv 0.12 ψ 31°", for a legend.
fn short_params(r: &Roughness, form: crate::study::model::Form) -> String {
    match form {
        crate::study::model::Form::Isotropic => format!("α {:.4}", r.alpha_u),
        crate::study::model::Form::Anisotropic => format!(
            "αu {:.3} αv {:.3} ψ {:.0}°",
            r.alpha_u, r.alpha_v, r.angle_deg
        ),
    }
}

/// α (α_u for an anisotropic fit) against the sampling interval, log-log (x drawn as ln dx,
/// labelled in dx: a log axis within one decade carries no labels), one series per fit,
/// with the patches' bootstrap 95 % interval as error bars where the run has patches.
pub fn scales_png(name: &str, r: &crate::study::scales::ScalesRecord) -> Result<Vec<u8>> {
    let what = "scales.png";
    let first = |p: &str| p == "alpha" || p == "alpha_u";
    let points: Vec<(usize, f64, f64, Option<[f64; 2]>)> = r
        .scales
        .iter()
        .flat_map(|k| {
            k.fits
                .iter()
                .enumerate()
                .filter(|(_, p)| first(&p.parameter))
                .map(move |(n, p)| (n, k.dx, p.value, p.patches_ci95))
        })
        .collect();
    let (mut lo, mut hi) = (f64::INFINITY, 0.0f64);
    for (_, _, v, ci) in &points {
        let (a, b) = ci.map_or((*v, *v), |c| (c[0].min(*v), c[1].max(*v)));
        lo = lo.min(a);
        hi = hi.max(b);
    }
    let (lo, hi) = (lo.max(1e-6) / 1.3, hi.max(1e-6) * 1.3);
    let dx: Vec<f64> = r.scales.iter().map(|k| k.dx).collect();
    let (xlo, xhi) = (
        dx.iter().copied().fold(f64::INFINITY, f64::min) / 1.4,
        dx.iter().copied().fold(0.0, f64::max) * 1.4,
    );
    canvas(what, |root| {
        let mut chart = ChartBuilder::on(root)
            .caption(
                format!(
                    "fitted α against the sampling interval, {}",
                    name.rsplit('/').next().unwrap_or(name)
                ),
                ("sans-serif", 22),
            )
            .margin(15)
            .x_label_area_size(50)
            .y_label_area_size(80)
            .build_cartesian_2d(xlo.ln()..xhi.ln(), (lo..hi).log_scale())
            .map_err(err(what))?;
        chart
            .configure_mesh()
            .light_line_style(NO_LINES)
            .bold_line_style(GRID)
            .x_desc(if r.metres {
                "sampling interval dx, metres (every s-th point)"
            } else {
                "sampling interval dx (every s-th point)"
            })
            .y_desc("α (α_u)")
            .x_labels(8)
            .x_label_formatter(&|v| format!("{:.2e}", v.exp()))
            .y_label_formatter(&|v| {
                if *v >= 0.01 {
                    format!("{v:.3}")
                } else {
                    format!("{v:.1e}")
                }
            })
            .label_style(("sans-serif", 16))
            .draw()
            .map_err(err(what))?;
        for (i, p) in r.scales[0]
            .fits
            .iter()
            .enumerate()
            .filter(|(_, p)| first(&p.parameter))
        {
            let c = Palette99::pick(i).to_rgba();
            let mine: Vec<&(usize, f64, f64, Option<[f64; 2]>)> =
                points.iter().filter(|q| q.0 == i).collect();
            let form = p.form.word();
            chart
                .draw_series(LineSeries::new(
                    mine.iter().map(|q| (q.1.ln(), q.2)),
                    c.stroke_width(2),
                ))
                .map_err(err(what))?
                .label(format!("{} {form}", p.model.label()))
                .legend(move |(x, y)| {
                    PathElement::new(vec![(x, y), (x + 20, y)], c.stroke_width(3))
                });
            chart
                .draw_series(
                    mine.iter()
                        .map(|q| Circle::new((q.1.ln(), q.2), 4, c.filled())),
                )
                .map_err(err(what))?;
            chart
                .draw_series(mine.iter().filter_map(|q| {
                    let ci = q.3?;
                    Some(ErrorBar::new_vertical(
                        q.1.ln(),
                        ci[0],
                        q.2,
                        ci[1],
                        c.stroke_width(2),
                        10,
                    ))
                }))
                .map_err(err(what))?;
        }
        chart
            .configure_series_labels()
            .position(SeriesLabelPosition::UpperLeft)
            .label_font(("sans-serif", 15))
            .background_style(WHITE.mix(0.9))
            .border_style(BLACK.mix(0.4))
            .draw()
            .map_err(err(what))?;
        Ok(())
    })
}
