//! Scenarios: the built-ins and TOML scenario files with `extends`, validated on load.
//!
//! A file is read in three steps: (1) every key of the file is checked against the key table
//! ([`crate::keys`]): unknown keys and wrong types are errors naming the file, line and key;
//! (2) the file's values are laid over the scenario it extends (tables key by key; a list,
//! `[[phase]]` or `[[rig]]`, replaces the whole list, and keys missing in a list entry take the
//! defaults of `qftr scenarios --keys`); (3) the result is checked: every value in its range,
//! then the checks that involve several keys (a crowd that cannot fit the hall, a laser with
//! more beams than memory allows, `min_range_m >= max_range_m`, ...), and last the simulator's
//! and perception's own `check`s, their field names mapped back to the file's lines.
//!
//! A file without `name` is named after itself (`corridor-2.toml` => `corridor-2`); other
//! keys it does not set come from the scenario it extends (default `paper-hall`).

use std::collections::BTreeSet;
use std::ops::Range;
use std::path::{Path, PathBuf};

use qftr_core::perception::PerceptionParams;
use qftr_sim::config::{
    CrowdConfig, HallConfig, LaserConfig, PhaseConfig, RigLaserConfig, SimConfig,
};
use serde::{Deserialize, Serialize};
use toml::de::{DeTable, DeValue};

use crate::error::{Location, ScenarioError};
use crate::keys::{self, KeyDoc, KeyKind};

/// A complete, validated scenario: the world, the detector's front end and how the data set is
/// sampled.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Scenario {
    /// Name (a built-in's, or the file's `name`).
    pub name: String,
    /// One line on what it is for.
    pub description: String,
    /// Default seed (`--seed` overrides it).
    pub seed: u64,
    /// The simulated world.
    pub sim: SimConfig,
    /// The perception front end (grid, `P_new`, segmentation).
    pub perception: PerceptionParams,
    /// How patterns are sampled and labelled.
    pub dataset: DatasetConfig,
}

/// How the data set is drawn from a run (paper-notes.md, "Data sets").
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct DatasetConfig {
    /// Scans (frames) between sampled scans: every frame updates the grid, only frames
    /// `0, k, 2k, ...` give patterns. Chosen for `paper-hall` so that the moving examples land
    /// near the paper's 623 + 609.
    pub sample_every: usize,
    /// A pattern is a moving object when most of its beams hit legs of people whose body speed
    /// is above this, m/s (paper-notes.md: 0.1).
    pub moving_speed_mps: f64,
}

impl Default for DatasetConfig {
    fn default() -> Self {
        Self {
            sample_every: PAPER_HALL_SAMPLE_EVERY,
            moving_speed_mps: 0.1,
        }
    }
}

/// `sample_every` of `paper-hall`, calibrated so that its moving examples land near 1232 (seeds
/// 1-3 with people who no longer stall: 1159, 1151, 1181; every 5th scan gave 1414, 1396, 1424).
pub const PAPER_HALL_SAMPLE_EVERY: usize = 6;

/// The names of the built-in scenarios.
pub const BUILTIN_NAMES: [&str; 11] = [
    "paper-hall",
    "empty-hall",
    "corridor",
    "dense-crowd",
    "quick",
    "wheelchair",
    "office-floor",
    "hospital-ward",
    "atrium",
    "station-concourse",
    "mix",
];

/// The built-in `wheelchair` (the shared recording's robot, calibrated with `qftr realism`).
const WHEELCHAIR_TOML: &str = include_str!("builtin/wheelchair.toml");

fn phase(duration_s: f64, robot_speed_mps: f64) -> PhaseConfig {
    PhaseConfig {
        duration_s,
        robot_speed_mps,
        ..PhaseConfig::default()
    }
}

/// A built-in scenario by name.
pub fn builtin(name: &str) -> Option<Scenario> {
    let paper = Scenario {
        name: "paper-hall".into(),
        description: "the paper's experiment (Sec. V): a hall, up to 10 people in groups of up to 6; robot still 45 s, then 0.21 m/s for 22 s".into(),
        seed: 1,
        sim: SimConfig::default(),
        perception: PerceptionParams::default(),
        dataset: DatasetConfig::default(),
    };
    let s = match name {
        "paper-hall" => paper,
        "empty-hall" => Scenario {
            name: name.into(),
            description: "paper-hall with nobody in it: every pattern is static (false-positive check)".into(),
            sim: SimConfig {
                crowd: CrowdConfig { people: 0, standing: 0, ..CrowdConfig::default() },
                phase: vec![phase(20.0, 0.0), phase(15.0, 0.21)],
                ..SimConfig::default()
            },
            ..paper
        },
        "corridor" => Scenario {
            name: name.into(),
            description: "a 30 m x 3 m hospital corridor with door frames, pilasters, radiators, wall cabinets and fire extinguishers along its walls, 14 people in groups of up to 4; robot still 20 s, then 0.4 m/s for 30 s".into(),
            sim: SimConfig {
                hall: HallConfig { length_m: 30.0, width_m: 3.0, opening_m: 2.5, clutter_per_100m2: 0.0, wall_features_per_10m: 3.0, ..HallConfig::default() },
                crowd: CrowdConfig { people: 14, max_group_size: 4, ..CrowdConfig::default() },
                phase: vec![phase(20.0, 0.0), phase(30.0, 0.4)],
                ..SimConfig::default()
            },
            ..paper
        },
        "dense-crowd" => Scenario {
            name: name.into(),
            description: "paper-hall with 30 walking people and 4 standing: legs occlude legs".into(),
            sim: SimConfig {
                crowd: CrowdConfig { people: 30, standing: 4, ..CrowdConfig::default() },
                phase: vec![phase(30.0, 0.0), phase(20.0, 0.21)],
                ..SimConfig::default()
            },
            dataset: DatasetConfig { sample_every: 8, ..DatasetConfig::default() },
            ..paper
        },
        "quick" => Scenario {
            name: name.into(),
            description: "a small hall and a few seconds: for tests and `qftr paper --quick`".into(),
            sim: SimConfig {
                hall: HallConfig { length_m: 10.0, width_m: 6.0, opening_m: 2.0, clutter_per_100m2: 3.0, ..HallConfig::default() },
                crowd: CrowdConfig { people: 5, max_group_size: 2, ..CrowdConfig::default() },
                phase: vec![phase(5.0, 0.0), phase(3.0, 0.21)],
                ..SimConfig::default()
            },
            dataset: DatasetConfig { sample_every: 2, ..DatasetConfig::default() },
            ..paper
        },
        "wheelchair" => return from_toml_str(WHEELCHAIR_TOML, "builtin wheelchair").ok(),
        _ => return crate::buildings::builtin(name),
    };
    Some(s)
}

