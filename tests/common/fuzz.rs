//! Shared machinery of the CLI fuzz tests (`tests/fuzz_scene.rs`, `tests/fuzz_run.rs`): a
//! JSON tree that can hold what `serde_json::Value` cannot (duplicate keys, number text such as
//! `1e400` or `-0.0`), mutations of it, and the CLI run as a child process with a per-case
//! timeout. Needs `fuzz_loop` (`tests/common/fuzz_loop.rs`) as a sibling module of the test.
#![allow(dead_code)]

use std::io::Read;
use std::path::PathBuf;
use std::process::{Command, Stdio};
use std::sync::atomic::Ordering;
use std::time::{Duration, Instant};

use proptest::prelude::*;
use proptest::sample::Index;
use serde_json::Value;

use crate::fuzz_loop::{ACCEPTED, CASE_LIMIT, REFUSED};

// ---------------------------------------------------------------------------------------------
// A JSON tree with raw number text and possibly duplicate keys.

/// A JSON value as text is written: numbers keep their text, objects their member order and
/// any duplicate keys.
#[derive(Debug, Clone, PartialEq)]
pub enum J {
    /// `null`.
    Null,
    /// `true` / `false`.
    Bool(bool),
    /// A number (or anything else) written as this raw text.
    Num(String),
    /// A string.
    Str(String),
    /// An array.
    Arr(Vec<J>),
    /// An object, members in order (keys may repeat).
    Obj(Vec<(String, J)>),
}

impl J {
    /// From a parsed value (numbers in their round-trip text).
    pub fn from_value(v: &Value) -> J {
        match v {
            Value::Null => J::Null,
            Value::Bool(b) => J::Bool(*b),
            Value::Number(n) => J::Num(n.to_string()),
            Value::String(s) => J::Str(s.clone()),
            Value::Array(a) => J::Arr(a.iter().map(J::from_value).collect()),
            Value::Object(o) => J::Obj(
                o.iter()
                    .map(|(k, v)| (k.clone(), J::from_value(v)))
                    .collect(),
            ),
        }
    }

    /// The JSON text.
    pub fn text(&self) -> String {
        let mut s = String::new();
        self.write(&mut s);
        s
    }

    fn write(&self, s: &mut String) {
        match self {
            J::Null => s.push_str("null"),
            J::Bool(b) => s.push_str(if *b { "true" } else { "false" }),
            J::Num(t) => s.push_str(t),
            J::Str(t) => s.push_str(&Value::String(t.clone()).to_string()),
            J::Arr(a) => {
                s.push('[');
                for (k, v) in a.iter().enumerate() {
                    if k > 0 {
                        s.push(',');
                    }
                    v.write(s);
                }
                s.push(']');
            }
            J::Obj(o) => {
                s.push('{');
                for (k, (key, v)) in o.iter().enumerate() {
                    if k > 0 {
                        s.push(',');
                    }
                    s.push_str(&Value::String(key.clone()).to_string());
                    s.push(':');
                    v.write(s);
                }
                s.push('}');
            }
        }
    }

    /// The member `key` of an object.
    pub fn get_mut(&mut self, key: &str) -> Option<&mut J> {
        match self {
            J::Obj(o) => o.iter_mut().find(|(k, _)| k == key).map(|(_, v)| v),
            _ => None,
        }
    }

    /// Paths (child indices) of every node, preorder, with the key that leads to it (the
    /// member key, or "" for array elements and the root).
    fn paths(&self) -> Vec<Node> {
        let mut out = vec![];
        fn walk(j: &J, path: &mut Vec<usize>, key: &str, out: &mut Vec<Node>) {
            out.push((path.clone(), key.to_string(), NodeKind::of(j)));
            match j {
                J::Arr(a) => {
                    for (k, v) in a.iter().enumerate() {
                        path.push(k);
                        walk(v, path, "", out);
                        path.pop();
                    }
                }
                J::Obj(o) => {
                    for (k, (key, v)) in o.iter().enumerate() {
                        path.push(k);
                        walk(v, path, key, out);
                        path.pop();
                    }
                }
                _ => {}
            }
        }
        walk(self, &mut vec![], "", &mut out);
        out
    }

