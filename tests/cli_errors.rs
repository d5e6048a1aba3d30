//! Every refusal listed under "Errors" in the scene contract: exit status 2, one line on
//! stderr naming the file and the key or body, nothing on stdout, never a panic.

use std::process::Command;

use serde_json::{json, Value};

fn base() -> Value {
    json!({
        "params": {"c_n": 0.1, "c_t": 0.1, "mu": 0.1, "delta_ua": 0.5, "cutoff": 0.1, "k_n": 100.0, "k_na": 2.0},
        "bodies": [
            {"center": [0.0, 0.0], "vertices": [[-1, -1], [1, -1], [1, 1], [-1, 1]], "rounded_radius": 0.1, "mass": 1.0},
            {"center": [2.1, 0.0], "vertices": [[0, 0]], "rounded_radius": 0.2, "mass": 1.0}
        ],
        "steps": 10, "dt": 0.001, "snapshot_every": 5
    })
}

fn run_cli(args: &[&str], text: &str) -> (i32, String, String) {
    let dir = std::env::temp_dir().join(format!("rapier-dem-cli-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join(format!("scene-{:x}.json", fxhash(text)));
    std::fs::write(&path, text).unwrap();
    let mut full: Vec<&str> = args.to_vec();
    let p = path.to_str().unwrap().to_string();
    full.insert(1, &p);
    let out = Command::new(env!("CARGO_BIN_EXE_rapier-dem"))
        .args(&full)
        .output()
        .unwrap();
    let _ = std::fs::remove_file(&path);
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

fn fxhash(s: &str) -> u64 {
    s.bytes().fold(0xcbf29ce484222325u64, |h, b| {
        (h ^ b as u64).wrapping_mul(0x100000001b3)
    })
}

/// Applies `edit` to the base scene and expects exit 2 with `needle` in the message.
fn refused(verb: &str, edit: impl FnOnce(&mut Value), needle: &str) {
    let mut v = base();
    edit(&mut v);
    refused_text(verb, &v.to_string(), needle);
}

fn refused_text(verb: &str, text: &str, needle: &str) {
    let args: Vec<&str> = if verb == "run" {
        vec!["run", "--engine", "kernel"]
    } else {
        vec![verb]
    };
    let (code, stdout, stderr) = run_cli(&args, text);
    assert_eq!(code, 2, "expected exit 2 for {needle}; stderr: {stderr}");
    assert!(stdout.is_empty(), "stdout not empty: {stdout}");
    assert_eq!(
        stderr.trim_end().lines().count(),
        1,
        "one line expected: {stderr}"
    );
    assert!(
        stderr.contains(needle),
        "message {stderr:?} should mention {needle:?}"
    );
    assert!(
        stderr.contains("scene-"),
        "message should name the file: {stderr}"
    );
}

fn body(v: &mut Value, k: usize) -> &mut Value {
    &mut v["bodies"][k]
}

#[test]
fn valid_scene_is_accepted() {
    let (code, out, err) = run_cli(&["forces"], &base().to_string());
    assert_eq!(code, 0, "{err}");
    let v: Value = serde_json::from_str(&out).unwrap();
    assert_eq!(v["bodies"].as_array().unwrap().len(), 2);
    assert!(v["pe"].is_f64());
    let (code, out, err) = run_cli(&["run", "--engine", "kernel"], &base().to_string());
    assert_eq!(code, 0, "{err}");
    let v: Value = serde_json::from_str(&out).unwrap();
    let steps: Vec<u64> = v["snapshots"]
        .as_array()
        .unwrap()
        .iter()
        .map(|s| s["step"].as_u64().unwrap())
        .collect();
    assert_eq!(steps, vec![0, 5, 10]);
}

#[test]
fn forces_does_not_need_run_keys() {
    let mut v = base();
    let o = v.as_object_mut().unwrap();
    o.remove("steps");
    o.remove("dt");
    o.remove("snapshot_every");
    let (code, _, err) = run_cli(&["forces"], &v.to_string());
    assert_eq!(code, 0, "{err}");
}

#[test]
fn malformed_documents() {
    refused_text("forces", "{\"params\": ", "EOF");
    refused_text("forces", "not json", "expected");
    refused_text("forces", "[1, 2]", "document");
    refused_text("forces", "{\"params\": {\"c_n\": NaN}}", "malformed JSON");
    let huge = base().to_string().replace("\"c_n\":0.1", "\"c_n\":1e400");
    assert!(huge.contains("1e400"));
    refused_text("forces", &huge, "number out of range");
}

#[test]
fn duplicate_keys_are_refused() {
    let text = base()
        .to_string()
        .replacen("\"steps\":10", "\"steps\":10,\"steps\":20", 1);
    assert!(text.contains("\"steps\":20"), "{text}");
    refused_text("run", &text, "duplicate field `steps`");
}

#[test]
fn missing_file() {
    let out = Command::new(env!("CARGO_BIN_EXE_rapier-dem"))
        .args(["forces", "/nonexistent/scene.json"])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("/nonexistent/scene.json"));
}

#[test]
fn unknown_and_missing_keys() {
    refused(
        "forces",
        |v| v["colour"] = json!("red"),
        "unknown field `colour`",
    );
    refused("forces", |v| v["params"]["k_t"] = json!(1.0), "params");
    refused("forces", |v| body(v, 1)["radius"] = json!(1.0), "bodies[1]");
    refused(
        "forces",
        |v| {
            v.as_object_mut().unwrap().remove("params");
        },
        "params",
    );
    refused(
        "forces",
        |v| {
            v.as_object_mut().unwrap().remove("bodies");
        },
        "bodies",
    );
    refused(
        "forces",
        |v| {
            v["params"].as_object_mut().unwrap().remove("mu");
        },
        "mu",
    );
    refused(
        "forces",
        |v| {
            body(v, 0).as_object_mut().unwrap().remove("mass");
        },
        "bodies[0]",
    );
    refused(
        "forces",
        |v| {
            body(v, 0).as_object_mut().unwrap().remove("vertices");
        },
        "vertices",
    );
    refused(
        "forces",
        |v| v["pair_coeff"] = json!([{"types": [1, 2], "k_n": 1.0}]),
        "k_na",
    );
}

#[test]
fn wrong_types_and_lengths() {
    refused(
        "forces",
        |v| body(v, 0)["center"] = json!([0.0]),
        "bodies[0].center",
    );
    refused(
        "forces",
        |v| body(v, 0)["center"] = json!([0.0, 1.0, 2.0]),
        "bodies[0].center",
    );
    refused(
        "forces",
        |v| body(v, 0)["mass"] = json!("heavy"),
        "bodies[0].mass",
    );
    refused(
        "forces",
        |v| body(v, 0)["vertices"] = json!([[0, 0, 0], [1, 0, 0]]),
        "vertices",
    );
    refused("forces", |v| body(v, 0)["fixed"] = json!(1), "fixed");
    refused("forces", |v| body(v, 0)["type"] = json!(1.5), "type");
    refused(
        "forces",
        |v| v["gravity"] = json!([0.0, -9.8, 0.0]),
        "gravity",
    );
    refused("forces", |v| v["bodies"] = json!({}), "bodies");
}

#[test]
fn bad_shapes() {
    refused(
        "forces",
        |v| body(v, 0)["vertices"] = json!([[0, 0], [2, 0], [1, 0.2], [1, 2]]),
        "not strictly convex",
    );
    refused(
        "forces",
        |v| body(v, 0)["vertices"] = json!([[0, 0], [1, 1], [0, 1], [1, 0]]),
        "bodies[0].vertices",
    );
    refused(
        "forces",
        |v| body(v, 0)["vertices"] = json!([[0, 0], [1, 0], [2, 0]]),
        "zero area",
    );
    refused(
        "forces",
        |v| body(v, 0)["vertices"] = json!([[0, 0], [1, 0], [1, 0], [0, 1]]),
        "coincide",
    );
    refused("forces", |v| body(v, 0)["vertices"] = json!([]), "empty");
    refused(
        "forces",
        |v| body(v, 1)["vertices"] = json!([[0.5, 0]]),
        "disk",
    );
    refused(
        "forces",
        |v| body(v, 0)["vertices"] = json!([[0, 0], [0, 0]]),
        "coincide",
    );
}

#[test]
fn out_of_range_numbers() {
    refused(
        "forces",
        |v| body(v, 0)["mass"] = json!(0.0),
        "bodies[0].mass",
    );
    refused(
        "forces",
        |v| body(v, 0)["mass"] = json!(-1.0),
        "bodies[0].mass",
    );
    refused(
        "forces",
        |v| body(v, 1)["rounded_radius"] = json!(-0.1),
        "bodies[1].rounded_radius",
    );
    refused(
        "forces",
        |v| body(v, 0)["izz"] = json!(0.0),
        "bodies[0].izz",
    );
    refused(
        "forces",
        |v| body(v, 1)["rounded_radius"] = json!(0.0),
        "bodies[1].izz",
    );
    refused("forces", |v| v["params"]["k_n"] = json!(0.0), "params.k_n");
    refused(
        "forces",
        |v| v["params"]["k_na"] = json!(-1.0),
        "params.k_na",
    );
    refused("forces", |v| v["params"]["c_n"] = json!(-0.1), "params.c_n");
    refused("forces", |v| v["params"]["c_t"] = json!(-0.1), "params.c_t");
    refused("forces", |v| v["params"]["mu"] = json!(-0.1), "params.mu");
    refused(
        "forces",
        |v| v["params"]["delta_ua"] = json!(0.0),
        "params.delta_ua",
    );
    refused(
        "forces",
        |v| v["params"]["cutoff"] = json!(-0.1),
        "params.cutoff",
    );
    refused(
        "forces",
        |v| v["pair_coeff"] = json!([{"types": [0, 1], "k_n": 1.0, "k_na": 0.0}]),
        "pair_coeff[0].types",
    );
    refused(
        "forces",
        |v| v["pair_coeff"] = json!([{"types": [1, 1], "k_n": -1.0, "k_na": 0.0}]),
        "pair_coeff[0].k_n",
    );
    refused(
        "forces",
        |v| body(v, 0)["type"] = json!(0),
        "bodies[0].type",
    );
    refused("forces", |v| v["model"] = json!("hertz"), "unknown model");
}

#[test]
fn run_settings() {
    refused("run", |v| v["dt"] = json!(0.0), "dt");
    refused("run", |v| v["dt"] = json!(-0.001), "dt");
    refused("run", |v| v["steps"] = json!(-1), "steps");
    refused("run", |v| v["snapshot_every"] = json!(0), "snapshot_every");
    refused(
        "run",
        |v| {
            v.as_object_mut().unwrap().remove("dt");
        },
        "dt",
    );
    refused(
        "run",
        |v| {
            v.as_object_mut().unwrap().remove("steps");
        },
        "steps",
    );
}

#[test]
fn degenerate_but_valid_states_give_finite_forces() {
    let mut v = base();
    body(&mut v, 1)["center"] = json!([0.0, 0.0]); // disk on the square's centre
    v["bodies"].as_array_mut().unwrap().push(json!(
        {"center": [0.0, 0.0], "vertices": [[-1, -1], [1, -1], [1, 1], [-1, 1]], "rounded_radius": 0.1, "mass": 1.0}));
    v["bodies"].as_array_mut().unwrap().push(json!(
        {"center": [0.0, 0.0], "vertices": [[0, 0]], "rounded_radius": 0.2, "mass": 1.0}));
    let (code, out, err) = run_cli(&["forces"], &v.to_string());
    assert_eq!(code, 0, "{err}");
    assert!(!out.contains("null") && !out.contains("NaN"), "{out}");
}