/// Every built-in scenario, in [`BUILTIN_NAMES`] order.
pub fn builtins() -> Vec<Scenario> {
    BUILTIN_NAMES.iter().filter_map(|n| builtin(n)).collect()
}

/// A built-in scenario name, or the path of a TOML scenario file.
pub fn resolve(name_or_path: &str) -> Result<Scenario, ScenarioError> {
    if let Some(s) = builtin(name_or_path) {
        return Ok(s);
    }
    let path = Path::new(name_or_path);
    if path.is_file() || name_or_path.ends_with(".toml") {
        return load_file(path);
    }
    Err(ScenarioError::UnknownScenario {
        name: name_or_path.into(),
        known: BUILTIN_NAMES.join(", "),
    })
}

/// Reads and validates a TOML scenario file.
pub fn load_file(path: &Path) -> Result<Scenario, ScenarioError> {
    load_file_chain(path, &mut Vec::new())
}

fn load_file_chain(path: &Path, chain: &mut Vec<PathBuf>) -> Result<Scenario, ScenarioError> {
    let text = std::fs::read_to_string(path).map_err(|source| ScenarioError::Read {
        path: path.to_path_buf(),
        source,
    })?;
    let canon = path.canonicalize().unwrap_or_else(|_| path.to_path_buf());
    chain.push(canon);
    let file = path.display().to_string();
    let base_dir = path.parent().map(Path::to_path_buf).unwrap_or_default();
    let r = from_toml_with(&text, &file, &mut |name, at| {
        if let Some(s) = builtin(name) {
            return Ok(s);
        }
        if name.ends_with(".toml") {
            let p = base_dir.join(name);
            let c = p.canonicalize().unwrap_or_else(|_| p.clone());
            if chain.contains(&c) {
                return Err(ScenarioError::Extends {
                    at: at.clone(),
                    reason: format!("`{name}` extends itself (a cycle of files)"),
                });
            }
            if chain.len() >= 16 {
                return Err(ScenarioError::Extends {
                    at: at.clone(),
                    reason: "more than 16 files extend each other".into(),
                });
            }
            return load_file_chain(&p, chain);
        }
        Err(ScenarioError::Extends {
            at: at.clone(),
            reason: format!(
                "`{name}` is not a built-in scenario ({}) nor a .toml file",
                BUILTIN_NAMES.join(", ")
            ),
        })
    });
    chain.pop();
    r
}

/// Parses a scenario from TOML text (`file` names it in errors); `extends` may name built-ins
/// only.
pub fn from_toml_str(text: &str, file: &str) -> Result<Scenario, ScenarioError> {
    from_toml_with(text, file, &mut |name, at| {
        builtin(name).ok_or_else(|| ScenarioError::Extends {
            at: at.clone(),
            reason: format!(
                "`{name}` is not a built-in scenario ({})",
                BUILTIN_NAMES.join(", ")
            ),
        })
    })
}

/// A segment of a key path.
#[derive(Clone, Debug, PartialEq)]
enum Seg {
    Key(String),
    Index(usize),
}

fn path_string(path: &[Seg]) -> String {
    let mut s = String::new();
    for seg in path {
        match seg {
            Seg::Key(k) => {
                if !s.is_empty() {
                    s.push('.');
                }
                s.push_str(k);
            }
            Seg::Index(i) => s.push_str(&format!("[{i}]")),
        }
    }
    s
}

/// The key-table name of a path: indices become `[]`.
fn schema_name(path: &[Seg]) -> String {
    let mut s = String::new();
    for seg in path {
        match seg {
            Seg::Key(k) => {
                if !s.is_empty() {
                    s.push('.');
                }
                s.push_str(k);
            }
            Seg::Index(_) => s.push_str("[]"),
        }
    }
    s
}

/// Line lookups in the file's text.
struct Source<'a> {
    text: &'a str,
    file: &'a str,
    doc: Option<DeTable<'a>>,
}

impl Source<'_> {
    fn line_of_offset(&self, offset: usize) -> usize {
        self.text.as_bytes()[..offset.min(self.text.len())]
            .iter()
            .filter(|&&b| b == b'\n')
            .count()
            + 1
    }

    /// Span of the key (or array entry) at `path` in the file, if the file has it.
    fn span(&self, path: &[Seg]) -> Option<Range<usize>> {
        let doc = self.doc.as_ref()?;
        let mut table: &DeTable<'_> = doc;
        let mut value: Option<&DeValue<'_>> = None;
        let mut span = None;
        for seg in path {
            match seg {
                Seg::Key(k) => {
                    if let Some(v) = value {
                        table = v.as_table()?;
                    }
                    let (key, v) = table.get_key_value(k.as_str())?;
                    span = Some(key.span());
                    value = Some(v.get_ref());
                }
                Seg::Index(i) => {
                    let arr = value?.as_array()?;
                    let item = arr.get(*i)?;
                    span = Some(item.span());
                    value = Some(item.get_ref());
                }
            }
        }
        span
    }

    /// The location of `path`, or of the first of `also` present in the file, else of the
    /// deepest prefix present; line 0 when the value is inherited.
    fn at(&self, path: &[Seg], also: &[Vec<Seg>]) -> Location {
        let line = std::iter::once(path.to_vec())
            .chain(also.iter().cloned())
            .find_map(|p| self.span(&p))
            .or_else(|| (1..path.len()).rev().find_map(|n| self.span(&path[..n])))
            .map(|s| self.line_of_offset(s.start))
            .unwrap_or(0);
        Location {
            file: self.file.to_string(),
            line,
        }
    }
}

