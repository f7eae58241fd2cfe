//! The command line: [`args`] (what clap parses), [`message`] (errors as flags), and here the
//! commands, one short function each: load, acquire the device at the edge, run the study,
//! hand the record to `report`.

pub mod args;
pub mod message;

use std::io::Write;

pub use args::*;
pub use message::message;

use crate::direction::Direction;
use crate::error::{Error, Param, Result};
use crate::measurement::Measurement;
use crate::report::progress::Bar;

/// Runs a parsed command, writing its output to `out`.
pub fn run(cli: Cli, out: &mut dyn Write) -> Result<()> {
    match cli.command {
        Command::Info(a) => info_cmd(a, out),
        Command::Masking(a) => masking(a, out),
        Command::Sweep(a) => sweep(a, out),
        Command::Merge(a) => merge(a, out),
        Command::Study(a) => study(a, out),
        Command::Area(a) => area(a, out),
        Command::Normals(a) => normals(a, out),
        Command::G2(a) => g2(a, out),
        Command::Export(a) => export(a, out),
        Command::Render(a) => render(a, out),
        Command::Fit(a) => fit(a, out),
        Command::Batch(a) => batch(a, out),
    }
}

/// The refusal of `--method both` or `auto` where `what` takes one method.
fn one_way(method: Method, what: &str) -> Error {
    let m = if method == Method::Both {
        "both"
    } else {
        "auto"
    };
    Error::new(format!("--method {m}"), format!("{what}: exact or raster"))
}

fn io(e: std::io::Error) -> Error {
    Error::new("stdout", e.to_string())
}

fn info_cmd(a: InfoArgs, out: &mut dyn Write) -> Result<()> {
    let InfoArgs { surface, json } = a;
    let s = surface.load()?;
    let i = crate::surface::stats::info(surface.name(), &s);
    if json {
        writeln!(out, "{}", serde_json::to_string(&i).expect("serializable")).map_err(io)?;
    } else {
        write!(out, "{}", crate::report::table::info_text(&i)).map_err(io)?;
    }
    Ok(())
}

fn masking(a: MaskingArgs, out: &mut dyn Write) -> Result<()> {
    let MaskingArgs {
        surface,
        direction,
        method,
        raster,
        boundary,
        json,
        target_error,
        estimate,
        patches,
        tiles,
    } = a;
    let patches: Option<crate::study::patches::Patches> =
        patches.as_deref().map(str::parse).transpose()?;
    if let Some(t) = tiles {
        let t = crate::boundary::partition::Patches::parse_as(&t, Param::Tiles)?;
        if method != Method::Exact || patches.is_some() {
            return Err(Error::param(
                Param::Tiles,
                t,
                "tiles measure the exact method alone, without patches",
            ));
        }
        let s = surface.load()?;
        let b = boundary.mode()?.resolved(&s, surface.name())?;
        let d = direction.direction()?;
        let r = crate::exact::tiles::measure_tiled(&s, surface.name(), d, &b, t)?;
        print_measurement(out, &r.measurement, json).map_err(io)?;
        if !json {
            writeln!(
                out,
                "{} tiles: the largest with its halo holds {} of {} facets",
                r.tiles,
                r.largest_part,
                s.facet_count()
            )
            .map_err(io)?;
        }
        return Ok(());
    }
    let cfg = crate::study::masking::MaskingConfig {
        direction: direction.direction()?,
        methods: method.methods(),
        boundary: boundary.mode()?,
        resolution: raster.resolution,
        target_error,
        auto: method == Method::Auto,
        estimate,
    };
    let s = surface.load()?;
    let gpu = raster.device.acquire(cfg.methods.raster)?;
    let b = cfg.boundary.resolved(&s, surface.name())?;
    // Laid out, and refused, before anything is measured.
    let layout = match patches {
        Some(p) => Some(crate::study::patches::Layout::new(
            &s,
            surface.name(),
            &b.boundary,
            p,
        )?),
        None => None,
    };
    let rows = crate::study::masking::run(&s, surface.name(), &cfg, gpu.as_ref())?;
    for m in &rows {
        print_measurement(out, &m.measurement, json).map_err(io)?;
    }
    let Some(layout) = layout else {
        return Ok(());
    };
    for m in rows.iter().map(|r| &r.measurement) {
        let raster = gpu.as_ref().zip(m.resolution);
        let g = crate::study::patches::g1_over_patches(
            &s,
            surface.name(),
            &[cfg.direction],
            &b,
            &layout,
            m.method,
            raster,
            &crate::study::progress::Silent,
        )?;
        if json {
            let v = serde_json::json!({ "patches": g });
            writeln!(out, "{v}").map_err(io)?;
        } else {
            writeln!(out, "{}", crate::report::table::patch_g1_line(&g)).map_err(io)?;
        }
    }
    Ok(())
}

