//! Fuzzing of scene parsing and `rapier-dem forces` on mutated scene JSON (stable toolchain,
//! proptest generators, a time budget).
//!
//! Each case takes a valid scene (the LAMMPS 2025, periodic and develop fixtures, the
//! in.squares benchmark scene), applies up to six mutations of its tree (numbers replaced by
//! special values — 0, −0.0, ±1e308, 5e-324, 1e400, huge integers, NaN-ish text —, scaled,
//! negated or truncated to integers; nodes replaced by other types; members deleted, added or
//! written twice; array elements duplicated or swapped) and sometimes one textual mutation
//! (truncation, a stray character), then runs the CLI binary on it as a child process killed
//! after a per-case timeout. Invariants: exit 0 with one JSON object of finite numbers (and one
//! force per body), or exit 2 with one error line on stderr; never a panic, a signal or a hang.
//!
//! `RAPIER_DEM_FUZZ_SECONDS` sets the budget (default a few seconds), `RAPIER_DEM_FUZZ_SEED` the
//! seed (fixed by default, `clock` explores); a failure prints the minimal input (shrunk by proptest) and writes it under
//! `target/fuzz-failures/`.

#[path = "common/fuzz.rs"]
mod fuzz;
#[path = "common/fuzz_loop.rs"]
mod fuzz_loop;

use std::path::PathBuf;
use std::sync::OnceLock;

use fuzz::{check_contract, mutation, run_cli, scratch, text_mutation, Mutation, TextMutation, J};
use proptest::prelude::*;
use proptest::sample::Index;
use proptest::test_runner::TestCaseError;
use serde_json::Value;

/// The valid scenes mutations start from.
fn bases() -> &'static [J] {
    static BASES: OnceLock<Vec<J>> = OnceLock::new();
    BASES.get_or_init(|| {
        let root = PathBuf::from(env!("CARGO_MANIFEST_DIR"));
        let mut out = vec![];
        for rel in [
            "tests/fixtures/lammps-2025/two_body.json",
            "tests/fixtures/lammps-2025/worked_examples.json",
            "tests/fixtures/lammps-2025/many_body.json",
            "tests/fixtures/lammps-2025-periodic/few_body.json",
            "tests/fixtures/lammps-2025-periodic/many_body.json",
            "tests/fixtures/lammps-develop/two_body.json",
            "tests/fixtures/lammps-develop/many_body.json",
        ] {
            let text = std::fs::read_to_string(root.join(rel)).unwrap();
            let cases: Vec<Value> = serde_json::from_str(&text).unwrap();
            for c in cases {
                let mut scene = c["scene"].clone();
                // The develop scenes with history and per-type k_t: keep both kinds.
                if rel.contains("develop") && out.len() % 2 == 0 {
                    scene["history"] = serde_json::json!({});
                }
                out.push(J::from_value(&scene));
            }
        }
        let squares = std::fs::read_to_string(root.join("benches/scenes/squares_32.json")).unwrap();
        out.push(J::from_value(&serde_json::from_str(&squares).unwrap()));
        out
    })
}

/// One case: a base scene, tree mutations, maybe a textual one.
#[derive(Debug, Clone)]
struct Case {
    base: Index,
    mutations: Vec<Mutation>,
    text: Option<TextMutation>,
}

impl Case {
    fn text(&self) -> String {
        let b = bases();
        let mut doc = b[self.base.index(b.len())].clone();
        for m in &self.mutations {
            m.apply(&mut doc, &[]);
        }
        let mut text = doc.text();
        if let Some(t) = &self.text {
            t.apply(&mut text);
        }
        text
    }
}

fn case() -> impl Strategy<Value = Case> {
    (
        any::<Index>(),
        prop_oneof![1 => prop::collection::vec(mutation(), 0..2), 1 => prop::collection::vec(mutation(), 2..7)],
        prop::option::weighted(0.1, text_mutation()),
    )
        .prop_map(|(base, mutations, text)| Case {
            base,
            mutations,
            text,
        })
}

/// Forces of a mutated scene: exit 0 with finite forces, one per body, or exit 2.
fn check(dir: &std::path::Path, case: Case) -> Result<(), TestCaseError> {
    let text = case.text();
    let o = run_cli(dir, "forces", &text, &[]).map_err(TestCaseError::fail)?;
    let out = check_contract(&o).map_err(TestCaseError::fail)?;
    if let Some(v) = out {
        // Accepted: the document is a scene; one force per body.
        let scene: Value = serde_json::from_str(&text)
            .map_err(|e| TestCaseError::fail(format!("accepted, but not JSON: {e}")))?;
        let n = scene["bodies"].as_array().map_or(0, |b| b.len());
        let m = v["bodies"].as_array().map_or(usize::MAX, |b| b.len());
        if n != m || !v["pe"].is_number() {
            return Err(TestCaseError::fail(format!(
                "accepted with {m} forces for {n} bodies (or no pe): {}",
                o.stdout.chars().take(500).collect::<String>()
            )));
        }
    }
    Ok(())
}

#[test]
fn fuzz_forces_on_mutated_scenes() {
    let dir = scratch("fuzz-scene");
    let n = fuzz_loop::fuzz("fuzz_scene", case(), 64, |c| c.text(), |c| check(&dir, c));
    let _ = std::fs::remove_dir_all(&dir);
    assert!(n > 0);
}