fn key(k: &str) -> Seg {
    Seg::Key(k.into())
}

fn parse_path(p: &str) -> Vec<Seg> {
    let mut out = Vec::new();
    for part in p.split('.') {
        if let Some((name, rest)) = part.split_once('[') {
            out.push(key(name));
            if let Ok(i) = rest.trim_end_matches(']').parse() {
                out.push(Seg::Index(i));
            }
        } else {
            out.push(key(part));
        }
    }
    out
}

fn type_name(v: &toml::Value) -> &'static str {
    match v {
        toml::Value::String(_) => "a string",
        toml::Value::Integer(_) => "an integer",
        toml::Value::Float(_) => "a float",
        toml::Value::Boolean(_) => "a boolean",
        toml::Value::Datetime(_) => "a datetime",
        toml::Value::Array(_) => "an array",
        toml::Value::Table(_) => "a table",
    }
}

/// The sections of a scenario file: tables, and lists of tables.
const TABLES: [&str; 11] = [
    "map",
    "route",
    "building",
    "artefacts",
    "hall",
    "crowd",
    "laser",
    "odometry",
    "physics",
    "perception",
    "dataset",
];
const LISTS: [&str; 4] = ["phase", "rig", "wall", "waypoint"];

fn edit_distance(a: &str, b: &str) -> usize {
    let b: Vec<char> = b.chars().collect();
    let mut prev: Vec<usize> = (0..=b.len()).collect();
    for (i, ca) in a.chars().enumerate() {
        let mut cur = vec![i + 1; b.len() + 1];
        for (j, &cb) in b.iter().enumerate() {
            cur[j + 1] = (prev[j] + usize::from(ca != cb))
                .min(prev[j + 1] + 1)
                .min(cur[j] + 1);
        }
        prev = cur;
    }
    prev[b.len()]
}

fn hint(unknown: &str, known: impl Iterator<Item = String>) -> String {
    let last = unknown.rsplit('.').next().unwrap_or(unknown);
    known
        .map(|k| {
            let kl = k.rsplit('.').next().unwrap_or(&k).to_string();
            (edit_distance(last, &kl), k)
        })
        .filter(|(d, _)| *d <= 2)
        .min()
        .map(|(_, k)| format!(", did you mean `{k}`?"))
        .unwrap_or_default()
}

/// Step 1: every key of the file is known and of the right type.
fn check_structure(
    file: &toml::Table,
    src: &Source<'_>,
    schema: &[KeyDoc],
) -> Result<(), ScenarioError> {
    let names: BTreeSet<&str> = schema.iter().map(|k| k.key.as_str()).collect();
    let kind_of = |name: &str| schema.iter().find(|k| k.key == name).map(|k| k.kind);
    let wrong = |path: &[Seg], expected: &str, v: &toml::Value| ScenarioError::WrongType {
        at: src.at(path, &[]),
        key: path_string(path),
        expected: expected.into(),
        found: type_name(v).into(),
    };
    let unknown = |path: &[Seg], prefix: &str| ScenarioError::UnknownKey {
        at: src.at(path, &[]),
        key: path_string(path),
        hint: hint(
            &path_string(path),
            names
                .iter()
                .filter(|n| prefix.is_empty() || n.starts_with(prefix))
                .map(|n| n.replace("[]", "")),
        ),
    };
    for (k, v) in file {
        let path = vec![key(k)];
        if TABLES.contains(&k.as_str()) {
            let toml::Value::Table(t) = v else {
                return Err(wrong(&path, "a table", v));
            };
            check_table(t, &path, src, &names, &kind_of, &wrong, &unknown)?;
        } else if LISTS.contains(&k.as_str()) {
            let toml::Value::Array(items) = v else {
                return Err(wrong(&path, &format!("an array of tables ([[{k}]])"), v));
            };
            for (i, item) in items.iter().enumerate() {
                let mut p = path.clone();
                p.push(Seg::Index(i));
                let toml::Value::Table(t) = item else {
                    return Err(wrong(&p, "a table", item));
                };
                check_table(t, &p, src, &names, &kind_of, &wrong, &unknown)?;
            }
        } else if let Some(kind) = kind_of(k) {
            check_value(v, kind, &path, src, &wrong)?;
        } else {
            return Err(unknown(&path, ""));
        }
    }
    Ok(())
}

#[allow(clippy::too_many_arguments)]
fn check_table(
    t: &toml::Table,
    path: &[Seg],
    src: &Source<'_>,
    names: &BTreeSet<&str>,
    kind_of: &dyn Fn(&str) -> Option<KeyKind>,
    wrong: &dyn Fn(&[Seg], &str, &toml::Value) -> ScenarioError,
    unknown: &dyn Fn(&[Seg], &str) -> ScenarioError,
) -> Result<(), ScenarioError> {
    for (k, v) in t {
        let mut p = path.to_vec();
        p.push(key(k));
        let name = schema_name(&p);
        if let toml::Value::Table(inner) = v {
            // Nested tables exist only where the key table has keys below them.
            let prefix = format!("{name}.");
            if names.iter().any(|n| n.starts_with(&prefix)) {
                check_table(inner, &p, src, names, kind_of, wrong, unknown)?;
                continue;
            }
        }
        match kind_of(&name) {
            Some(kind) => check_value(v, kind, &p, src, wrong)?,
            None => return Err(unknown(&p, &format!("{}.", schema_name(path)))),
        }
    }
    Ok(())
}

