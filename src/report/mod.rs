//! Outputs: CSV, JSON and PNG files written atomically, and the terminal table.

pub mod atomic;
pub mod plot;
pub mod progress;
pub mod render;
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

fn csv_bytes<T: Serialize>(rows: &[T], what: &str) -> Result<Vec<u8>> {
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
            &plot::heatmap_png(&format!("D_ωo(ωm), {m}, {d}"), rec.bins, &v)?,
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
