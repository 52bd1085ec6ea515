//! Lumped torsional models: Holzer against the eigen solution and closed forms, mode shapes,
//! located load errors, and the thesis's units (seed 001).

use engine_models::torsion::{
    GENSET_RON, HolzerMode, Mode, TorsionModel, TorsionSpec, critical_speed_rpm,
};
use std::f64::consts::PI;

/// Holzer against eigen: the 1e-9 relative. Holzer's bisection stops at machine
/// precision in ω and the eigenvalue of a symmetric solver is good to about ε·λ_max absolute
/// (λ_max/λ_grid ≈ 2e5 on the genset: about 1e-11 relative in ω), so 1e-9 has a margin.
const AGREE: f64 = 1e-9;

fn model(src: &str) -> TorsionModel {
    TorsionSpec::from_ron(src, "test.ron").unwrap().model()
}

fn both(m: &TorsionModel) -> (Vec<Mode>, Vec<HolzerMode>) {
    (m.natural_modes().unwrap(), m.holzer().unwrap())
}

fn assert_agree(m: &TorsionModel, what: &str) -> (Vec<Mode>, Vec<HolzerMode>) {
    let (e, h) = both(m);
    assert_eq!(e.len(), m.len(), "{what}");
    assert_eq!(h.len(), m.len(), "{what}: Holzer found {} modes", h.len());
    for (k, (a, b)) in e.iter().zip(&h).enumerate() {
        assert_eq!(a.rigid, b.rigid, "{what} mode {k}");
        if a.rigid {
            assert_eq!((a.omega_rad_s, b.omega_rad_s), (0.0, 0.0));
            continue;
        }
        let rel = (a.omega_rad_s - b.omega_rad_s).abs() / a.omega_rad_s;
        assert!(
            rel <= AGREE,
            "{what} mode {k}: eigen {} Holzer {} rad/s, rel {rel:e}",
            a.omega_rad_s,
            b.omega_rad_s
        );
        assert!((a.frequency_hz - a.omega_rad_s / (2.0 * PI)).abs() <= 1e-12 * a.omega_rad_s);
    }
    for w in e.windows(2) {
        assert!(w[0].omega_rad_s < w[1].omega_rad_s, "{what}: not ascending");
    }
    (e, h)
}

fn two_disc(j1: f64, j2: f64, k: f64, extra: &str) -> String {
    format!(
        "(name: \"two\", stations: [(name: \"a\", inertia: {j1:e}), (name: \"b\", inertia: {j2:e})],
          shafts: [(stiffness: {k:e}{extra})])"
    )
}

#[test]
fn holzer_and_eigen_agree_on_two_discs_with_the_closed_form() {
    let (j1, j2, k): (f64, f64, f64) = (0.35, 1.7, 2.4e5);
    let m = model(&two_disc(j1, j2, k, ""));
    let (e, h) = assert_agree(&m, "two discs");
    // ω² = k (J1 + J2) / (J1 J2): the Holzer root to bisection precision, the eigenvalue to
    // a few ε (a 2×2 problem).
    let exact = (k * (j1 + j2) / (j1 * j2)).sqrt();
    assert!(e[0].rigid && h[0].rigid);
    for w in [e[1].omega_rad_s, h[1].omega_rad_s] {
        assert!((w - exact).abs() <= 1e-12 * exact, "{w} vs {exact}");
    }
    // Node where θ changes sign: θ_b / θ_a = −J1/J2 (momentum balance).
    let x = &e[1].shape;
    assert!((x[1] / x[0] + j1 / j2).abs() <= 1e-12);
}