fn check_value(
    v: &toml::Value,
    kind: KeyKind,
    path: &[Seg],
    _src: &Source<'_>,
    wrong: &dyn Fn(&[Seg], &str, &toml::Value) -> ScenarioError,
) -> Result<(), ScenarioError> {
    let ok = match kind {
        KeyKind::Float { .. } | KeyKind::OptFloat { .. } => {
            matches!(v, toml::Value::Float(_) | toml::Value::Integer(_))
        }
        KeyKind::Int { .. } => matches!(v, toml::Value::Integer(_)),
        KeyKind::Bool => matches!(v, toml::Value::Boolean(_)),
        KeyKind::Str { .. } | KeyKind::Enum(_) => matches!(v, toml::Value::String(_)),
        KeyKind::Points => crate::plan_keys::is_points(v),
    };
    if ok {
        Ok(())
    } else {
        Err(wrong(path, kind.expected(), v))
    }
}

/// Integers where floats are expected become floats (so `length_m = 30` reads as 30.0).
fn coerce_floats(t: &mut toml::Table, prefix: &[Seg], schema: &[KeyDoc]) {
    for (k, v) in t.iter_mut() {
        let mut p = prefix.to_vec();
        p.push(key(k));
        match v {
            toml::Value::Table(inner) => coerce_floats(inner, &p, schema),
            toml::Value::Array(items) => {
                for (i, item) in items.iter_mut().enumerate() {
                    if let toml::Value::Table(inner) = item {
                        let mut pi = p.clone();
                        pi.push(Seg::Index(i));
                        coerce_floats(inner, &pi, schema);
                    }
                }
            }
            toml::Value::Integer(i) => {
                let name = schema_name(&p);
                if schema.iter().any(|kd| {
                    kd.key == name
                        && matches!(kd.kind, KeyKind::Float { .. } | KeyKind::OptFloat { .. })
                }) {
                    *v = toml::Value::Float(*i as f64);
                }
            }
            _ => {}
        }
    }
}

/// The scenario as a flat TOML table (the file layout: `[hall]` at the top level).
pub(crate) fn to_table(s: &Scenario) -> Result<toml::Table, String> {
    let mut t = toml::Table::new();
    t.insert("name".into(), toml::Value::String(s.name.clone()));
    t.insert(
        "description".into(),
        toml::Value::String(s.description.clone()),
    );
    let seed = i64::try_from(s.seed)
        .map_err(|_| format!("seed {} does not fit a TOML integer", s.seed))?;
    t.insert("seed".into(), toml::Value::Integer(seed));
    let sim = toml::Table::try_from(&s.sim).map_err(|e| e.to_string())?;
    t.extend(sim);
    t.insert(
        "perception".into(),
        toml::Value::Table(toml::Table::try_from(&s.perception).map_err(|e| e.to_string())?),
    );
    t.insert(
        "dataset".into(),
        toml::Value::Table(toml::Table::try_from(&s.dataset).map_err(|e| e.to_string())?),
    );
    Ok(t)
}

impl Scenario {
    /// The scenario as a TOML scenario file that [`from_toml_str`] reads back to the same
    /// scenario.
    pub fn to_toml(&self) -> String {
        match to_table(self) {
            Ok(t) => toml::to_string_pretty(&t).unwrap_or_default(),
            Err(e) => format!("# cannot write this scenario as TOML: {e}\n"),
        }
    }

    /// Checks every value and the values that go together; `Ok` for every built-in.
    pub fn validate(&self) -> Result<(), ScenarioError> {
        let file = format!("<built-in {}>", self.name);
        let table = to_table(self).map_err(|reason| ScenarioError::OutOfRange {
            at: Location {
                file: file.clone(),
                line: 0,
            },
            key: "seed".into(),
            reason,
        })?;
        let src = Source {
            text: "",
            file: &file,
            doc: None,
        };
        check_ranges(&table, &src, &keys::all_keys())?;
        check_cross(self, &src)
    }
}

/// Every key with its default as TOML text (`paper-hall`'s value; for `[[phase]]` and
/// `[[rig]]` entries, the value a key missing from an entry takes; `None` for an override that
/// inherits from `[laser]`), in `qftr scenarios --keys` order.
pub fn documented_keys() -> Vec<(KeyDoc, Option<String>)> {
    let paper = builtin("paper-hall")
        .and_then(|s| to_table(&s).ok())
        .unwrap_or_default();
    let phase = toml::Table::try_from(PhaseConfig::default()).unwrap_or_default();
    let rig = toml::Table::try_from(RigLaserConfig::default()).unwrap_or_default();
    keys::all_keys()
        .into_iter()
        .map(|k| {
            let v = if let Some(rest) = k.key.strip_prefix("phase[].") {
                phase.get(rest).cloned()
            } else if let Some(rest) = k.key.strip_prefix("rig[].") {
                rig.get(rest).cloned()
            } else if k.key == "extends" {
                Some(toml::Value::String("paper-hall".into()))
            } else {
                let mut cur: Option<&toml::Value> = None;
                let mut table = &paper;
                for part in k.key.split('.') {
                    cur = table.get(part);
                    if let Some(toml::Value::Table(t)) = cur {
                        table = t;
                    }
                }
                cur.cloned()
            };
            let text = v.map(|v| match v {
                // An f32 setting reads best as the f32 it is (0.1, not 0.10000000149011612).
                toml::Value::Float(x) if format!("{}", x as f32).len() < format!("{x}").len() => {
                    format!("{}", x as f32)
                }
                v => v.to_string(),
            });
            (k, text)
        })
        .collect()
}