    fn at_mut(&mut self, path: &[usize]) -> &mut J {
        let mut j = self;
        for &k in path {
            j = match j {
                J::Arr(a) => &mut a[k],
                J::Obj(o) => &mut o[k].1,
                _ => unreachable!("paths lead through containers"),
            };
        }
        j
    }
}

/// A node of a tree: its path (child indices), the key that leads to it, its kind.
type Node = (Vec<usize>, String, NodeKind);

#[derive(Debug, Clone, Copy, PartialEq)]
enum NodeKind {
    Scalar,
    Number,
    Array,
    Object,
}

impl NodeKind {
    fn of(j: &J) -> Self {
        match j {
            J::Num(_) => NodeKind::Number,
            J::Arr(_) => NodeKind::Array,
            J::Obj(_) => NodeKind::Object,
            _ => NodeKind::Scalar,
        }
    }
}

// ---------------------------------------------------------------------------------------------
// Mutations.

/// A number as text: special values, random ones, or a change of the number it replaces.
#[derive(Debug, Clone)]
pub enum NumText {
    /// This text.
    Text(&'static str),
    /// A finite float in round-trip text.
    Float(f64),
    /// An integer.
    Int(i64),
    /// The old number times this factor.
    Scale(f64),
    /// The old number negated.
    Negate,
    /// The old number as an integer (1.7 → 1).
    Truncated,
}

const SPECIAL_NUMBERS: &[&str] = &[
    "0",
    "-0.0",
    "0.0",
    "1",
    "-1",
    "2",
    "1e308",
    "-1e308",
    "1.7976931348623157e308",
    "-1.7976931348623157e308",
    "1e-308",
    "5e-324",
    "-5e-324",
    "2.2250738585072014e-308",
    "1e400",
    "-1e400",
    "1e-400",
    "18446744073709551615",
    "18446744073709551616",
    "-9223372036854775808",
    "9223372036854775807",
    "4294967295",
    "4294967296",
    "2.5",
    "0.5",
    "1e-12",
    "1e12",
    "1e30",
    "1e-30",
    "1e154",
    "3.4e38",
    "3.5e38",
    "1e20",
    "NaN",
    "Infinity",
    "-Infinity",
    "1.",
    ".5",
    "01",
    "1e",
    "+1",
];

/// A number-text strategy.
pub fn num_text() -> impl Strategy<Value = NumText> {
    prop_oneof![
        6 => prop::sample::select(SPECIAL_NUMBERS).prop_map(NumText::Text),
        2 => any::<f64>()
            .prop_filter("finite", |v| v.is_finite())
            .prop_map(NumText::Float),
        2 => (-1e3f64..1e3).prop_map(NumText::Float),
        1 => any::<i64>().prop_map(NumText::Int),
        1 => (-100i64..100).prop_map(NumText::Int),
        2 => prop_oneof![
            Just(0.5),
            Just(2.0),
            Just(1e-6),
            Just(1e6),
            Just(1e100),
            Just(-1.0),
            Just(1.0 + 1e-15)
        ]
        .prop_map(NumText::Scale),
        1 => Just(NumText::Negate),
        1 => Just(NumText::Truncated),
    ]
}

impl NumText {
    fn text(&self, old: Option<&str>) -> String {
        let oldv = old.and_then(|t| t.parse::<f64>().ok()).unwrap_or(1.0);
        let float = |v: f64| {
            if v.is_finite() {
                Value::from(v).to_string()
            } else {
                // Out of the f64 range: the text a program would write for it.
                if v > 0.0 { "1e999" } else { "-1e999" }.to_string()
            }
        };
        match self {
            NumText::Text(t) => t.to_string(),
            NumText::Float(v) => float(*v),
            NumText::Int(i) => i.to_string(),
            NumText::Scale(f) => float(oldv * f),
            NumText::Negate => match old {
                Some(t) if t.starts_with('-') => t[1..].to_string(),
                Some(t) => format!("-{t}"),
                None => "-1".into(),
            },
            NumText::Truncated => {
                let t = oldv.trunc();
                if t.abs() < 9.2e18 {
                    (t as i64).to_string()
                } else {
                    float(t)
                }
            }
        }
    }
}

/// A value to put in place of a node or under a new key.
#[derive(Debug, Clone)]
pub enum Gen {
    /// `null`.
    Null,
    /// A boolean.
    Bool(bool),
    /// A string.
    Str(&'static str),
    /// A number.
    Num(NumText),
    /// `[]`.
    EmptyArr,
    /// `{}`.
    EmptyObj,
    /// `[x, y]`.
    Vec2(NumText, NumText),
    /// A vertex list of n points (from these numbers, cycled).
    Vertices(Vec<(NumText, NumText)>),
    /// `{"k_t": x}` or `{}`.
    History(Option<NumText>),
    /// A box.
    Box(NumText, NumText, NumText, NumText, bool, bool),
    /// A pair_coeff entry.
    PairCoeff(i64, i64, NumText, NumText, Option<NumText>),
    /// A body: a disk or a square of this size at this centre.
    Body(bool, NumText, NumText, NumText),
}

const STRINGS: &[&str] = &[
    "fraige",
    "lammps-2025",
    "lammps-develop",
    "LAMMPS-2025",
    "",
    "x",
    "1.0",
    "null",
    "\u{0}",
    "é",
];

/// Keys a scene knows (and a few it does not).
pub const KEYS: &[&str] = &[
    "model",
    "params",
    "c_n",
    "c_t",
    "mu",
    "delta_ua",
    "cutoff",
    "k_n",
    "k_na",
    "pair_coeff",
    "types",
    "k_t",
    "gravity",
    "history",
    "box",
    "lo",
    "hi",
    "periodic",
    "bodies",
    "center",
    "theta",
    "vertices",
    "rounded_radius",
    "mass",
    "velocity",
    "omega",
    "izz",
    "type",
    "fixed",
    "steps",
    "dt",
    "snapshot_every",
    "bogus",
    "Model",
    "",
];

/// A value strategy.
pub fn gen() -> impl Strategy<Value = Gen> {
    let n = num_text;
    prop_oneof![
        1 => Just(Gen::Null),
        1 => any::<bool>().prop_map(Gen::Bool),
        1 => prop::sample::select(STRINGS).prop_map(Gen::Str),
        4 => n().prop_map(Gen::Num),
        1 => Just(Gen::EmptyArr),
        1 => Just(Gen::EmptyObj),
        2 => (n(), n()).prop_map(|(a, b)| Gen::Vec2(a, b)),
        2 => prop::collection::vec((n(), n()), 0..7).prop_map(Gen::Vertices),
        1 => prop::option::of(n()).prop_map(Gen::History),
        2 => (n(), n(), n(), n(), any::<bool>(), any::<bool>())
            .prop_map(|(a, b, c, d, p, q)| Gen::Box(a, b, c, d, p, q)),
        2 => (-2i64..6, -2i64..6, n(), n(), prop::option::of(n()))
            .prop_map(|(i, j, a, b, c)| Gen::PairCoeff(i, j, a, b, c)),
        1 => (any::<bool>(), n(), n(), n()).prop_map(|(d, x, y, s)| Gen::Body(d, x, y, s)),
    ]
}

impl Gen {
    /// The tree of this value.
    pub fn tree(&self) -> J {
        let num = |t: &NumText| J::Num(t.text(None));
        let obj =
            |m: Vec<(&str, J)>| J::Obj(m.into_iter().map(|(k, v)| (k.to_string(), v)).collect());
        match self {
            Gen::Null => J::Null,
            Gen::Bool(b) => J::Bool(*b),
            Gen::Str(s) => J::Str(s.to_string()),
            Gen::Num(t) => num(t),
            Gen::EmptyArr => J::Arr(vec![]),
            Gen::EmptyObj => J::Obj(vec![]),
            Gen::Vec2(a, b) => J::Arr(vec![num(a), num(b)]),
            Gen::Vertices(v) => J::Arr(
                v.iter()
                    .map(|(a, b)| J::Arr(vec![num(a), num(b)]))
                    .collect(),
            ),
            Gen::History(k) => obj(k.iter().map(|k| ("k_t", num(k))).collect()),
            Gen::Box(a, b, c, d, p, q) => obj(vec![
                ("lo", J::Arr(vec![num(a), num(b)])),
                ("hi", J::Arr(vec![num(c), num(d)])),
                ("periodic", J::Arr(vec![J::Bool(*p), J::Bool(*q)])),
            ]),
            Gen::PairCoeff(i, j, a, b, c) => {
                let mut m = vec![
                    (
                        "types",
                        J::Arr(vec![J::Num(i.to_string()), J::Num(j.to_string())]),
                    ),
                    ("k_n", num(a)),
                    ("k_na", num(b)),
                ];
                if let Some(c) = c {
                    m.push(("k_t", num(c)));
                }
                obj(m)
            }
            Gen::Body(disk, x, y, s) => {
                let size = s.text(Some("0.5"));
                let verts = if *disk {
                    J::Arr(vec![J::Arr(vec![J::Num("0".into()), J::Num("0".into())])])
                } else {
                    let neg = if let Some(rest) = size.strip_prefix('-') {
                        rest.to_string()
                    } else {
                        format!("-{size}")
                    };
                    J::Arr(
                        [(&neg, &neg), (&size, &neg), (&size, &size), (&neg, &size)]
                            .iter()
                            .map(|(a, b)| {
                                J::Arr(vec![J::Num(a.to_string()), J::Num(b.to_string())])
                            })
                            .collect(),
                    )
                };
                obj(vec![
                    ("center", J::Arr(vec![num(x), num(y)])),
                    ("vertices", verts),
                    ("rounded_radius", J::Num("0.1".into())),
                    ("mass", J::Num("1".into())),
                ])
            }
        }
    }
}

/// One mutation of a document.
#[derive(Debug, Clone)]
pub enum Mutation {
    /// A number replaced.
    SetNum(Index, NumText),
    /// Any node replaced.
    Replace(Index, Gen),
    /// An object member or array element removed.
    Delete(Index),
    /// A member added to an object.
    AddKey(Index, &'static str, Gen),
    /// An array element duplicated in place.
    DupElement(Index),
    /// An object member written twice (a duplicate key).
    DupKey(Index),
    /// Two array elements swapped.
    Swap(Index, Index),
}

/// A textual mutation, applied to the final text.
#[derive(Debug, Clone)]
pub enum TextMutation {
    /// Cut after this fraction (in 1/65536) of the text.
    Truncate(u16),
    /// Insert this at this fraction of the text.
    Insert(u16, &'static str),
    /// Remove the byte at this fraction.
    RemoveByte(u16),
}

/// A mutation strategy (weights favour numbers: most interesting inputs are numeric).
pub fn mutation() -> impl Strategy<Value = Mutation> {
    prop_oneof![
        8 => (any::<Index>(), num_text()).prop_map(|(i, n)| Mutation::SetNum(i, n)),
        3 => (any::<Index>(), gen()).prop_map(|(i, g)| Mutation::Replace(i, g)),
        3 => any::<Index>().prop_map(Mutation::Delete),
        3 => (any::<Index>(), prop::sample::select(KEYS), gen())
            .prop_map(|(i, k, g)| Mutation::AddKey(i, k, g)),
        2 => any::<Index>().prop_map(Mutation::DupElement),
        1 => any::<Index>().prop_map(Mutation::DupKey),
        1 => (any::<Index>(), any::<Index>()).prop_map(|(a, b)| Mutation::Swap(a, b)),
    ]
}

/// A textual mutation strategy.
pub fn text_mutation() -> impl Strategy<Value = TextMutation> {
    prop_oneof![
        any::<u16>().prop_map(TextMutation::Truncate),
        (
            any::<u16>(),
            prop::sample::select(&[",", "{", "}", "[", "]", "\"", ":", "0", "-", "e", "\\", " ", "\u{feff}", "//"][..])
        )
            .prop_map(|(p, s)| TextMutation::Insert(p, s)),
        any::<u16>().prop_map(TextMutation::RemoveByte),
    ]
}

impl Mutation {
    /// Applies the mutation to `doc`; `protect` names root keys whose members are left alone
    /// (for example `steps`, so that a run stays short).
    pub fn apply(&self, doc: &mut J, protect: &[&str]) {
        let all = doc.paths();
        let protected = |p: &Vec<usize>| {
            if let (Some(&first), J::Obj(o)) = (p.first(), &*doc) {
                protect.contains(&o[first].0.as_str())
            } else {
                false
            }
        };
        let pick = |i: &Index, pred: &dyn Fn(&Node) -> bool| {
            let c: Vec<_> = all.iter().filter(|n| pred(n) && !protected(&n.0)).collect();
            (!c.is_empty()).then(|| c[i.index(c.len())].0.clone())
        };
        match self {
            Mutation::SetNum(i, n) => {
                if let Some(p) = pick(i, &|n| n.2 == NodeKind::Number) {
                    let node = doc.at_mut(&p);
                    let old = if let J::Num(t) = node {
                        Some(t.clone())
                    } else {
                        None
                    };
                    *node = J::Num(n.text(old.as_deref()));
                }
            }
            Mutation::Replace(i, g) => {
                if let Some(p) = pick(i, &|n| !n.0.is_empty()) {
                    *doc.at_mut(&p) = g.tree();
                }
            }
            Mutation::Delete(i) => {
                if let Some(p) = pick(i, &|n| !n.0.is_empty()) {
                    let (last, parent) = p.split_last().unwrap();
                    match doc.at_mut(parent) {
                        J::Arr(a) => {
                            a.remove(*last);
                        }
                        J::Obj(o) => {
                            o.remove(*last);
                        }
                        _ => {}
                    }
                }
            }
            Mutation::AddKey(i, key, g) => {
                if let Some(p) = pick(i, &|n| n.2 == NodeKind::Object) {
                    if let J::Obj(o) = doc.at_mut(&p) {
                        o.push((key.to_string(), g.tree()));
                    }
                }
            }
            Mutation::DupElement(i) => {
                if let Some(p) = pick(i, &|n| n.2 == NodeKind::Array) {
                    if let J::Arr(a) = doc.at_mut(&p) {
                        if !a.is_empty() && a.len() < 64 {
                            let k = i.index(a.len());
                            let v = a[k].clone();
                            a.insert(k, v);
                        }
                    }
                }
            }
            Mutation::DupKey(i) => {
                if let Some(p) = pick(i, &|n| n.2 == NodeKind::Object) {
                    if let J::Obj(o) = doc.at_mut(&p) {
                        if !o.is_empty() {
                            let k = i.index(o.len());
                            let m = o[k].clone();
                            o.push(m);
                        }
                    }
                }
            }
            Mutation::Swap(a, b) => {
                if let Some(p) = pick(a, &|n| n.2 == NodeKind::Array) {
                    if let J::Arr(v) = doc.at_mut(&p) {
                        if v.len() >= 2 {
                            let (x, y) = (a.index(v.len()), b.index(v.len()));
                            v.swap(x, y);
                        }
                    }
                }
            }
        }
    }
}

impl TextMutation {
    /// Applies the mutation to the text (on character boundaries).
    pub fn apply(&self, text: &mut String) {
        let at = |f: u16, len: usize| -> usize {
            let mut p = (f as usize * len) / 65536;
            while p > 0 && !text.is_char_boundary(p) {
                p -= 1;
            }
            p
        };
        match self {
            TextMutation::Truncate(f) => {
                let p = at(*f, text.len());
                text.truncate(p);
            }
            TextMutation::Insert(f, s) => {
                let p = at(*f, text.len());
                text.insert_str(p, s);
            }
            TextMutation::RemoveByte(f) => {
                if !text.is_empty() {
                    let p = at(*f, text.len() - 1);
                    text.remove(p);
                }
            }
        }
    }
}

// ---------------------------------------------------------------------------------------------
// The CLI as a child process.

/// What a CLI run gave.
#[derive(Debug)]
pub struct Outcome {
    /// Exit code (`None`: killed by a signal).
    pub code: Option<i32>,
    /// Standard output.
    pub stdout: String,
    /// Standard error.
    pub stderr: String,
    /// Wall time.
    pub elapsed: Duration,
}

/// A scratch directory of this test process.
pub fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("rapier-dem-{name}-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// Runs `rapier-dem VERB FILE ARGS...` with `text` as the file's content (in `dir`), killing
/// it after [`CASE_LIMIT`]: `Err` on a hang.
pub fn run_cli(
    dir: &std::path::Path,
    verb: &str,
    text: &str,
    args: &[&str],
) -> Result<Outcome, String> {
    let path = dir.join("case.json");
    std::fs::write(&path, text).unwrap();
    let (out_path, err_path) = (dir.join("case.out"), dir.join("case.err"));
    let mut cmd = Command::new(env!("CARGO_BIN_EXE_rapier-dem"));
    cmd.arg(verb).arg(&path).args(args);
    let t0 = Instant::now();
    let mut child = cmd
        .stdin(Stdio::null())
        .stdout(Stdio::from(std::fs::File::create(&out_path).unwrap()))
        .stderr(Stdio::from(std::fs::File::create(&err_path).unwrap()))
        .spawn()
        .unwrap();
    let mut nap = Duration::from_micros(100);
    let status = loop {
        if let Some(s) = child.try_wait().unwrap() {
            break s;
        }
        if t0.elapsed() > CASE_LIMIT {
            let _ = child.kill();
            let _ = child.wait();
            return Err(format!(
                "rapier-dem {verb} FILE {args:?} did not finish in {CASE_LIMIT:?} (hang)"
            ));
        }
        std::thread::sleep(nap);
        nap = (nap * 2).min(Duration::from_millis(5));
    };
    let elapsed = t0.elapsed();
    let read = |p: &PathBuf| {
        let mut s = String::new();
        let mut bytes = vec![];
        std::fs::File::open(p)
            .unwrap()
            .read_to_end(&mut bytes)
            .unwrap();
        s.push_str(&String::from_utf8_lossy(&bytes));
        s
    };
    Ok(Outcome {
        code: status.code(),
        stdout: read(&out_path),
        stderr: read(&err_path),
        elapsed,
    })
}

/// Every number of `v` is finite, and no `null` (NaN serialises as `null`).
pub fn all_finite(v: &Value) -> bool {
    match v {
        Value::Number(n) => n.as_f64().is_some_and(f64::is_finite),
        Value::Array(a) => a.iter().all(all_finite),
        Value::Object(o) => o.values().all(all_finite),
        Value::Null => false,
        _ => true,
    }
}

/// The CLI's contract on any input: exit 0 with one JSON object of finite numbers on stdout
/// (returned), or exit 2 with one `rapier-dem: error:` message on stderr (`None`); never a
/// panic (101), a signal or another code.
pub fn check_contract(o: &Outcome) -> Result<Option<Value>, String> {
    let tail = |s: &str| s.chars().take(2000).collect::<String>();
    match o.code {
        Some(0) => {
            if o.stdout.contains("NaN") || o.stdout.contains("inf") {
                return Err(format!(
                    "exit 0 with NaN/inf on stdout: {}",
                    tail(&o.stdout)
                ));
            }
            let v: Value = serde_json::from_str(o.stdout.trim()).map_err(|e| {
                format!(
                    "exit 0, stdout is not one JSON document ({e}): {}",
                    tail(&o.stdout)
                )
            })?;
            if !v.is_object() {
                return Err(format!(
                    "exit 0, stdout is not a JSON object: {}",
                    tail(&o.stdout)
                ));
            }
            if !all_finite(&v) {
                return Err(format!(
                    "exit 0 with a non-finite number or null: {}",
                    tail(&o.stdout)
                ));
            }
            if o.stderr.contains("panicked") {
                return Err(format!("exit 0 but a panic on stderr: {}", tail(&o.stderr)));
            }
            ACCEPTED.fetch_add(1, Ordering::Relaxed);
            Ok(Some(v))
        }
        Some(2) => {
            let msg = o.stderr.trim();
            if !msg.starts_with("rapier-dem: error:") && !msg.contains("\nrapier-dem: error:") {
                return Err(format!(
                    "exit 2 without an error message on stderr: {}",
                    tail(&o.stderr)
                ));
            }
            if msg.contains("panicked") {
                return Err(format!("exit 2 after a panic: {}", tail(&o.stderr)));
            }
            if !o.stdout.trim().is_empty() {
                return Err(format!("exit 2 with output on stdout: {}", tail(&o.stdout)));
            }
            REFUSED.fetch_add(1, Ordering::Relaxed);
            Ok(None)
        }
        other => Err(format!(
            "exit {other:?} (panic or signal); stderr: {}",
            tail(&o.stderr)
        )),
    }
}
