//! The worked examples E1–E6 of the design note, with the numbers the LAMMPS 2025 binary gave
//! (quoted in the note). The same cases, re-run through the oracle, live in the fixtures.

use rapier_dem::app::run::forces_of;
use rapier_dem::app::scene::Scene;

const SQUARE: &str = "[[-1,-1],[1,-1],[1,1],[-1,1]]";

fn scene(params: &str, bodies: &[String]) -> Scene {
    let text = format!(
        "{{\"model\": \"lammps-2025\", \"params\": {params}, \"bodies\": [{}]}}",
        bodies.join(",")
    );
    Scene::from_json(&text, "inline").unwrap()
}

fn square(center: (f64, f64), theta: f64, v: (f64, f64), omega: f64) -> String {
    format!(
        "{{\"center\": [{}, {}], \"theta\": {theta}, \"vertices\": {SQUARE}, \"rounded_radius\": 0.1, \
          \"mass\": 1, \"velocity\": [{}, {}], \"omega\": {omega}}}",
        center.0, center.1, v.0, v.1
    )
}

fn close(a: f64, b: f64, what: &str) {
    // Measured: at most 8.9e-16 relative to max(1, |LAMMPS|).
    let err = (a - b).abs() / b.abs().max(1.0);
    assert!(err <= 1e-13, "{what}: {a} vs LAMMPS {b} (rel {err:e})");
}

const IZZ_SQUARE: f64 = 4.0 / 6.0;

#[test]
fn e1_vertex_on_two_edges_breaks_momentum() {
    let s = scene(
        r#"{"c_n":1,"c_t":0.5,"mu":0.2,"delta_ua":1,"cutoff":0.1,"k_n":100,"k_na":2}"#,
        &[
            square((0.0, 0.0), 0.0, (0.0, 0.0), 0.0),
            square((2.15, 0.3), 0.3, (-0.5, 0.1), 0.2 / IZZ_SQUARE),
        ],
    );
    let f = forces_of(&s);
    close(f.bodies[0].fx, 12.200053318219886, "f1x");
    close(f.bodies[0].fy, 24.753586367005106, "f1y");
    close(f.bodies[0].tz, 12.993916520319571, "t1");
    close(f.bodies[1].fx, -0.5428568126533653, "f2x");
    close(f.bodies[1].fy, -43.69154026271708, "f2y");
    close(f.bodies[1].tz, 52.55266662233454, "t2");
    close(f.pe, 3.910177878886618, "pe");
}

#[test]
fn e2_disk_in_corner_gets_no_force() {
    let disk = r#"{"center":[-0.95,-0.93],"vertices":[[0,0]],"rounded_radius":0.1,"mass":1}"#;
    for order in [
        [disk.to_string(), square((0.0, 0.0), 0.0, (0.0, 0.0), 0.0)],
        [square((0.0, 0.0), 0.0, (0.0, 0.0), 0.0), disk.to_string()],
    ] {
        let s = scene(
            r#"{"c_n":0.7,"c_t":0.4,"mu":0.3,"delta_ua":0.5,"cutoff":0.1,"k_n":100,"k_na":2}"#,
            &order,
        );
        let f = forces_of(&s);
        for b in &f.bodies {
            assert_eq!((b.fx, b.fy, b.tz), (0.0, 0.0, 0.0));
        }
        close(f.pe, 1.914, "pe");
    }
}

#[test]
fn e3_corner_to_corner_double_counting() {
    let s = scene(
        r#"{"c_n":0.7,"c_t":0.4,"mu":0.3,"delta_ua":0.5,"cutoff":0.1,"k_n":100,"k_na":2}"#,
        &[
            square((0.0, 0.0), 0.0, (0.0, 0.0), 0.0),
            square((2.15, 2.15), 0.0, (0.0, 0.0), 0.0),
        ],
    );
    let f = forces_of(&s);
    close(f.bodies[0].fx, 0.2485281374238574, "f1x");
    close(f.bodies[0].fy, 0.2485281374238574, "f1y");
    assert!(f.bodies[0].tz.abs() < 1e-14);
    close(f.pe, 0.009116882454314131, "pe");
}

