//! Outputs: CSV, JSON and PNG files written atomically, and the terminal table.

pub mod atomic;
pub mod plot;
pub mod progress;
pub mod render;
pub mod snippet;
pub mod table;

use std::path::Path;

use serde::Serialize;

use crate::error::{Error, Result};
use crate::method::Method;
use crate::study::resolution::StudyRecord;
use crate::study::sweep::SweepRecord;

/// The file names a whole sweep writes into its folder.
pub const SWEEP_FILES: [&str; 3] = ["sweep.csv", "sweep.json", "sweep.png"];
/// The file names a study writes.
pub const STUDY_FILES: [&str; 4] = [
    "study.csv",
    "study.json",
    "study_error.png",
    "study_tradeoff.png",
];

/// Rows as CSV text, as every `.csv` output writes them (a header of the rows' fields).
pub fn csv_bytes<T: Serialize>(rows: &[T], what: &str) -> Result<Vec<u8>> {
    let mut w = csv::Writer::from_writer(Vec::new());
    for r in rows {
        w.serialize(r)
            .map_err(|e| Error::new(what, e.to_string()))?;
    }
    w.into_inner().map_err(|e| Error::new(what, e.to_string()))
}

fn json_bytes<T: Serialize>(v: &T) -> Vec<u8> {
    let mut b = serde_json::to_vec_pretty(v).expect("serializable");
    b.push(b'\n');
    b
}

/// CSV rows, JSON record (parameters + rows), PNG plot of a whole sweep; or, for a shard, its
/// JSON record alone (`shard-I-of-N.json`), for `merge`.
pub fn write_sweep(dir: &Path, rec: &SweepRecord) -> Result<Vec<String>> {
    atomic::ensure_dir(dir)?;
    if let Some(s) = rec.shard {
        let name = format!("shard-{}-of-{}.json", s.index, s.count);
        atomic::write(&dir.join(&name), &json_bytes(rec))?;
        return Ok(vec![name]);
    }
    let png = plot::sweep_png(rec)?;
    atomic::write(
        &dir.join(SWEEP_FILES[0]),
        &csv_bytes(&rec.rows, "sweep.csv")?,
    )?;
    atomic::write(&dir.join(SWEEP_FILES[2]), &png)?;
    // The JSON record last: its presence marks the sweep as finished.
    atomic::write(&dir.join(SWEEP_FILES[1]), &json_bytes(rec))?;
    Ok(SWEEP_FILES.iter().map(|s| s.to_string()).collect())
}

pub fn write_study(dir: &Path, rec: &StudyRecord) -> Result<Vec<String>> {
    atomic::ensure_dir(dir)?;
    let (err_png, trade_png) = plot::study_pngs(rec)?;
    atomic::write(
        &dir.join(STUDY_FILES[0]),
        &csv_bytes(&rec.rows, "study.csv")?,
    )?;
    atomic::write(&dir.join(STUDY_FILES[2]), &err_png)?;
    atomic::write(&dir.join(STUDY_FILES[3]), &trade_png)?;
    atomic::write(&dir.join(STUDY_FILES[1]), &json_bytes(rec))?;
    Ok(STUDY_FILES.iter().map(|s| s.to_string()).collect())
}

