//! Each generator: determinism, realized statistics, and exactly matching periodic edges.

use facetvis::surface::generate::{Flat, Gaussian, Sinusoid, VGroove};
use facetvis::surface::spec::{load, Generator, LoadOptions};
use facetvis::surface::stats::slope_stats;
use facetvis::surface::Surface;

/// Every vertex on the x = lx (y = ly) edge equals the one on x = 0 (y = 0) shifted by one period.
fn assert_periodic_edges_match(s: &Surface) {
    let [lx, ly] = s.period.expect("periodic");
    let (lo, hi) = s.bounds();
    assert_eq!((hi[0] - lo[0], hi[1] - lo[1]), (lx, ly));
    let mut matched = 0;
    for p in &s.positions {
        if p[0] == hi[0] {
            let twin = s
                .positions
                .iter()
                .find(|q| q[0] == lo[0] && q[1] == p[1])
                .expect("twin on x = 0");
            assert_eq!(twin[2], p[2], "height differs across the x seam at {p:?}");
            matched += 1;
        }
        if p[1] == hi[1] {
            let twin = s
                .positions
                .iter()
                .find(|q| q[1] == lo[1] && q[0] == p[0])
                .expect("twin on y = 0");
            assert_eq!(twin[2], p[2], "height differs across the y seam at {p:?}");
            matched += 1;
        }
    }
    assert!(matched > 0);
}

#[test]
fn flat_is_flat_and_periodic() {
    let s = Flat { n: 8 }.build("flat").unwrap();
    assert_eq!(s.facet_count(), 128);
    assert!(s.is_heightfield());
    let st = slope_stats(&s);
    assert_eq!((st.rms_slope_x, st.rms_slope_y), (0.0, 0.0));
    assert!((st.horizontal_area - 1.0).abs() < 1e-12);
    assert_periodic_edges_match(&s);
}

#[test]
fn vgroove_realizes_its_slope_and_rotation() {
    let s = VGroove {
        slope_deg: 30.0,
        periods: 3,
        angle_deg: 0.0,
    }
    .build("v")
    .unwrap();
    let st = slope_stats(&s);
    assert!((st.rms_slope_x - 30f64.to_radians().tan()).abs() < 1e-12);
    assert!(st.rms_slope_y.abs() < 1e-12 && st.mean_slope_x.abs() < 1e-12);
    assert_periodic_edges_match(&s);
    // A quarter turn swaps the axes and stays periodic; another angle is a finite patch.
    let r = VGroove {
        slope_deg: 30.0,
        periods: 3,
        angle_deg: 90.0,
    }
    .build("v")
    .unwrap();
    let st = slope_stats(&r);
    assert!(
        (st.rms_slope_y - 30f64.to_radians().tan()).abs() < 1e-12 && st.rms_slope_x.abs() < 1e-12
    );
    assert_periodic_edges_match(&r);
    let o = VGroove {
        slope_deg: 30.0,
        periods: 3,
        angle_deg: 30.0,
    }
    .build("v")
    .unwrap();
    assert!(o.period.is_none());
    let st = slope_stats(&o);
    assert!((st.alpha - 30f64.to_radians().tan()).abs() < 1e-12);
}

#[test]
fn sinusoid_realizes_its_slope() {
    let g = Sinusoid {
        amplitude: 0.02,
        wavelength: 0.25,
        n: 256,
    };
    let s = g.build("s").unwrap();
    assert_eq!(g.cell(), 1.0);
    // RMS of A·2π/W·cos(2πx/W) is A·2π/(W√2); the sampled mesh realizes its secant slopes.
    let want = 0.02 * std::f64::consts::TAU / 0.25 / 2f64.sqrt();
    let st = slope_stats(&s);
    assert!(
        (st.rms_slope_x - want).abs() < 2e-3 * want,
        "{} vs {want}",
        st.rms_slope_x
    );
    assert!(st.rms_slope_y.abs() < 1e-12);
    assert_periodic_edges_match(&s);
    assert_eq!(
        Sinusoid {
            amplitude: 0.1,
            wavelength: 0.3,
            n: 8
        }
        .cell(),
        0.8999999999999999
    );
}

#[test]
fn gaussian_is_deterministic_and_reports_realized_roughness() {
    let g = Gaussian {
        n: 128,
        alpha: 0.4,
        corr: 0.08,
        seed: 7,
        corr_v: None,
        angle_deg: 0.0,
    };
    let a = g.build("g").unwrap();
    let b = g.build("g").unwrap();
    assert_eq!(a, b, "same parameters and seed give the same surface");
    let c = Gaussian { seed: 8, ..g }.build("g").unwrap();
    assert_ne!(a.positions, c.positions);
    assert_periodic_edges_match(&a);
    let st = slope_stats(&a);
    // Realized α is close to the requested one (a finite sample, and the mesh's secant slopes
    // slightly underestimate a smooth field's), and isotropic within sampling noise.
    assert!((st.alpha - 0.4).abs() < 0.06, "realized α {}", st.alpha);
    assert!((st.rms_slope_x / st.rms_slope_y - 1.0).abs() < 0.25);
    assert!(
        st.mean_slope_x.abs() < 1e-9 && st.mean_slope_y.abs() < 1e-9,
        "periodic ⇒ zero mean slope"
    );
    // RMS height σ = α C / 2 exactly (the generator scales to it).
    let h = g.heights();
    let rms = (h.iter().map(|v| v * v).sum::<f64>() / h.len() as f64).sqrt();
    assert!((rms - 0.4 * 0.08 / 2.0).abs() < 1e-12);
}

#[test]
fn specs_parse_with_defaults_and_reject_bad_keys() {
    assert_eq!(
        Generator::parse("flat:n=4").unwrap(),
        Some(Generator::Flat(Flat { n: 4 }))
    );
    assert_eq!(
        Generator::parse("vgroove:slope=45,periods=2").unwrap(),
        Some(Generator::VGroove(VGroove {
            slope_deg: 45.0,
            periods: 2,
            angle_deg: 0.0
        }))
    );
    assert!(Generator::parse("some/file.obj").unwrap().is_none());
    for (bad, what) in [
        ("flat:n=0", "n=0"),
        ("flat:n=x", "n=x"),
        ("flat:m=3", "unknown key 'm'"),
        ("vgroove:slope=45", "missing key 'periods'"),
        ("gaussian:alpha=-1", "alpha=-1"),
        ("gaussian:corr=nan", "corr=nan"),
        ("sinusoid:amplitude=1,wavelength=0", "wavelength=0"),
        ("flat:n", "not key=value"),
        ("flat:n=2,n=3", "twice"),
    ] {
        let e = Generator::parse(bad).unwrap_err().to_string();
        assert!(e.starts_with(bad) && e.contains(what), "{bad}: {e}");
    }
    let e = load(Some("vgroove:slope=95,periods=2"), &LoadOptions::default()).unwrap_err();
    assert!(e.to_string().contains("slope"), "{e}");
}