#[test]
fn e4_disk_disk_damped_on_centre_velocities() {
    let s = scene(
        r#"{"c_n":1,"c_t":1,"mu":0.5,"delta_ua":1,"cutoff":0.1,"k_n":10,"k_na":1}"#,
        &[
            r#"{"center":[0,0],"vertices":[[0,0]],"rounded_radius":0.5,"mass":1,"velocity":[0.3,-0.2],"omega":4}"#.into(),
            r#"{"center":[0.95,0.2],"vertices":[[0,0]],"rounded_radius":0.5,"mass":1,"velocity":[-0.4,0.1],"omega":-2.4}"#.into(),
        ],
    );
    let f = forces_of(&s);
    close(f.bodies[0].fx, -0.8876428713688156, "f1x");
    close(f.bodies[0].fy, 0.26049623760656515, "f1y");
    assert_eq!(f.bodies[0].tz, 0.0);
    close(f.pe, 0.0013385197209385428, "pe");
}

#[test]
fn e5_face_to_face_scaled_by_ja() {
    let s = scene(
        r#"{"c_n":0.5,"c_t":0.2,"mu":0.1,"delta_ua":0.2,"cutoff":0.05,"k_n":100,"k_na":1}"#,
        &[
            square((0.0, 0.0), 0.0, (0.1, 0.0), 0.0),
            square((0.5, 2.18), 0.001, (0.0, -0.1), 0.05 / IZZ_SQUARE),
        ],
    );
    let f = forces_of(&s);
    close(f.bodies[0].fx, -0.002664131156892834, "f1x");
    close(f.bodies[0].fy, -15.314587689764183, "f1y");
    close(f.bodies[0].tz, -3.3593193387570546, "t1");
    close(f.bodies[1].tz, -4.2939651242714785, "t2");
    close(f.pe, 0.03903759584657688, "pe");
}

#[test]
fn e6_rod_tip_vertex_and_edge() {
    let izz_rod = 0.5 * 1.6f64.powi(2) / 12.0;
    let rod = format!(
        r#"{{"center":[0.2,1.15],"theta":0.05,"vertices":[[-0.8,0],[0.8,0]],"rounded_radius":0.1,"mass":0.5,"velocity":[0.2,-0.1],"omega":{}}}"#,
        0.1 / izz_rod
    );
    let s = scene(
        r#"{"c_n":0.5,"c_t":0.5,"mu":0.2,"delta_ua":1,"cutoff":0.1,"k_n":100,"k_na":1}"#,
        &[square((0.0, 0.0), 0.0, (0.0, 0.0), 0.0), rod],
    );
    let f = forces_of(&s);
    close(f.bodies[1].fx, -0.25540080337725024, "f2x");
    close(f.bodies[1].fy, 11.885092816879423, "f2y");
    close(f.bodies[1].tz, -8.25164100903316, "t2");
    close(f.pe, 0.40806514778339675, "pe");
}

#[test]
fn e7_kernel_uses_the_geometric_rule_not_the_neighbour_cutoff() {
    // Two 45°-rotated squares of diameter 1 at r = 3.2 overlap by 0.63: LAMMPS with a small
    // skin misses the pair; the kernel (like LAMMPS with skin 2.0) gives about −125.08
    // (the note does not give k_n, k_na: 100 and 1 reproduce its number; the vertex pair is
    // found twice, so the force is doubled).
    let q = std::f64::consts::FRAC_PI_4;
    let sq = |x: f64| {
        format!(
            r#"{{"center":[{x},0],"theta":{q},"vertices":{SQUARE},"rounded_radius":0.5,"mass":1}}"#
        )
    };
    let s = scene(
        r#"{"c_n":0,"c_t":0,"mu":0,"delta_ua":1,"cutoff":0.3,"k_n":100,"k_na":1}"#,
        &[sq(0.0), sq(3.2)],
    );
    let f = forces_of(&s);
    assert!(
        (f.bodies[0].fx + 125.085).abs() < 1e-3,
        "{}",
        f.bodies[0].fx
    );
}