/// `normals.csv`, `normals.json`, and heat maps of D, D_ωo and G1(ωo, ωm)/G1(ωo) per method.
pub fn write_normals(
    dir: &Path,
    rec: &crate::study::normals::NormalsRecord,
) -> Result<Vec<String>> {
    atomic::ensure_dir(dir)?;
    let mut files = vec![];
    let mut methods: Vec<Method> = rec.rows.iter().map(|r| r.method).collect();
    methods.dedup();
    let d = rec
        .info
        .theta_deg
        .first()
        .zip(rec.info.phi_deg.first())
        .map_or(String::new(), |(t, p)| format!("θo = {t}°, φo = {p}°"));
    for (k, m) in methods.iter().enumerate() {
        let rows: Vec<&crate::study::normals::BinRow> =
            rec.rows.iter().filter(|r| r.method == *m).collect();
        if k == 0 {
            let v: Vec<Option<f64>> = rows
                .iter()
                .map(|r| (r.facets > 0).then_some(r.ndf))
                .collect();
            atomic::write(
                &dir.join("ndf.png"),
                &plot::heatmap_png(
                    &format!("D(ωm) of {}", rec.info.surface.surface),
                    rec.bins,
                    &v,
                    plot::HeatScale::Sequential,
                )?,
            )?;
            files.push("ndf.png".to_string());
        }
        let v: Vec<Option<f64>> = rows
            .iter()
            .map(|r| (r.visible > 0.0).then_some(r.vndf))
            .collect();
        let name = format!("vndf_{m}.png");
        atomic::write(
            &dir.join(&name),
            &plot::heatmap_png(
                &format!("D_ωo(ωm), {m}, {d}"),
                rec.bins,
                &v,
                plot::HeatScale::Sequential,
            )?,
        )?;
        files.push(name);
        let v: Vec<Option<f64>> = rows.iter().map(|r| r.ratio).collect();
        let name = format!("ratio_{m}.png");
        atomic::write(
            &dir.join(&name),
            &plot::heatmap_png(
                &format!("G1(ωo, ωm) / G1(ωo), {m}, {d} (Smith: 1)"),
                rec.bins,
                &v,
                plot::HeatScale::Diverging { centre: 1.0 },
            )?,
        )?;
        files.push(name);
    }
    atomic::write(
        &dir.join("normals.csv"),
        &csv_bytes(&rec.rows, "normals.csv")?,
    )?;
    atomic::write(&dir.join("normals.json"), &json_bytes(rec))?;
    files.extend(["normals.csv".to_string(), "normals.json".to_string()]);
    Ok(files)
}

/// `g2.csv`, `g2.json` and `g2.png` of a sweep over light directions.
pub fn write_g2(dir: &Path, rec: &crate::study::g2::G2Record) -> Result<Vec<String>> {
    atomic::ensure_dir(dir)?;
    let title = format!(
        "G2 of {}, view θ = {}°, φ = {}°",
        rec.info.surface.surface, rec.view.theta_deg, rec.view.phi_deg
    );
    atomic::write(&dir.join("g2.png"), &plot::g2_png(&title, &rec.rows)?)?;
    atomic::write(&dir.join("g2.csv"), &csv_bytes(&rec.rows, "g2.csv")?)?;
    atomic::write(&dir.join("g2.json"), &json_bytes(rec))?;
    Ok(vec!["g2.csv".into(), "g2.json".into(), "g2.png".into()])
}

/// Reads every `shard-*.json` of a folder.
pub fn read_shards(dir: &Path) -> Result<Vec<SweepRecord>> {
    let name = dir.display().to_string();
    let entries = std::fs::read_dir(dir)
        .map_err(|e| Error::new(&name, format!("cannot read the folder ({e})")))?;
    let mut out = vec![];
    for e in entries.flatten() {
        let p = e.path();
        let f = p.file_name().and_then(|n| n.to_str()).unwrap_or("");
        if f.starts_with("shard-") && f.ends_with(".json") {
            let bytes = std::fs::read(&p)
                .map_err(|e| Error::new(p.display().to_string(), e.to_string()))?;
            out.push(serde_json::from_slice(&bytes).map_err(|e| {
                Error::new(p.display().to_string(), format!("not a shard record ({e})"))
            })?);
        }
    }
    Ok(out)
}

/// The file names a fit writes (`fit_ndf.csv` too when D is a target).
pub const FIT_FILES: [&str; 3] = ["fit.csv", "fit.json", "fit.png"];