fn range_error(path: &[Seg], src: &Source<'_>, reason: String) -> ScenarioError {
    ScenarioError::OutOfRange {
        at: src.at(path, &[]),
        key: path_string(path),
        reason,
    }
}

fn fmt_range(min: f64, max: f64, open: bool) -> String {
    format!("{}{min}, {max}]", if open { "(" } else { "[" })
}

/// Step 3a: every value of the resolved scenario in its range.
fn check_ranges(t: &toml::Table, src: &Source<'_>, schema: &[KeyDoc]) -> Result<(), ScenarioError> {
    fn walk(
        t: &toml::Table,
        prefix: &[Seg],
        src: &Source<'_>,
        schema: &[KeyDoc],
    ) -> Result<(), ScenarioError> {
        for (k, v) in t {
            let mut p = prefix.to_vec();
            p.push(key(k));
            match v {
                toml::Value::Table(inner) => walk(inner, &p, src, schema)?,
                toml::Value::Array(items) => {
                    for (i, item) in items.iter().enumerate() {
                        if let toml::Value::Table(inner) = item {
                            let mut pi = p.clone();
                            pi.push(Seg::Index(i));
                            walk(inner, &pi, src, schema)?;
                        }
                    }
                }
                _ => {
                    let name = schema_name(&p);
                    if let Some(kd) = schema.iter().find(|kd| kd.key == name) {
                        check_range(v, kd.kind, &p, src)?;
                    }
                }
            }
        }
        Ok(())
    }
    walk(t, &[], src, schema)
}

fn check_range(
    v: &toml::Value,
    kind: KeyKind,
    path: &[Seg],
    src: &Source<'_>,
) -> Result<(), ScenarioError> {
    match (kind, v) {
        (
            KeyKind::Float { min, max, min_open } | KeyKind::OptFloat { min, max, min_open },
            toml::Value::Float(x),
        ) => {
            let x = *x;
            if !x.is_finite() {
                return Err(range_error(
                    path,
                    src,
                    format!("must be a finite number, got {x}"),
                ));
            }
            let lo_ok = if min_open { x > min } else { x >= min };
            if !lo_ok || x > max {
                let what = if min_open && min == 0.0 && x <= 0.0 {
                    "must be positive".to_string()
                } else if x < 0.0 && min >= 0.0 {
                    "must not be negative".to_string()
                } else {
                    format!("must be in {}", fmt_range(min, max, min_open))
                };
                return Err(range_error(path, src, format!("{what}, got {x}")));
            }
        }
        (KeyKind::Int { min, max }, toml::Value::Integer(x)) if *x < min || *x > max => {
            return Err(range_error(
                path,
                src,
                format!("must be in [{min}, {max}], got {x}"),
            ));
        }
        (KeyKind::Str { nonempty: true }, toml::Value::String(s)) if s.trim().is_empty() => {
            return Err(range_error(path, src, "must not be empty".into()));
        }
        (KeyKind::Enum(options), toml::Value::String(s)) if !options.contains(&s.as_str()) => {
            return Err(range_error(
                path,
                src,
                format!("must be one of {}, got \"{s}\"", options.join(", ")),
            ));
        }
        _ => {}
    }
    Ok(())
}

/// Step 3b: the checks that involve several keys.
fn check_cross(s: &Scenario, src: &Source<'_>) -> Result<(), ScenarioError> {
    let err = |p: &str, also: &[&str], reason: String| ScenarioError::OutOfRange {
        at: src.at(
            &parse_path(p),
            &also.iter().map(|a| parse_path(a)).collect::<Vec<_>>(),
        ),
        key: p.into(),
        reason,
    };
    let sim = &s.sim;
    let hall = &sim.hall;
    if hall.opening_m > hall.width_m {
        return Err(err(
            "hall.opening_m",
            &["hall.width_m"],
            format!(
                "the opening ({} m) is wider than the hall ({} m)",
                hall.opening_m, hall.width_m
            ),
        ));
    }
    let area = hall.length_m * hall.width_m;
    let people = sim.crowd.people as f64 + sim.crowd.standing as f64;
    let room = (area / keys::FLOOR_PER_PERSON_M2).floor();
    if people > room {
        return Err(err(
            "crowd.people",
            &["crowd.standing", "hall.length_m", "hall.width_m"],
            format!(
                "a crowd of {people} ({} walking + {} standing) cannot fit a {} m x {} m hall (at most {room}: {} m^2 each)",
                sim.crowd.people,
                sim.crowd.standing,
                hall.length_m,
                hall.width_m,
                keys::FLOOR_PER_PERSON_M2
            ),
        ));
    }
    if sim.phase.is_empty() {
        return Err(err("phase", &[], "at least one [[phase]] is needed".into()));
    }
    if sim.phase.len() > 1000 {
        return Err(err(
            "phase",
            &[],
            format!("{} phases: at most 1000", sim.phase.len()),
        ));
    }
    if sim.rig.is_empty() {
        return Err(err(
            "rig",
            &[],
            "at least one [[rig]] laser is needed".into(),
        ));
    }
    if sim.rig.len() > keys::MAX_LASERS {
        return Err(err(
            "rig",
            &[],
            format!("{} lasers: at most {}", sim.rig.len(), keys::MAX_LASERS),
        ));
    }
    let duration = sim.duration_s();
    let mut names = BTreeSet::new();
    let mut scans_total = 0.0;
    for (i, r) in sim.rig.iter().enumerate() {
        let at = |k: &str| format!("rig[{i}].{k}");
        if !names.insert(r.name.as_str()) {
            return Err(err(
                &at("name"),
                &[],
                format!("two lasers are named \"{}\"", r.name),
            ));
        }
        let l = effective_laser(sim, r);
        if l.min_range_m >= l.max_range_m {
            return Err(err(
                &at("min_range_m"),
                &[&at("max_range_m"), "laser.min_range_m", "laser.max_range_m"],
                format!(
                    "min_range_m ({}) must be below max_range_m ({})",
                    l.min_range_m, l.max_range_m
                ),
            ));
        }
        let beams = (r.fov_deg / l.resolution_deg).round() + 1.0;
        if beams > keys::MAX_BEAMS_PER_SCAN as f64 {
            return Err(err(
                &at("resolution_deg"),
                &[&at("fov_deg"), "laser.resolution_deg"],
                format!(
                    "{beams} beams per scan ({} degrees at {} degrees): at most {}",
                    r.fov_deg,
                    l.resolution_deg,
                    keys::MAX_BEAMS_PER_SCAN
                ),
            ));
        }
        scans_total += duration * l.rate_hz;
    }
    if scans_total > keys::MAX_SCANS {
        return Err(err(
            "laser.rate_hz",
            &["phase"],
            format!(
                "{scans_total:.0} scans over {duration} s: at most {}",
                keys::MAX_SCANS
            ),
        ));
    }
    // The simulator's own checks are the last word on its settings.
    if let Err(e) = sim.check() {
        return Err(match e {
            qftr_sim::SimError::Config { field, reason } => err(&field, &[], reason),
            other => err("hall", &[], other.to_string()),
        });
    }
    if let Err(e) = s.perception.check() {
        return Err(match e {
            qftr_core::perception::PerceptionError::Param { field, reason } => {
                err(&format!("perception.{field}"), &[], reason)
            }
            other => err("perception", &[], other.to_string()),
        });
    }
    Ok(())
}

