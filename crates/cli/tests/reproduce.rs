//! `waiter reproduce --json` against the paper's printed numbers at their
//! printed precision, row by row; and the figures: valid SVG with labelled
//! axes, structurally identical to the committed `docs/figures`.

use std::collections::BTreeMap;
use std::process::Command;

use serde_json::Value;
use waiter::paper::TABLE_I_DISAGREEING_ROWS;

fn waiter(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_waiter"))
        .args(args)
        .output()
        .expect("runs waiter")
}

fn f(v: &Value) -> f64 {
    v.as_f64().unwrap_or_else(|| panic!("not a number: {v}"))
}

/// `ours` equals `printed` at `decimals` decimals (within half a unit of
/// the last printed digit, plus rounding).
fn at_precision(ours: f64, printed: f64, decimals: i32) -> bool {
    (ours - printed).abs() <= 0.5 * 10f64.powi(-decimals) + 1e-12
}

#[test]
fn every_reproduced_number_matches_the_paper_at_its_printed_precision() {
    let out = waiter(&["reproduce", "--json"]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let report: Value = serde_json::from_slice(&out.stdout).unwrap();
    let mut compared = Vec::new();

    for r in report["table_i"].as_array().unwrap() {
        let row = r["row"].as_u64().unwrap() as usize;
        let (t1, t2) = (f(&r["paper"]["time_1"]), f(&r["paper"]["time_2"]));
        let dc = f(&r["ours"]["divide_and_concur"]);
        let opt = f(&r["ours"]["optimize"]);
        assert!(
            (dc - opt).abs() <= 1e-9 * dc,
            "Table I row {row}: d&c {dc} vs optimize {opt}"
        );
        assert!(
            format!("{dc:.3}") == format!("{t1:.3}") || format!("{dc:.3}") == format!("{t2:.3}"),
            "Table I row {row}"
        );
        assert!(
            (dc - t1).abs() <= 0.002 && (dc - t2).abs() <= 0.002,
            "Table I row {row}"
        );
        assert_eq!(t1 != t2, TABLE_I_DISAGREEING_ROWS.contains(&row));
        compared.push(format!("Table I row {row}: {dc:.3} vs {t1:.3} / {t2:.3}"));
    }

    let t3 = &report["table_iii"];
    for r in t3["trials"].as_array().unwrap() {
        let trial = &r["trial"];
        for side in ["back_acceleration", "front_acceleration"] {
            // Printed angles (1e-4 rad) move g tan(theta) by up to 5e-4.
            assert!(
                (f(&r["ours"][side]) - f(&r["paper"][side])).abs() <= 6e-4,
                "Table III trial {trial} {side}"
            );
        }
        compared.push(format!("Table III trial {trial}"));
    }
    let avg = &t3["average"];
    for (key, tol) in [
        ("back_acceleration", 3e-4),
        ("front_acceleration", 3e-4),
        ("back_angle", 1.5e-4),
        ("front_angle", 1.5e-4),
    ] {
        assert!(
            (f(&avg["ours"][key]) - f(&avg["paper"][key])).abs() <= tol,
            "Table III average {key}"
        );
        compared.push(format!("Table III average {key}"));
    }

    for (table, keys) in [
        ("table_iv", &["t01", "t12", "t34"][..]),
        ("table_v", &["t01", "t12", "t34", "t45", "t56"][..]),
    ] {
        for r in report[table].as_array().unwrap() {
            let label = if table == "table_iv" {
                &r["a"]
            } else {
                &r["a1"]
            };
            for key in keys {
                assert!(
                    at_precision(f(&r["ours"][key]), f(&r["paper"][key]), 3),
                    "{table} {label} {key}"
                );
            }
            assert!(
                at_precision(f(&r["ours"]["total"]), f(&r["paper"]["total"]), 5),
                "{table} {label} total"
            );
            let verdict = r["ours"]["verdict"].as_str().unwrap();
            assert!(["Stable", "Wobble", "Tip over"].contains(&verdict));
            compared.push(format!(
                "{table} A = {label}: total {} ({} / ours {verdict})",
                r["ours"]["total"], r["paper"]["remark"]
            ));
        }
    }
    // The rigid-block model agrees with every row the paper found stable.
    for table in ["table_iv", "table_v"] {
        for r in report[table].as_array().unwrap() {
            if r["paper"]["remark"] == "Stable" {
                assert_eq!(r["ours"]["verdict"], "Stable");
            }
        }
    }

    let h = &report["headline"];
    assert_eq!(format!("{:.5}", f(&h["symmetric"]["ours"])), "2.12778");
    assert_eq!(format!("{:.5}", f(&h["asymmetric"]["ours"])), "1.98373");
    assert_eq!(format!("{:.1}", f(&h["gain_percent"]["ours"])), "6.8");
    compared.push("headline".into());
    for line in &compared {
        println!("compared {line}");
    }
    assert_eq!(compared.len(), 10 + 10 + 4 + 10 + 10 + 1);
}

/// Tag counts and the text of every label: the structure of an SVG.
fn structure(svg: &str) -> (BTreeMap<String, usize>, Vec<String>) {
    let doc = roxmltree::Document::parse(svg).expect("the SVG parses as XML");
    let mut tags = BTreeMap::new();
    let mut texts = Vec::new();
    for node in doc.descendants().filter(|n| n.is_element()) {
        *tags.entry(node.tag_name().name().to_string()).or_insert(0) += 1;
        if node.tag_name().name() == "text" {
            texts.push(node.text().unwrap_or("").trim().to_string());
        }
    }
    (tags, texts)
}

#[test]
fn figures_are_svg_with_labelled_axes_and_match_the_committed_ones() {
    let dir = std::env::temp_dir().join(format!("waiter-figures-{}", std::process::id()));
    let out = waiter(&["reproduce", "--figures", dir.to_str().unwrap()]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let committed = concat!(env!("CARGO_MANIFEST_DIR"), "/../../docs/figures");
    let expected_labels: [(&str, &[&str]); 5] = [
        (
            "fig4_total_time.svg",
            &[
                "A1 speed-up peak [m/s^2]",
                "A2 braking peak [m/s^2]",
                "total time [s]",
            ],
        ),
        (
            "fig5_divide_and_concur.svg",
            &["t [s]", "p [m]", "v [m/s]", "a [m/s^2]"],
        ),
        (
            "fig6_effort_weight.svg",
            &["reached peak [m/s^2]", "A1 (speed-up)", "A2 (braking)"],
        ),
        ("fig7_optimized.svg", &["t [s]", "j [m/s^3]", "jerk"]),
        (
            "rocking_tilt.svg",
            &[
                "t [s]",
                "tilt [rad] (+ back, - forward)",
                "stable: A1 = A2 = 0.4",
            ],
        ),
    ];
    for (name, labels) in expected_labels {
        let fresh = std::fs::read_to_string(dir.join(name)).unwrap();
        let (tags, texts) = structure(&fresh);
        for label in labels {
            assert!(
                texts.iter().any(|t| t == label),
                "{name} lacks the label {label}"
            );
        }
        assert!(fresh.contains("width=\"800\" height=\"600\""));
        let old = std::fs::read_to_string(format!("{committed}/{name}"))
            .unwrap_or_else(|_| panic!("docs/figures/{name} is committed"));
        assert_eq!(
            structure(&old),
            (tags, texts),
            "{name}: regenerate with `waiter reproduce --figures`"
        );
    }
}

#[test]
fn plot_writes_an_svg_of_the_plan() {
    let path = std::env::temp_dir().join(format!("waiter-plot-{}.svg", std::process::id()));
    let out = waiter(&["plot", "--out", path.to_str().unwrap()]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let (tags, texts) = structure(&std::fs::read_to_string(&path).unwrap());
    for label in [
        "p [m]",
        "v [m/s]",
        "a [m/s^2]",
        "j [m/s^3]",
        "dq [rad/s]",
        "speed-up limit",
        "braking limit",
        "dq7",
    ] {
        assert!(texts.iter().any(|t| t == label), "plot lacks {label}");
    }
    assert!(tags["polyline"] >= 4 + 7);
    let failing = waiter(&["plot", "--move", "0.9,0", "--out", "/tmp/never-plot.svg"]);
    assert_eq!(failing.status.code(), Some(3));
    assert!(!std::path::Path::new("/tmp/never-plot.svg").exists());
}