/// `fit.csv` (per direction: measured G1 and each model's prediction; or per bin, with an NDF
/// target, the shares), `fit_ndf.csv` (with both targets), `fit.png` and `fit.json` (last).
pub fn write_fit(dir: &Path, rec: &crate::study::fit::FitRecord) -> Result<Vec<String>> {
    atomic::ensure_dir(dir)?;
    let mut files = vec![];
    if !rec.directions.is_empty() {
        atomic::write(&dir.join("fit.csv"), &fit_g1_csv(rec)?)?;
        atomic::write(&dir.join("fit.png"), &plot::fit_png(rec)?)?;
        files.extend(["fit.csv", "fit.png"]);
    }
    if !rec.ndf.is_empty() {
        let name = if rec.directions.is_empty() {
            "fit.csv"
        } else {
            "fit_ndf.csv"
        };
        atomic::write(&dir.join(name), &fit_ndf_csv(rec)?)?;
        files.push(name);
    }
    if let Some(p) = &rec.patches {
        atomic::write(&dir.join("patches.csv"), &patches_csv(p)?)?;
        files.push("patches.csv");
    }
    atomic::write(&dir.join("fit.json"), &json_bytes(rec))?;
    files.push("fit.json");
    Ok(files.into_iter().map(String::from).collect())
}

/// A fit's column name: `beckmann_iso`, `ggx_aniso`.
fn fit_column(f: &crate::study::fit::ModelFit) -> String {
    f.label().to_ascii_lowercase().replace(' ', "_")
}

fn fit_g1_csv(rec: &crate::study::fit::FitRecord) -> Result<Vec<u8>> {
    let e = |e: csv::Error| Error::new("fit.csv", e.to_string());
    let mut w = csv::Writer::from_writer(Vec::new());
    let mut head = vec!["theta_deg".to_string(), "phi_deg".into(), "g1".into()];
    head.push("predicted_error".into());
    head.extend(rec.fits.iter().map(fit_column));
    w.write_record(&head).map_err(e)?;
    for r in &rec.directions {
        let d = crate::direction::Direction {
            theta_deg: r.theta_deg,
            phi_deg: r.phi_deg,
        };
        let mut row = vec![
            r.theta_deg.to_string(),
            r.phi_deg.to_string(),
            r.g1.to_string(),
        ];
        row.push(r.predicted_error.map_or(String::new(), |p| p.to_string()));
        row.extend(
            rec.fits
                .iter()
                .map(|f| f.model.g1(&f.roughness(), d).to_string()),
        );
        w.write_record(&row).map_err(e)?;
    }
    w.into_inner()
        .map_err(|x| Error::new("fit.csv", x.to_string()))
}

fn fit_ndf_csv(rec: &crate::study::fit::FitRecord) -> Result<Vec<u8>> {
    let e = |e: csv::Error| Error::new("fit_ndf.csv", e.to_string());
    let mut w = csv::Writer::from_writer(Vec::new());
    let mut head: Vec<String> = ["theta_m_lo", "theta_m_hi", "phi_m_lo", "phi_m_hi", "share"]
        .map(String::from)
        .to_vec();
    head.extend(rec.fits.iter().map(fit_column));
    w.write_record(&head).map_err(e)?;
    for b in &rec.ndf {
        let mut row: Vec<String> = [b.theta_m[0], b.theta_m[1], b.phi_m[0], b.phi_m[1], b.share]
            .map(|x| x.to_string())
            .to_vec();
        row.extend(rec.fits.iter().map(|f| {
            f.model
                .bin_share(&f.roughness(), b.theta_m, b.phi_m)
                .to_string()
        }));
        w.write_record(&row).map_err(e)?;
    }
    w.into_inner()
        .map_err(|x| Error::new("fit_ndf.csv", x.to_string()))
}