fn sweep(a: SweepArgs, out: &mut dyn Write) -> Result<()> {
    let SweepArgs {
        surface,
        grid,
        method,
        raster,
        boundary,
        out: dir,
        shard,
        target_error,
        models,
        estimate,
        patches,
    } = a;
    let patches: Option<crate::study::patches::Patches> =
        patches.as_deref().map(str::parse).transpose()?;
    if patches.is_some() && shard.is_some() {
        return Err(Error::param(
            Param::Patches,
            "",
            "patches of a sharded sweep are not measured yet: run the sweep whole",
        ));
    }
    let models = models.load()?;
    let s = surface.load()?;
    let cfg = crate::study::sweep::SweepConfig {
        thetas: grid.thetas()?,
        phis: grid.phis()?,
        methods: method.methods(),
        resolution: raster.resolution,
        target_error,
        boundary: boundary.mode()?,
        shard: match shard {
            Some(s) => crate::study::grid::Shard::parse(&s)?,
            None => crate::study::grid::Shard::WHOLE,
        },
        models,
        auto: method == Method::Auto,
        estimate,
    };
    crate::study::grid::directions(&cfg.thetas, &cfg.phis)?;
    crate::report::atomic::ensure_dir(&dir)?;
    let gpu = raster.device.acquire(cfg.methods.raster)?;
    let b = cfg.boundary.resolved(&s, surface.name())?;
    let layout = match patches {
        Some(p) => Some(crate::study::patches::Layout::new(
            &s,
            surface.name(),
            &b.boundary,
            p,
        )?),
        None => None,
    };
    let rec = crate::study::sweep::run(&s, surface.name(), &cfg, gpu.as_ref(), &Bar::default())?;
    let mut files = crate::report::write_sweep(&dir, &rec)?;
    if rec.shard.is_none() {
        write!(out, "{}", crate::report::table::sweep_table(&rec)).map_err(io)?;
    }
    if let Some(layout) = &layout {
        let dirs = crate::study::grid::directions(&cfg.thetas, &cfg.phis)?;
        let resolution = rec
            .error_model
            .as_ref()
            .map_or(cfg.resolution, |m| m.resolution);
        let mut all = vec![];
        for &method in &rec.info.methods {
            let raster = gpu.as_ref().map(|g| (g, resolution));
            let g = crate::study::patches::g1_over_patches(
                &s,
                surface.name(),
                &dirs,
                &b,
                layout,
                method,
                raster,
                &Bar::default(),
            )?;
            writeln!(out, "{}", crate::report::table::patch_g1_line(&g)).map_err(io)?;
            all.push(g);
        }
        files.extend(crate::report::write_patch_g1(&dir, &all)?);
    }
    writeln!(out, "wrote {} in {}", files.join(", "), dir.display()).map_err(io)?;
    Ok(())
}

fn area(a: AreaArgs, out: &mut dyn Write) -> Result<()> {
    let AreaArgs {
        surface,
        theta,
        phi,
        areas,
        tolerance,
        boundary,
        out: dir,
    } = a;
    let thetas = crate::study::grid::parse_angles(Param::Thetas, &theta)?;
    let phis = crate::study::grid::parse_angles(Param::Phis, &phi)?;
    let dirs = crate::study::grid::directions(&thetas, &phis)?;
    let ks = crate::study::area::parse_areas(&areas)?;
    let s = surface.load()?;
    let b = boundary.mode()?.resolved(&s, surface.name())?;
    crate::study::area::check_tolerance(tolerance)?;
    crate::report::atomic::ensure_dir(&dir)?;
    let rec = crate::study::area::run(
        &s,
        surface.name(),
        &dirs,
        &b,
        &ks,
        tolerance,
        &Bar::default(),
    )?;
    let files = crate::report::write_area(&dir, &rec)?;
    write!(out, "{}", crate::report::table::area_text(&rec)).map_err(io)?;
    writeln!(out, "wrote {} in {}", files.join(", "), dir.display()).map_err(io)?;
    Ok(())
}