#[test]
fn a_spring_to_ground_and_a_gear_match_their_closed_forms() {
    // Grounded: J1 J2 λ² − (J1 (k + k_g) + J2 k) λ + k k_g = 0 (det(K − λM) = 0).
    let (j1, j2, k, kg): (f64, f64, f64, f64) = (0.2, 1.1, 5.0e4, 900.0);
    let src = two_disc(j1, j2, k, "").replace(
        "])",
        "], ground_springs: [(station: \"b\", stiffness: 900.0)])",
    );
    let m = model(&src);
    let (e, h) = assert_agree(&m, "grounded two discs");
    let (a, b, c) = (j1 * j2, j1 * (k + kg) + j2 * k, k * kg);
    let disc = (b * b - 4.0 * a * c).sqrt();
    // The small root by the product form (no cancellation).
    let lam = [2.0 * c / (b + disc), (b + disc) / (2.0 * a)];
    for i in 0..2 {
        let exact = lam[i].sqrt();
        for w in [e[i].omega_rad_s, h[i].omega_rad_s] {
            assert!(
                (w - exact).abs() <= 1e-12 * exact,
                "mode {i}: {w} vs {exact}"
            );
        }
    }
    // A gear of speed ratio n before disc b, written in actual angles φ: V = k (φ_b − n φ_a)²/2
    // gives ω² = k (J1 + n² J2) / (J1 J2), which the referred model must reproduce.
    let n = 3.2;
    let m = model(&two_disc(j1, j2, k, &format!(", gear_ratio: {n}")));
    let (e, _) = assert_agree(&m, "geared two discs");
    let exact = (k * (j1 + n * n * j2) / (j1 * j2)).sqrt();
    assert!((e[1].omega_rad_s - exact).abs() <= 1e-12 * exact);
    assert_eq!(m.speed_ratio, vec![1.0, n]);
    // The shaft runs at b's speed: its actual torque is the referred one over n.
    let d = 0.05;
    let m = model(&two_disc(
        j1,
        j2,
        k,
        &format!(", gear_ratio: {n}, diameter: {d}"),
    ));
    let tau = m.nominal_stress_pa(0, 1000.0).unwrap();
    assert!((tau - 16.0 * 1000.0 / n / (PI * d * d * d)).abs() <= 1e-9 * tau);
}

