//! `waiter plan --tilt` and `waiter plot --tilt` from the command line:
//! the summary's tilt section, the refusals (exit 2, naming the option,
//! nothing written) and the figure.

mod common;

use common::{json, success_json, temp, waiter};

#[test]
fn a_tilted_plan_reports_its_tilt_the_level_duration_and_the_binding_constraint() {
    let out_file = temp("tilted.csv");
    let out = out_file.display().to_string();
    let v = success_json(&[
        "plan",
        "--tilt",
        "--velocity",
        "1.0",
        "--jerk",
        "9",
        "--json",
        "--out",
        &out,
    ]);
    let tilt = &v["tilt"];
    let duration = v["duration"].as_f64().unwrap();
    let level = tilt["level_duration"].as_f64().unwrap();
    assert!(duration <= 0.75 * level, "{duration} against {level}");
    let max_rad = tilt["max_rad"].as_f64().unwrap();
    assert!(max_rad > 0.1 && max_rad <= 0.35 + 1e-3, "{max_rad}");
    assert_eq!(
        v["verification"]["max_tray_tilt_rad"].as_f64().unwrap(),
        max_rad
    );
    assert_eq!(v["profile"]["order"], 5);
    let binding = &tilt["binding"];
    assert!(binding["constraint"].is_string());
    let usage = binding["usage"].as_f64().unwrap();
    assert!(usage > 0.9 && usage <= 1.0, "{usage}");
    for key in ["jerk", "snap", "crackle", "acceleration", "compensation"] {
        assert!(tilt[key].as_f64().unwrap() > 0.0, "{key}");
    }
    assert!(tilt["jerk"].as_f64().unwrap() <= 9.0);
    // the stream was written, ending at rest
    let text = std::fs::read_to_string(&out_file).unwrap();
    assert_eq!(
        text.lines().count(),
        v["ticks"].as_u64().unwrap() as usize + 1
    );
    // the text summary names the same figures
    let out = waiter(&["plan", "--tilt", "--velocity", "1.0", "--jerk", "9"]);
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(
        text.contains("level tray:") && text.contains("binding"),
        "{text}"
    );
}

#[test]
fn bad_tilt_options_exit_2_naming_the_option_and_write_nothing() {
    let never = temp("never-tilted.csv");
    let never_s = never.display().to_string();
    let trials = temp("trials-only.json");
    std::fs::write(
        &trials,
        r#"{"name": "trials only", "tipping_trials": {"backward": [0.09], "forward": [0.06]}}"#,
    )
    .unwrap();
    let trials_s = trials.display().to_string();
    let cases: [(&[&str], &str); 9] = [
        (&["--tilt", "--max-tilt", "0"], "--max-tilt is"),
        (&["--tilt", "--max-tilt", "-0.3"], "--max-tilt is"),
        (&["--tilt", "--max-tilt", "1.2"], "--max-tilt is"),
        (&["--tilt", "--compensation", "1.5"], "--compensation is"),
        (&["--tilt", "--snap", "NaN"], "--snap is"),
        (&["--tilt", "--order", "3"], "--order is"),
        (&["--tilt", "--order", "4"], "--order is"),
        (&["--tilt", "--method", "optimize"], "--method is"),
        (&["--tilt", "--payload", &trials_s], "--payload is"),
    ];
    for (args, name) in cases {
        let mut line = vec!["plan", "--json", "--out", &never_s];
        line.extend_from_slice(args);
        let out = waiter(&line);
        assert_eq!(out.status.code(), Some(2), "{args:?}");
        let v = json(&out);
        assert!(v["error"].as_str().unwrap().contains(name), "{args:?}: {v}");
        assert!(!never.exists(), "{args:?} left a file");
    }
    // the tilt options need --tilt
    let out = waiter(&["plan", "--max-tilt", "0.3"]);
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("--tilt"));
}

#[test]
fn the_tilt_figure_is_drawn() {
    let file = temp("tilt.svg");
    let out = waiter(&[
        "plot",
        "--tilt",
        "--compensation",
        "1",
        "--out",
        &file.display().to_string(),
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let svg = std::fs::read_to_string(&file).unwrap();
    assert!(svg.starts_with("<svg") || svg.starts_with("<?xml"));
    for caption in [
        "tray tilt and the load",
        "zero-moment point in the support region",
        "level tray, same acceleration",
    ] {
        assert!(svg.contains(caption), "{caption}");
    }
}