fn merge(a: MergeArgs, out: &mut dyn Write) -> Result<()> {
    let MergeArgs { dir } = a;
    let rec = crate::study::sweep::merge(crate::report::read_shards(&dir)?)
        .map_err(|e| e.about(dir.display().to_string()))?;
    let files = crate::report::write_sweep(&dir, &rec)?;
    write!(out, "{}", crate::report::table::sweep_table(&rec)).map_err(io)?;
    writeln!(out, "wrote {} in {}", files.join(", "), dir.display()).map_err(io)?;
    Ok(())
}

fn study(a: StudyArgs, out: &mut dyn Write) -> Result<()> {
    let StudyArgs {
        surface,
        grid,
        resolutions,
        target_error,
        device,
        boundary,
        out: dir,
    } = a;
    let s = surface.load()?;
    let cfg = crate::study::resolution::StudyConfig {
        thetas: grid.thetas()?,
        phis: grid.phis()?,
        resolutions: parse_resolutions(&resolutions)?,
        boundary: boundary.mode()?,
        target_error,
    };
    cfg.validate()?;
    crate::study::grid::directions(&cfg.thetas, &cfg.phis)?;
    crate::report::atomic::ensure_dir(&dir)?;
    let gpu = device.acquire(true)?.expect("acquired");
    let rec = crate::study::resolution::run(&s, surface.name(), &cfg, &gpu, &Bar::default())?;
    let files = crate::report::write_study(&dir, &rec)?;
    write!(out, "{}", crate::report::table::study_text(&rec)).map_err(io)?;
    writeln!(out, "wrote {} in {}", files.join(", "), dir.display()).map_err(io)?;
    Ok(())
}

fn normals(a: NormalsArgs, out: &mut dyn Write) -> Result<()> {
    let NormalsArgs {
        surface,
        direction,
        method,
        bins_theta,
        bins_phi,
        raster,
        boundary,
        out: dir,
        models,
    } = a;
    let models = models.load()?;
    let d = direction.direction()?;
    let mode = boundary.mode()?;
    let bins = crate::study::normals::NormalBins {
        n_theta: bins_theta,
        n_phi: bins_phi,
    };
    let s = surface.load()?;
    crate::report::atomic::ensure_dir(&dir)?;
    let cfg = crate::study::normals::NormalsConfig {
        direction: d,
        methods: method.fixed("normals")?,
        bins,
        boundary: mode,
        resolution: raster.resolution,
        models,
    };
    let gpu = raster.device.acquire(cfg.methods.raster)?;
    let rec = crate::study::normals::run(&s, surface.name(), &cfg, gpu.as_ref())?;
    write!(out, "{}", crate::report::table::normals_text(&rec)).map_err(io)?;
    let files = crate::report::write_normals(&dir, &rec)?;
    writeln!(out, "wrote {} in {}", files.join(", "), dir.display()).map_err(io)?;
    Ok(())
}

