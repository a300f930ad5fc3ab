//! Validation of a scenario file's keys and values: (1) every key of the file known and of the
//! right type; (3a) every value of the resolved scenario in its range; (3b) the checks that
//! involve several keys, and last the simulator's and perception's own `check`s, their field
//! names mapped back to the file's lines (step 2, laying the file over what it extends, is in
//! `parse`).

use std::collections::BTreeSet;

use crate::error::{Location, ScenarioError};
use crate::keys::{self, KeyDoc, KeyKind};
use crate::scenario::source::{Seg, Source, key, parse_path, path_string, schema_name, type_name};
use crate::scenario::types::{Scenario, effective_laser, to_table};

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
pub(crate) fn check_structure(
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
        KeyKind::Points => keys::is_points(v),
    };
    if ok {
        Ok(())
    } else {
        Err(wrong(path, kind.expected(), v))
    }
}

/// Integers where floats are expected become floats (so `length_m = 30` reads as 30.0).
pub(crate) fn coerce_floats(t: &mut toml::Table, prefix: &[Seg], schema: &[KeyDoc]) {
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
pub(crate) fn check_ranges(
    t: &toml::Table,
    src: &Source<'_>,
    schema: &[KeyDoc],
) -> Result<(), ScenarioError> {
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
pub(crate) fn check_cross(s: &Scenario, src: &Source<'_>) -> Result<(), ScenarioError> {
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

impl Scenario {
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