/// The models of a fit record (`fit.json`) that other commands draw: per distribution its
/// best fit (lowest RMSE).
pub fn read_models(path: &Path) -> Result<crate::study::model::ModelSet> {
    use crate::study::model::Distribution;
    let name = path.display().to_string();
    let bytes = std::fs::read(path).map_err(|e| match e.kind() {
        std::io::ErrorKind::NotFound => Error::missing(&name),
        _ => Error::new(&name, format!("cannot read ({e})")),
    })?;
    let rec: crate::study::fit::FitRecord = serde_json::from_slice(&bytes)
        .map_err(|e| Error::new(&name, format!("not a fit record (fit.json) ({e})")))?;
    let best = |d: Distribution| rec.best(d).map(|f| f.roughness());
    let set = crate::study::model::ModelSet {
        source: name.clone(),
        beckmann: best(Distribution::Beckmann),
        ggx: best(Distribution::Ggx),
    };
    if set.beckmann.is_none() && set.ggx.is_none() {
        return Err(Error::new(&name, "the fit record holds no fitted model"));
    }
    Ok(set)
}

/// One row per patch: where it lies, its facets, and per fit each parameter and the RMSE.
fn patches_csv(p: &crate::study::fit::PatchFits) -> Result<Vec<u8>> {
    let e = |e: csv::Error| Error::new("patches.csv", e.to_string());
    let mut w = csv::Writer::from_writer(vec![]);
    let mut head: Vec<String> = ["i", "j", "x0", "x1", "y0", "y1", "facets"]
        .map(String::from)
        .to_vec();
    let first = p.rows.first().map_or(&[][..], |r| &r.fits[..]);
    for f in first {
        let col = format!("{}_{}", f.model.label(), f.form.word()).to_ascii_lowercase();
        for (n, _, _) in f.params.named(&[None; 4]) {
            head.push(format!("{col}_{n}"));
        }
        head.push(format!("{col}_rmse"));
    }
    w.write_record(&head).map_err(e)?;
    for r in &p.rows {
        let mut rec = vec![
            r.index[0].to_string(),
            r.index[1].to_string(),
            r.x[0].to_string(),
            r.x[1].to_string(),
            r.y[0].to_string(),
            r.y[1].to_string(),
            r.facets.to_string(),
        ];
        for f in &r.fits {
            rec.extend(
                f.params
                    .named(&[None; 4])
                    .iter()
                    .map(|(_, v, _)| v.to_string()),
            );
            rec.push(f.rmse.to_string());
        }
        w.write_record(&rec).map_err(e)?;
    }
    w.into_inner()
        .map_err(|x| Error::new("patches.csv", x.to_string()))
}

/// With patches, `patches.png`: the relief with each patch's fitted α (where `s` has a height
/// grid to draw); the file's name where it was written.
pub fn write_patches_png(
    dir: &Path,
    name: &str,
    s: &crate::surface::Surface,
    rec: &crate::study::fit::FitRecord,
) -> Result<Option<String>> {
    match (&rec.patches, &s.grid) {
        (Some(p), Some(_)) => {
            atomic::write(
                &dir.join("patches.png"),
                &render::patches_png(name, s, p, 900)?,
            )?;
            Ok(Some("patches.png".into()))
        }
        _ => Ok(None),
    }
}