fn g2(a: G2Args, out: &mut dyn Write) -> Result<()> {
    let G2Args {
        surface,
        view,
        light,
        light_theta,
        light_phi,
        method,
        resolution,
        device,
        boundary,
        json,
        out: dir,
        models,
    } = a;
    let models = models.load()?;
    let v = direction_arg("--view", &view)?;
    let mode = boundary.mode()?;
    let lights = match (&light, &light_theta) {
        (Some(l), None) => vec![direction_arg("--light", l)?],
        (None, Some(t)) => crate::study::grid::directions(
            &crate::study::grid::parse_angles(Param::Thetas, t)
                .map_err(|e| e.about(format!("--light-theta {t}")))?,
            &crate::study::grid::parse_angles(Param::Phis, &light_phi)
                .map_err(|e| e.about(format!("--light-phi {light_phi}")))?,
        )?,
        _ => {
            return Err(Error::new(
                "--light/--light-theta",
                "give one light (--light T,P) or a grid (--light-theta ...)",
            ))
        }
    };
    let s = surface.load()?;
    if light.is_none() {
        crate::report::atomic::ensure_dir(&dir)?;
    }
    let cfg = crate::study::g2::G2Config {
        view: v,
        lights: lights.clone(),
        methods: method.fixed("g2")?,
        boundary: mode,
        resolution,
        models,
    };
    let gpu = device.acquire(cfg.methods.raster)?;
    let rec = crate::study::g2::run(&s, surface.name(), &cfg, gpu.as_ref(), &Bar::default())?;
    if light.is_some() {
        for r in &rec.rows {
            if json {
                writeln!(out, "{}", serde_json::to_string(r).expect("serializable")).map_err(io)?;
            } else {
                writeln!(out, "{}", crate::report::table::g2_line(r)).map_err(io)?;
            }
        }
    } else {
        let files = crate::report::write_g2(&dir, &rec)?;
        write!(out, "{}", crate::report::table::g2_forms_text(&rec)).map_err(io)?;
        writeln!(out, "wrote {} in {}", files.join(", "), dir.display()).map_err(io)?;
    }
    Ok(())
}

fn fit(a: FitArgs, out: &mut dyn Write) -> Result<()> {
    use crate::study::model::Form;
    let FitArgs {
        surface,
        theta,
        phi,
        models,
        aniso,
        iso,
        target,
        method,
        target_error,
        raster,
        boundary,
        bins_theta,
        bins_phi,
        out: dir,
        json,
        export,
        patches,
        scales,
    } = a;
    let scales: Option<crate::study::scales::Scales> =
        scales.as_deref().map(str::parse).transpose()?;
    let export: Vec<crate::study::renderer::Renderer> = export
        .iter()
        .flat_map(|e| e.split(','))
        .map(|e| {
            e.parse()
                .map_err(|u: crate::study::renderer::UnknownRenderer| {
                    Error::param(Param::Renderer, e, u.to_string())
                })
        })
        .collect::<Result<_>>()?;
    let method = match method {
        Method::Exact => crate::method::Method::Exact,
        Method::Raster => crate::method::Method::Raster,
        Method::Both | Method::Auto => return Err(one_way(method, "a fit measures G1 one way")),
    };
    let cfg = crate::study::fit::FitConfig {
        thetas: crate::study::grid::parse_angles(Param::Thetas, &theta)?,
        phis: crate::study::grid::parse_angles(Param::Phis, &phi)?,
        method,
        resolution: raster.resolution,
        target_error,
        boundary: boundary.mode()?,
        target: crate::study::fit::Target::from_name(&target)
            .ok_or_else(|| Error::param(Param::FitTarget, &target, "expected g1, ndf or both"))?,
        models: crate::study::fit::parse_models(&models)?,
        forms: match (iso, aniso) {
            (true, _) => vec![Form::Isotropic],
            (_, true) => vec![Form::Anisotropic],
            _ => vec![Form::Isotropic, Form::Anisotropic],
        },
        bins: crate::study::normals::NormalBins {
            n_theta: bins_theta,
            n_phi: bins_phi,
        },
        patches: patches.as_deref().map(str::parse).transpose()?,
    };
    crate::study::grid::directions(&cfg.thetas, &cfg.phis)?;
    for r in &export {
        r.needs(&cfg.models)?;
    }
    let s = surface.load()?;
    if let Some(k) = &scales {
        crate::study::scales::surfaces(&s, surface.name(), k)?;
    }
    crate::report::atomic::ensure_dir(&dir)?;
    let gpu = raster.device.acquire(
        cfg.method == crate::method::Method::Raster && cfg.target != crate::study::fit::Target::Ndf,
    )?;
    let rec = crate::study::fit::run(&s, surface.name(), &cfg, gpu.as_ref(), &Bar::default())?;
    let mut files = crate::report::write_fit(&dir, &rec)?;
    files.extend(crate::report::write_patches_png(
        &dir,
        surface.name(),
        &s,
        &rec,
    )?);
    let scaled = match &scales {
        Some(k) => {
            let r = crate::study::scales::run(
                &s,
                surface.name(),
                &cfg,
                k,
                &rec,
                gpu.as_ref(),
                &Bar::default(),
            )?;
            files.extend(crate::report::write_scales(&dir, surface.name(), &r)?);
            Some(r)
        }
        None => None,
    };
    let mut snippet = String::new();
    for r in export {
        let (f, rf) = rec.for_renderer(r)?;
        for (name, text) in crate::report::snippet::snippet(f, rf) {
            crate::report::atomic::write(&dir.join(&name), text.as_bytes())?;
            files.push(name);
            snippet.push_str(&text);
        }
    }
    if json {
        writeln!(
            out,
            "{}",
            serde_json::to_string(&rec.fits).expect("serializable")
        )
        .map_err(io)?;
    } else {
        write!(out, "{}", crate::report::table::fit_table(&rec)).map_err(io)?;
        if let Some(r) = &scaled {
            write!(out, "{}", crate::report::table::scales_text(r)).map_err(io)?;
        }
        write!(out, "{snippet}").map_err(io)?;
        writeln!(out, "wrote {} in {}", files.join(", "), dir.display()).map_err(io)?;
    }
    Ok(())
}