/// The laser settings of rig entry `r`, its overrides applied.
pub fn effective_laser(sim: &SimConfig, r: &RigLaserConfig) -> LaserConfig {
    LaserConfig {
        resolution_deg: r.resolution_deg.unwrap_or(sim.laser.resolution_deg),
        rate_hz: r.rate_hz.unwrap_or(sim.laser.rate_hz),
        max_range_m: r.max_range_m.unwrap_or(sim.laser.max_range_m),
        min_range_m: r.min_range_m.unwrap_or(sim.laser.min_range_m),
        range_noise_sd_m: r.range_noise_sd_m.unwrap_or(sim.laser.range_noise_sd_m),
    }
}

type ExtendsFn<'a> = dyn FnMut(&str, &Location) -> Result<Scenario, ScenarioError> + 'a;

fn from_toml_with(
    text: &str,
    file: &str,
    extends: &mut ExtendsFn<'_>,
) -> Result<Scenario, ScenarioError> {
    let mut src = Source {
        text,
        file,
        doc: None,
    };
    let doc = DeTable::parse(text).map_err(|e| ScenarioError::Syntax {
        at: Location {
            file: file.into(),
            line: e.span().map(|s| src.line_of_offset(s.start)).unwrap_or(0),
        },
        message: e.message().trim().to_string(),
    })?;
    src.doc = Some(doc.into_inner());
    let mut table: toml::Table = toml::from_str(text).map_err(|e| ScenarioError::Syntax {
        at: Location {
            file: file.into(),
            line: e.span().map(|s| src.line_of_offset(s.start)).unwrap_or(0),
        },
        message: e.message().trim().to_string(),
    })?;
    let schema = keys::all_keys();
    check_structure(&table, &src, &schema)?;
    coerce_floats(&mut table, &[], &schema);

    let base = match table.remove("extends") {
        Some(toml::Value::String(name)) => extends(&name, &src.at(&[key("extends")], &[]))?,
        _ => builtin("paper-hall").ok_or_else(|| ScenarioError::UnknownScenario {
            name: "paper-hall".into(),
            known: BUILTIN_NAMES.join(", "),
        })?,
    };
    let mut merged = to_table(&base).map_err(|reason| ScenarioError::OutOfRange {
        at: src.at(&[key("seed")], &[]),
        key: "seed".into(),
        reason,
    })?;
    for (k, v) in table {
        match (merged.get_mut(&k), v) {
            (Some(toml::Value::Table(base_t)), toml::Value::Table(file_t)) => {
                // Tables merge key by key; nested tables likewise (one level is all there is).
                for (fk, fv) in file_t {
                    match (base_t.get_mut(&fk), fv) {
                        (Some(toml::Value::Table(bt)), toml::Value::Table(ft)) => bt.extend(ft),
                        (_, fv) => {
                            base_t.insert(fk, fv);
                        }
                    }
                }
            }
            (_, v) => {
                // Scalars and lists replace what they extend.
                merged.insert(k, v);
            }
        }
    }
    if !merged.contains_key("name") || src.span(&[key("name")]).is_none() {
        // A file without a name is named after itself.
        let stem = Path::new(file)
            .file_stem()
            .and_then(|s| s.to_str())
            .unwrap_or(file);
        merged.insert("name".into(), toml::Value::String(stem.to_string()));
    }
    check_ranges(&merged, &src, &schema)?;
    let mut scenario = table_to_scenario(merged, &src)?;
    crate::buildings::read_map_of(&mut scenario, file, &src.at(&parse_path("map.file"), &[]))?;
    check_cross(&scenario, &src)?;
    Ok(scenario)
}