#[test]
fn holzer_and_eigen_agree_on_three_discs_with_the_closed_form() {
    // Free-free: J1 J2 J3 λ² − (k1 J3 (J1 + J2) + k2 J1 (J2 + J3)) λ + k1 k2 (J1 + J2 + J3) = 0.
    let (j1, j2, j3, k1, k2): (f64, f64, f64, f64, f64) = (0.06, 0.4, 2.1, 1.4e6, 3.1e4);
    let src = format!(
        "(name: \"three\", stations: [(name: \"a\", inertia: {j1}), (name: \"b\", inertia: {j2}),
          (name: \"c\", inertia: {j3})], shafts: [(stiffness: {k1:e}), (stiffness: {k2:e})])"
    );
    let m = model(&src);
    let (e, h) = assert_agree(&m, "three discs");
    let (a, b, c) = (
        j1 * j2 * j3,
        k1 * j3 * (j1 + j2) + k2 * j1 * (j2 + j3),
        k1 * k2 * (j1 + j2 + j3),
    );
    let disc = (b * b - 4.0 * a * c).sqrt();
    let lam = [2.0 * c / (b + disc), (b + disc) / (2.0 * a)];
    for i in 0..2 {
        let exact = lam[i].sqrt();
        for w in [e[i + 1].omega_rad_s, h[i + 1].omega_rad_s] {
            // The eigenvalue to ε·λ_max absolute: λ_max/λ_1 ≈ 250 here.
            assert!(
                (w - exact).abs() <= 1e-12 * exact,
                "mode {i}: {w} vs {exact}"
            );
        }
    }
}

#[test]
fn genset_holzer_and_eigen_agree_island_and_grid() {
    let spec = TorsionSpec::genset();
    let grid = spec.model();
    assert_eq!(grid.len(), 10);
    let total: f64 = grid.inertia.iter().sum();
    assert!((total - 3.97608).abs() < 1e-12, "{total}");
    let (e, h) = assert_agree(&grid, "genset on the grid");
    let (ei, hi) = assert_agree(&grid.island(), "genset island");
    assert!(!e[0].rigid && ei[0].rigid && hi[0].rigid);
    for (a, b) in e.iter().zip(&h) {
        eprintln!(
            "grid:   eigen {:.10} rad/s {:.10} Hz  Holzer {:.10} rad/s  rel {:.2e}",
            a.omega_rad_s,
            a.frequency_hz,
            b.omega_rad_s,
            (a.omega_rad_s - b.omega_rad_s).abs() / a.omega_rad_s.max(1e-300)
        );
    }
    for (a, b) in ei.iter().zip(&hi) {
        eprintln!(
            "island: eigen {:.10} rad/s {:.10} Hz  Holzer {:.10} rad/s  rel {:.2e}",
            a.omega_rad_s,
            a.frequency_hz,
            b.omega_rad_s,
            (a.omega_rad_s - b.omega_rad_s).abs() / a.omega_rad_s.max(1e-300)
        );
    }
    // The two lowest modes against a two-inertia estimate: the engine and flywheel
    // (J1 = 2.55608 kg m²) rigid, the coupling (31e3 N m/rad) to the hub and rotor
    // (J2 = 1.42 kg m²) on the grid spring (2870 N m/rad), the closed form of the grounded
    // two discs above. The crank and generator shafts are 50 times stiffer than the coupling:
    // the estimate is high by their compliance, under 0.2 % for the grid mode (measured
    // 0.04 %) and 1 % for the coupling mode (measured 0.8 %).
    let (j1, j2, k, kg) = (total - 1.42, 1.42, 31.0e3, 2870.0);
    let (a, b, c) = (j1 * j2, j1 * (k + kg) + j2 * k, k * kg);
    let disc = (b * b - 4.0 * a * c).sqrt();
    let est = [
        (2.0 * c / (b + disc)).sqrt(),
        ((b + disc) / (2.0 * a)).sqrt(),
    ];
    let w = [e[0].omega_rad_s, e[1].omega_rad_s];
    assert!(
        w[0] < est[0] && est[0] / w[0] - 1.0 < 0.002,
        "{w:?} {est:?}"
    );
    assert!(w[1] < est[1] && est[1] / w[1] - 1.0 < 0.01, "{w:?} {est:?}");
    // The island's coupling mode is where genset.md evaluates the coupling's damping
    // ("ω ≈ 182.7 rad/s", 4 figures: 0.05 %), so the RON file's c = 30.516 is taken there.
    assert!(
        (ei[1].omega_rad_s / 182.7 - 1.0).abs() < 5e-4,
        "{}",
        ei[1].omega_rad_s
    );
    // The grid spring hardly moves the elastic modes above it (2870 N m/rad against 31e3).
    for k in 2..10 {
        assert!((e[k].omega_rad_s / ei[k].omega_rad_s - 1.0).abs() < 0.01);
    }
}

#[test]
fn genset_mode_shapes_are_mass_normalized_orthogonal_and_match_holzer() {
    let grid = TorsionSpec::genset().model();
    for m in [grid.clone(), grid.island()] {
        let (e, h) = both(&m);
        let n = m.len();
        // XᵀMX = I: the eigenvectors are orthonormal to a few ε·n in the scaled problem.
        for a in 0..n {
            for b in 0..n {
                let dot: f64 = (0..n)
                    .map(|i| e[a].shape[i] * m.inertia[i] * e[b].shape[i])
                    .sum();
                let want = if a == b { 1.0 } else { 0.0 };
                assert!((dot - want).abs() < 1e-12, "modes {a},{b}: {dot}");
            }
        }
        // Holzer's shapes, normalized alike, against the eigenvectors: an eigenvector's error
        // is about ε·λ_max over the gap to the next eigenvalue (smallest relative gap between
        // the cylinder modes about 0.1): 1e-9 in these units (entries up to 1/√J ≈ 4).
        for (k, (a, b)) in e.iter().zip(&h).enumerate() {
            let x = b.shape(&m);
            let err = a
                .shape
                .iter()
                .zip(&x)
                .fold(0.0f64, |acc, (p, q)| acc.max((p - q).abs()));
            assert!(err < 1e-9, "mode {k}: shape differs by {err:e}");
        }
    }
}

#[test]
fn the_holzer_table_is_consistent_and_renders_as_markdown() {
    let m = TorsionSpec::genset().model();
    let modes = m.holzer().unwrap();
    let md = modes[3].markdown();
    assert!(md.contains("rad/s") && md.contains("Hz"));
    assert!(md.contains("| Mass No. | Station | J, kg m²"));
    // Header, separator, ten stations.
    assert_eq!(
        md.lines().filter(|l| l.starts_with('|')).count(),
        12,
        "{md}"
    );
    for mode in &modes {
        let rows = &mode.rows;
        assert_eq!(rows[0].theta, 1.0);
        for w in rows.windows(2) {
            let twist = w[0].twist.unwrap();
            assert!((w[0].theta - twist - w[1].theta).abs() <= 1e-15 * w[0].theta.abs().max(1.0));
            assert!(
                (twist * w[0].shaft_stiffness.unwrap() - w[0].total_torque).abs()
                    <= 1e-12 * w[0].total_torque.abs()
            );
        }
        let last = rows.last().unwrap();
        assert!(last.twist.is_none());
        assert_eq!(last.total_torque, mode.residual);
        // The root is bracketed to machine precision: the residual changes sign within
        // ±1e-14 relative of ω (bisection stops at adjacent floats, 1.1e-16 relative).
        if !mode.rigid {
            let w = mode.omega_rad_s;
            let (a, b) = (
                m.holzer_residual(w * (1.0 - 1e-14)),
                m.holzer_residual(w * (1.0 + 1e-14)),
            );
            assert!(a.signum() != b.signum(), "{w}: {a} {b}");
        }
    }
}

#[test]
fn bad_models_give_located_errors() {
    let cases = [
        (
            "(name: \"cyl 3\", inertia: 0.05768)",
            "(name: \"cyl 3\", inertia: -0.05768)",
            "inertia",
        ),
        (
            "(name: \"crank nose\", stiffness: 1.40e6",
            "(name: \"crank nose\", stiffness: 0.0",
            "stiffness",
        ),
        ("damping: 30.516", "damping: -30.516", "damping"),
        (
            "(station: \"generator rotor\", stiffness: 2870.0)",
            "(station: \"rotor\", stiffness: 2870.0)",
            "no station named",
        ),
        (
            "(name: \"cyl 2\", inertia: 0.05768)",
            "(name: \"cyl 1\", inertia: 0.05768)",
            "used twice",
        ),
        (
            "(station: \"cyl 4\", firing_deg: 600.0)",
            "(station: \"cyl 4\", firing_deg: 720.0)",
            "firing_deg must lie in [0, 720)",
        ),
        (
            "speed_pickup: \"flywheel\"",
            "speed_pickup: \"fly wheel\"",
            "no station named",
        ),
    ];
    for (good, bad, said) in cases {
        assert!(GENSET_RON.contains(good), "{good}");
        let src = GENSET_RON.replacen(good, bad, 1);
        let err = TorsionSpec::from_ron(&src, "genset.ron").unwrap_err();
        // The last line with the bad text: the duplicate name is the second "cyl 1".
        let lines: Vec<&str> = src.lines().collect();
        let line = lines.iter().rposition(|l| l.contains(bad)).unwrap() + 1;
        assert_eq!(err.line(), Some(line), "{bad}: {err:?}");
        assert!(err.column().is_some());
        assert!(err.message().contains(said), "{}", err.message());
        assert_eq!(err.file(), "genset.ron");
    }
    // Empty model; one shaft too many; a syntax error (missing field) located by ron.
    let err =
        TorsionSpec::from_ron("(name: \"x\", stations: [], shafts: [])", "x.ron").unwrap_err();
    assert!(err.message().contains("no stations"), "{}", err.message());
    let src = two_disc(1.0, 1.0, 1.0, "").replace("])", "), (stiffness: 2.0])");
    let src = src.replace(
        "(stiffness: 1e0)), (stiffness: 2.0]",
        "(stiffness: 1e0), (stiffness: 2.0)]",
    );
    let err = TorsionSpec::from_ron(&src, "x.ron").unwrap_err();
    assert!(
        err.message().contains("need 1 shafts"),
        "{src}\n{}",
        err.message()
    );
    let err = TorsionSpec::from_ron(
        "(name: \"x\",\n stations: [(name: \"a\")], shafts: [])",
        "x.ron",
    )
    .unwrap_err();
    assert_eq!(err.line(), Some(2), "{err:?}");
    assert!(err.message().contains("inertia"), "{}", err.message());
}

#[test]
fn the_thesis_frequencies_are_rad_per_s() {
    // Seed 001 §4.3 C, order 6: 182.77, 662.44 and 1148 "Hz" give 291, 1055 and 1827 rpm.
    // The thesis rounds to whole rpm and quotes 662.44 and 662.5 for the same mode, so the
    // tolerance is 1 rpm; reading the values as Hz would give 2π times as much (6624 rpm).
    for (omega, rpm) in [(182.77, 291.0), (662.44, 1055.0), (1148.0, 1827.0)] {
        let n = critical_speed_rpm(omega, 6.0);
        assert!((n - rpm).abs() < 1.0, "{omega} rad/s: {n} rpm vs {rpm}");
        let as_hz = critical_speed_rpm(2.0 * PI * omega, 6.0);
        assert!((as_hz - rpm).abs() > 1000.0);
    }
}

#[test]
fn genset_matrices_hold_the_springs_and_dampers_to_ground() {
    // 1ᵀ K 1 is the total spring to ground (the shafts' terms cancel in a rigid rotation),
    // 1ᵀ C 1 the total absolute damping: 2870 N m/rad; 6 × 0.166667 + 32.047 N m s/rad.
    let m = TorsionSpec::genset().model();
    let sum = |a: faer::Mat<f64>| {
        let mut s = 0.0;
        for i in 0..a.nrows() {
            for j in 0..a.ncols() {
                s += a[(i, j)];
            }
        }
        s
    };
    assert!((sum(m.stiffness_matrix()) - 2870.0).abs() < 1e-6);
    assert!(sum(m.island().stiffness_matrix()).abs() < 1e-6);
    assert!((sum(m.damping_matrix()) - (6.0 * 0.166667 + 32.047)).abs() < 1e-9);
    // The coupling's damping sits across stations 8 and 9 (flywheel, hub) only.
    let c = m.damping_matrix();
    assert_eq!((c[(7, 8)], c[(8, 7)]), (-30.516, -30.516));
    assert!((sum(m.mass_matrix()) - 3.97608).abs() < 1e-12);
    // The island's rigid mode turns every station alike: θ = 1/√ΣJ (mass-normalized).
    let rigid = &m.island().natural_modes().unwrap()[0];
    for &x in &rigid.shape {
        assert!((x - 1.0 / 3.97608f64.sqrt()).abs() < 1e-9, "{x}");
    }
}

fn twin_pairs(k_weak: f64) -> TorsionModel {
    // Two identical two-disc rotors (1 kg m², 1e6 N m/rad) joined by a weak shaft: their
    // modes near ω = √2e6 = 1414 rad/s split by about k_weak / (2 ω) rad/s.
    model(&format!(
        "(name: \"twins\", stations: [(name: \"a\", inertia: 1.0), (name: \"b\", inertia: 1.0),
          (name: \"c\", inertia: 1.0), (name: \"d\", inertia: 1.0)],
          shafts: [(stiffness: 1e6), (stiffness: {k_weak:e}), (stiffness: 1e6)])"
    ))
}

#[test]
fn close_roots_are_found_by_refining_the_scan_or_refused() {
    // k_weak = 1e3: the pair 0.35 rad/s apart, inside one interval of the first grid
    // (2020 rad/s / 4096 = 0.49 rad/s); the refined grid finds both, agreeing with eigen.
    let m = twin_pairs(1e3);
    let (e, _) = assert_agree(&m, "twins");
    assert!(e[3].omega_rad_s - e[2].omega_rad_s < 0.49, "{e:?}");
    // k_weak = 1e-3: 3.5e-7 rad/s apart, below the finest grid's 1.2e-4 rad/s: an error
    // naming what was missed, not a wrong list.
    let err = twin_pairs(1e-3).holzer().unwrap_err();
    assert!(err.to_string().contains("found 1 of the 3"), "{err}");
}
