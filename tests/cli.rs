//! The `quadboat` binary end to end: outputs, exit statuses and error messages.

use crate::support::quadboat;

#[test]
fn vehicle_json_reports_the_envelope_and_reach() {
    let out = quadboat(&["vehicle", "--json"]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).expect("valid JSON");
    let fx = v["fully_actuated"]["envelope"]["max_fx_n"]
        .as_f64()
        .unwrap();
    // Four 10 N thrusters at 45 degrees to the surge axis.
    assert!(
        (fx - 40.0 * std::f64::consts::FRAC_1_SQRT_2).abs() < 1e-9,
        "{fx}"
    );
    let fy = v["underactuated"]["envelope"]["max_fy_n"].as_f64().unwrap();
    assert!(fy.abs() < 1e-9, "no sway with the hulls fore-aft: {fy}");
    let reach = v["kinematics"]["reach_at_zero_m"].as_f64().unwrap();
    assert!((reach - 0.28171).abs() < 1e-4, "{reach}");
    let width = v["fully_actuated"]["posture"]["width_y_m"]
        .as_f64()
        .unwrap();
    assert!((width - 1.29).abs() < 1e-3, "{width}");
}

#[test]
fn vehicle_table_names_its_figures() {
    let out = quadboat(&["vehicle"]);
    assert!(out.status.success());
    let text = String::from_utf8_lossy(&out.stdout);
    for needle in [
        "body lift (m)",
        "overall width (m)",
        "fully actuated",
        "underactuated",
    ] {
        assert!(text.contains(needle), "missing {needle:?} in\n{text}");
    }
}

#[test]
fn bad_vehicle_files_exit_2_with_file_line_and_field() {
    let dir = tempfile::tempdir().unwrap();
    let cases = [
        (
            "unknown.yaml",
            "mass_kg: 25\nleg:\n  a7_m: 0.1\n",
            "unknown.yaml:3:",
            "a7_m",
        ),
        (
            "range.yaml",
            "thruster:\n  max_forward_n: 0\n",
            "range.yaml:2:3:",
            "thruster.max_forward_n",
        ),
        ("type.yaml", "mass_kg: heavy\n", "type.yaml:1:", "mass_kg"),
    ];
    for (name, text, location, field) in cases {
        let path = dir.path().join(name);
        std::fs::write(&path, text).unwrap();
        let out = quadboat(&["vehicle", "--vehicle", path.to_str().unwrap()]);
        assert_eq!(out.status.code(), Some(2), "{name}");
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(
            err.contains(location) && err.contains(field),
            "{name}: {err}"
        );
        assert!(out.stdout.is_empty(), "{name}: nothing printed on failure");
    }
    let missing = dir.path().join("absent.yaml");
    let out = quadboat(&["vehicle", "--vehicle", missing.to_str().unwrap()]);
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("absent.yaml"));
}