/// `scales.csv` (a row per scale and parameter), `scales.json` and `scales.png`.
pub fn write_scales(
    dir: &Path,
    name: &str,
    r: &crate::study::scales::ScalesRecord,
) -> Result<Vec<String>> {
    #[derive(Serialize)]
    struct Row<'a> {
        scale: usize,
        dx: f64,
        dy: f64,
        facets: usize,
        model: crate::study::model::Distribution,
        form: &'static str,
        parameter: &'a str,
        value: f64,
        se: Option<f64>,
        patches_sem: Option<f64>,
        patches_ci95_lo: Option<f64>,
        patches_ci95_hi: Option<f64>,
    }
    let rows: Vec<Row> = r
        .scales
        .iter()
        .flat_map(|k| {
            k.fits.iter().map(move |p| Row {
                scale: k.scale,
                dx: k.dx,
                dy: k.dy,
                facets: k.facets,
                model: p.model,
                form: p.form.word(),
                parameter: &p.parameter,
                value: p.value,
                se: p.se,
                patches_sem: p.patches_sem,
                patches_ci95_lo: p.patches_ci95.map(|c| c[0]),
                patches_ci95_hi: p.patches_ci95.map(|c| c[1]),
            })
        })
        .collect();
    atomic::write(&dir.join("scales.csv"), &csv_bytes(&rows, "scales.csv")?)?;
    atomic::write(&dir.join("scales.json"), &json_bytes(r))?;
    atomic::write(&dir.join("scales.png"), &plot::scales_png(name, r)?)?;
    Ok(["scales.csv", "scales.json", "scales.png"]
        .map(String::from)
        .to_vec())
}

/// `patches.csv` (a row per direction, method and patch: its rectangle, facets, G1 and bound)
/// and `patches.json` (per method the directions' spreads) of a sweep with patches.
pub fn write_patch_g1(dir: &Path, all: &[crate::study::patches::PatchG1]) -> Result<Vec<String>> {
    #[derive(Serialize)]
    struct Row {
        theta_deg: f64,
        phi_deg: f64,
        method: Method,
        i: usize,
        j: usize,
        x0: f64,
        x1: f64,
        y0: f64,
        y1: f64,
        facets: usize,
        g1: Option<f64>,
        g1_bound: Option<f64>,
    }
    let mut rows = vec![];
    for g in all {
        for d in &g.directions {
            for (k, (g1, bound)) in d.g1.iter().zip(&d.g1_bound).enumerate() {
                rows.push(Row {
                    theta_deg: d.spread.theta_deg,
                    phi_deg: d.spread.phi_deg,
                    method: g.method,
                    i: k % g.patches.nx,
                    j: k / g.patches.nx,
                    x0: g.x[k][0],
                    x1: g.x[k][1],
                    y0: g.y[k][0],
                    y1: g.y[k][1],
                    facets: g.facets[k],
                    g1: *g1,
                    g1_bound: *bound,
                });
            }
        }
    }
    atomic::write(&dir.join("patches.csv"), &csv_bytes(&rows, "patches.csv")?)?;
    atomic::write(&dir.join("patches.json"), &json_bytes(&all))?;
    Ok(vec!["patches.csv".into(), "patches.json".into()])
}

/// `area.csv` (a row per window size and direction: its spread) and `area.json`.
pub fn write_area(dir: &Path, r: &crate::study::area::AreaRecord) -> Result<Vec<String>> {
    #[derive(Serialize)]
    struct Row {
        fraction: f64,
        windows: usize,
        theta_deg: f64,
        phi_deg: f64,
        whole_g1: f64,
        mean: Option<f64>,
        sd: Option<f64>,
        sem: Option<f64>,
        ci95_lo: Option<f64>,
        ci95_hi: Option<f64>,
    }
    let mut rows = vec![];
    for a in &r.rows {
        for ((sp, d), w) in a.spread.iter().zip(&r.directions).zip(&a.whole) {
            rows.push(Row {
                fraction: a.fraction,
                windows: a.k * a.k,
                theta_deg: d.theta_deg,
                phi_deg: d.phi_deg,
                whole_g1: *w,
                mean: sp.map(|s| s.mean),
                sd: sp.map(|s| s.sd),
                sem: sp.map(|s| s.sem),
                ci95_lo: sp.map(|s| s.ci95[0]),
                ci95_hi: sp.map(|s| s.ci95[1]),
            });
        }
    }
    atomic::write(&dir.join("area.csv"), &csv_bytes(&rows, "area.csv")?)?;
    atomic::write(&dir.join("area.json"), &json_bytes(r))?;
    Ok(vec!["area.csv".into(), "area.json".into()])
}