fn export(a: ExportArgs, out: &mut dyn Write) -> Result<()> {
    let ExportArgs { surface, out: path } = a;
    let s = surface.load()?;
    let ext = path
        .extension()
        .and_then(|e| e.to_str())
        .map(str::to_ascii_lowercase);
    let bytes = match ext.as_deref() {
        Some("x3p") => crate::surface::export::to_x3p(surface.name(), &s)?,
        Some("obj") => crate::surface::export::to_obj(surface.name(), &s),
        _ => {
            return Err(Error::new(
                format!("--out {}", path.display()),
                "the file must end in .x3p or .obj",
            ))
        }
    };
    crate::report::atomic::write(&path, &bytes)?;
    writeln!(out, "wrote {} ({} facets)", path.display(), s.facet_count()).map_err(io)?;
    Ok(())
}

fn render(a: RenderArgs, out: &mut dyn Write) -> Result<()> {
    let RenderArgs {
        surface,
        theta,
        phi,
        method,
        resolution,
        device,
        boundary,
        relief,
        out: path,
    } = a;
    crate::report::render::check_size(resolution)?;
    let mode = boundary.mode()?;
    let dir = match theta {
        Some(t) => Some(Direction::new(t, phi)?),
        None => None,
    };
    if matches!(method, Method::Both | Method::Auto) {
        return Err(one_way(method, "a picture shows one method"));
    }
    let s = surface.load()?;
    let png = match (relief, dir) {
        (true, _) => crate::report::render::relief_png(surface.name(), &s, resolution)?,
        (false, Some(d)) => {
            let gpu = device.acquire(method == Method::Raster)?;
            let p = crate::study::picture::measure(
                &s,
                surface.name(),
                d,
                mode,
                gpu.as_ref(),
                crate::report::render::view_area(resolution),
            )?;
            crate::report::render::picture_png(surface.name(), &s, &p, d, mode, resolution)?
        }
        (false, None) => unreachable!("clap requires --theta without --relief"),
    };
    crate::report::atomic::write(&path, &png)?;
    writeln!(out, "wrote {}", path.display()).map_err(io)?;
    Ok(())
}

fn batch(a: BatchArgs, out: &mut dyn Write) -> Result<()> {
    let BatchArgs {
        file,
        out: dir,
        limit,
    } = a;
    for o in crate::batch::run(&file, dir.as_deref(), limit)? {
        match o {
            crate::batch::Outcome::Done(n) => writeln!(out, "done     {n}"),
            crate::batch::Outcome::Skipped(n) => {
                writeln!(out, "finished {n} (skipped)")
            }
            crate::batch::Outcome::Deferred(n) => {
                writeln!(out, "deferred {n} (--limit)")
            }
        }
        .map_err(io)?;
    }
    Ok(())
}
fn print_measurement(out: &mut dyn Write, m: &Measurement, json: bool) -> std::io::Result<()> {
    if json {
        writeln!(out, "{}", serde_json::to_string(m).expect("serializable"))
    } else {
        writeln!(out, "{}", crate::report::table::measurement_line(m))
    }
}