fn table_to_scenario(mut t: toml::Table, src: &Source<'_>) -> Result<Scenario, ScenarioError> {
    let de_err = |section: &str, e: toml::de::Error| ScenarioError::OutOfRange {
        at: src.at(&[key(section)], &[]),
        key: section.into(),
        reason: e.message().trim().to_string(),
    };
    let take_str = |t: &mut toml::Table, k: &str| match t.remove(k) {
        Some(toml::Value::String(s)) => s,
        _ => String::new(),
    };
    let name = take_str(&mut t, "name");
    let description = take_str(&mut t, "description");
    let seed = match t.remove("seed") {
        Some(toml::Value::Integer(i)) => u64::try_from(i).unwrap_or(0),
        _ => 0,
    };
    let perception = t
        .remove("perception")
        .unwrap_or(toml::Value::Table(toml::Table::new()));
    let perception: PerceptionParams =
        perception.try_into().map_err(|e| de_err("perception", e))?;
    let dataset = t
        .remove("dataset")
        .unwrap_or(toml::Value::Table(toml::Table::new()));
    let dataset: DatasetConfig = dataset.try_into().map_err(|e| de_err("dataset", e))?;
    let sim: SimConfig = toml::Value::Table(t)
        .try_into()
        .map_err(|e| de_err("hall", e))?;
    Ok(Scenario {
        name,
        description,
        seed,
        sim,
        perception,
        dataset,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn load(text: &str) -> Result<Scenario, ScenarioError> {
        from_toml_str(text, "s.toml")
    }

    fn err(text: &str) -> String {
        match load(text) {
            Ok(_) => panic!("accepted: {text}"),
            Err(e) => {
                assert!(e.is_input(), "{e}");
                e.to_string()
            }
        }
    }

    proptest::proptest! {
        #[test]
        fn any_text_is_a_scenario_or_an_input_error(text in "(\\[?[a-z_.]{0,12}\\]?( = )?[-0-9a-z.\"]{0,8}\n){0,6}") {
            if let Err(e) = from_toml_str(&text, "p.toml") {
                proptest::prop_assert!(e.is_input());
                proptest::prop_assert!(e.to_string().starts_with("p.toml"), "{}", e);
            }
        }

        #[test]
        fn in_range_values_load_and_keep_their_value(len in 4.0f64..1000.0, people in 0u32..20, dur in 0.1f64..100.0) {
            let text = format!("extends = \"quick\"\n[hall]\nlength_m = {len}\nwidth_m = 10\n[crowd]\npeople = {people}\n[[phase]]\nduration_s = {dur}\n");
            let s = from_toml_str(&text, "p.toml").unwrap();
            proptest::prop_assert_eq!(s.sim.hall.length_m, len);
            proptest::prop_assert_eq!(s.sim.crowd.people, people);
            proptest::prop_assert_eq!(s.sim.phase[0].duration_s, dur);
            proptest::prop_assert!(s.validate().is_ok());
        }
    }

    #[test]
    fn every_builtin_validates_and_round_trips_through_toml() {
        assert_eq!(builtins().len(), BUILTIN_NAMES.len());
        for s in builtins() {
            s.validate().unwrap_or_else(|e| panic!("{}: {e}", s.name));
            let back = load(&s.to_toml()).unwrap_or_else(|e| panic!("{}: {e}", s.name));
            assert_eq!(back, s);
        }
    }

    #[test]
    fn extends_overrides_and_replaces_lists() {
        let s = load(
            "extends = \"corridor\"\nname = \"x\"\nseed = 42\n[crowd]\npeople = 3\n[[phase]]\nduration_s = 2\n",
        )
        .unwrap();
        let corridor = builtin("corridor").unwrap();
        assert_eq!(s.name, "x");
        assert_eq!(s.seed, 42);
        assert_eq!(s.sim.crowd.people, 3);
        assert_eq!(
            s.sim.crowd.max_group_size,
            corridor.sim.crowd.max_group_size
        );
        assert_eq!(s.sim.hall, corridor.sim.hall);
        assert_eq!(s.sim.phase.len(), 1);
        assert_eq!(s.sim.phase[0].duration_s, 2.0);
        assert_eq!(
            s.sim.phase[0].robot_speed_mps,
            PhaseConfig::default().robot_speed_mps
        );
    }

    #[test]
    fn the_shipped_scenario_files_load() {
        let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("files");
        let c = load_file(&dir.join("hospital-corridor.toml")).unwrap();
        assert_eq!(
            (
                c.name.as_str(),
                c.seed,
                c.sim.hall.width_m,
                c.sim.crowd.people
            ),
            ("hospital-corridor", 42, 3.0, 14)
        );
        let w = load_file(&dir.join("wheelchair.toml")).unwrap();
        assert_eq!(w.sim.rig.len(), 1);
        let spec = &w.sim.laser_specs()[0];
        assert_eq!((spec.beams, spec.rate_hz, spec.max_range), (768, 7.5, 11.0));
    }

    #[test]
    fn the_contract_example_loads() {
        let text = r#"
extends = "paper-hall"
name = "hospital-corridor"
seed = 42
[hall]
length_m = 30.0
width_m = 3.0
opening_m = 2.0
[crowd]
people = 14
max_group_size = 4
standing = 0
[[phase]]
duration_s = 30.0
robot_speed_mps = 0.4
[laser]
resolution_deg = 0.5
rate_hz = 10.0
max_range_m = 8.0
range_noise_sd_m = 0.01
[[rig]]
name = "front"
x_m = 0.2
y_m = 0.0
yaw_deg = 0.0
height_m = 0.40
fov_deg = 180.0
[[rig]]
name = "rear"
x_m = -0.2
y_m = 0.0
yaw_deg = 180.0
height_m = 0.60
fov_deg = 180.0
resolution_deg = 1.0
[odometry]
drift = true
"#;
        let s = load(text).unwrap();
        assert_eq!(s.sim.rig.len(), 2);
        assert_eq!(s.sim.rig[1].resolution_deg, Some(1.0));
        assert_eq!(s.sim.hall.width_m, 3.0);
    }

    #[test]
    fn unknown_keys_name_file_line_and_key() {
        let m = err("name = \"a\"\n[crowd]\npeople = 3\npeple = 4\n");
        assert!(
            m.contains("s.toml:4") && m.contains("crowd.peple") && m.contains("did you mean"),
            "{m}"
        );
        let m = err("[hall]\nlength_m = 3\n[halls]\nx = 1\n");
        assert!(m.contains("s.toml:3") && m.contains("`halls`"), "{m}");
        let m = err("[[rig]]\nname = \"a\"\nfovdeg = 90\n");
        assert!(m.contains("s.toml:3") && m.contains("rig[0].fovdeg"), "{m}");
        let m = err("[perception]\nnot_a_setting = 1\n");
        assert!(
            m.contains("s.toml:2") && m.contains("perception.not_a_setting"),
            "{m}"
        );
    }

    #[test]
    fn wrong_types_are_errors() {
        let m = err("[crowd]\npeople = \"many\"\n");
        assert!(
            m.contains("s.toml:2") && m.contains("crowd.people") && m.contains("an integer"),
            "{m}"
        );
        let m = err("[crowd]\npeople = 2.5\n");
        assert!(m.contains("s.toml:2") && m.contains("crowd.people"), "{m}");
        let m = err("\n\nhall = 3\n");
        assert!(m.contains("s.toml:3") && m.contains("`hall`"), "{m}");
        let m = err("[odometry]\ndrift = 1\n");
        assert!(
            m.contains("odometry.drift") && m.contains("a boolean"),
            "{m}"
        );
    }

    #[test]
    fn out_of_range_values_are_errors() {
        let cases = [
            (
                "[[phase]]\nduration_s = -3.0\n",
                "phase[0].duration_s",
                2,
                "positive",
            ),
            (
                "[laser]\nresolution_deg = 0.0\n",
                "laser.resolution_deg",
                2,
                "must be in",
            ),
            ("[hall]\nlength_m = nan\n", "hall.length_m", 2, "finite"),
            ("[hall]\nlength_m = inf\n", "hall.length_m", 2, "finite"),
            ("[crowd]\npeople = -1\n", "crowd.people", 2, "must be in"),
            ("[hall]\nlength_m = 1e9\n", "hall.length_m", 2, "must be in"),
            (
                "[hall]\nlength_m = 4.0\nwidth_m = 2.0\nopening_m = 1.0\n[crowd]\npeople = 30\n",
                "crowd.people",
                6,
                "cannot fit",
            ),
            (
                "[laser]\nresolution_deg = 0.01\n[[rig]]\nfov_deg = 360.0\n",
                "rig[0].resolution_deg",
                4,
                "beams per scan",
            ),
            (
                "[laser]\nresolution_deg = 0.001\n",
                "laser.resolution_deg",
                2,
                "must be in",
            ),
            (
                "[laser]\nmin_range_m = 9.0\n",
                "rig[0].min_range_m",
                2,
                "below max_range_m",
            ),
            (
                "[[phase]]\nmotion = \"zigzag\"\n",
                "phase[0].motion",
                2,
                "must be one of",
            ),
            (
                "\n[dataset]\nsample_every = 0\n",
                "dataset.sample_every",
                3,
                "must be in",
            ),
            ("name = \"\"\n", "name", 1, "empty"),
            (
                "[[phase]]\nduration_s = 80000.0\n[laser]\nrate_hz = 1000.0\n",
                "laser.rate_hz",
                4,
                "scans",
            ),
        ];
        for (text, k, line, what) in cases {
            let m = err(text);
            assert!(
                m.contains(&format!("s.toml:{line}:"))
                    && m.contains(&format!("`{k}`"))
                    && m.contains(what),
                "{text:?} => {m}"
            );
        }
    }

    #[test]
    fn syntax_errors_and_bad_extends() {
        let m = err("[hall]\nlength_m = \n");
        assert!(m.contains("s.toml:2") && m.contains("invalid TOML"), "{m}");
        let m = err("\nextends = \"nowhere\"\n");
        assert!(m.contains("s.toml:2") && m.contains("extends"), "{m}");
    }

    #[test]
    fn a_file_names_itself_and_extends_files() {
        let dir = tempfile::tempdir().unwrap();
        let a = dir.path().join("base.toml");
        std::fs::write(&a, "extends = \"quick\"\n[crowd]\npeople = 2\n").unwrap();
        let b = dir.path().join("child.toml");
        std::fs::write(
            &b,
            "extends = \"base.toml\"\n[hall]\nclutter_per_100m2 = 0\n",
        )
        .unwrap();
        let s = resolve(b.to_str().unwrap()).unwrap();
        assert_eq!(s.name, "child");
        assert_eq!(s.sim.crowd.people, 2);
        assert_eq!(s.sim.hall.clutter_per_100m2, 0.0);
        assert_eq!(
            s.sim.hall.length_m,
            builtin("quick").unwrap().sim.hall.length_m
        );
        let c = dir.path().join("cycle.toml");
        std::fs::write(&c, "extends = \"cycle.toml\"\n").unwrap();
        let m = resolve(c.to_str().unwrap()).unwrap_err().to_string();
        assert!(m.contains("cycle.toml:1") && m.contains("cycle"), "{m}");
        let e = resolve("no-such-scenario").unwrap_err();
        assert!(e.is_input() && e.to_string().contains("paper-hall"));
        let e = resolve(dir.path().join("missing.toml").to_str().unwrap()).unwrap_err();
        assert!(e.is_input() && e.to_string().contains("missing.toml"));
    }
}
