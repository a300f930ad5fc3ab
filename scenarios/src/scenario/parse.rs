//! Reading one scenario file's text: TOML parsed with spans, its keys checked, laid over the
//! scenario it extends (step 2: tables key by key, lists replaced whole), then checked whole,
//! and the ROS map its `[map] file` names read. Which scenarios `extends` may name is the
//! caller's (built-ins only, or files too: [`crate::scenario::load`]).

use std::path::Path;
use std::sync::Arc;

use qftr_core::perception::PerceptionParams;
use qftr_sim::config::SimConfig;
use toml::de::DeTable;

use crate::error::{Location, ScenarioError};
use crate::keys;
use crate::scenario::source::{Source, key, parse_path};
use crate::scenario::types::{DatasetConfig, Scenario, to_table};
use crate::scenario::validate::{check_cross, check_ranges, check_structure, coerce_floats};

/// Resolves the name `extends` gives (the default base is `paper-hall`), `at` locating the key.
pub(crate) type ExtendsFn<'a> = dyn FnMut(&str, &Location) -> Result<Scenario, ScenarioError> + 'a;

/// Parses the scenario of `text` (`file` names it in errors and locates its map),
/// `extends` resolving the scenario it starts from.
pub(crate) fn from_toml_with(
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
        // Without `extends`, a file starts from `paper-hall`.
        _ => extends("paper-hall", &src.at(&[key("extends")], &[]))?,
    };
    let mut merged = to_table(&base).map_err(|reason| ScenarioError::OutOfRange {
        at: src.at(&[key("seed")], &[]),
        key: "seed".into(),
        reason,
    })?;
    merge(&mut merged, table);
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
    read_map_of(&mut scenario, file, &src.at(&parse_path("map.file"), &[]))?;
    check_cross(&scenario, &src)?;
    Ok(scenario)
}

/// Step 2: lays the file's `table` over the scenario it extends, `merged`: tables merge key by
/// key, scalars and lists replace what they extend.
fn merge(merged: &mut toml::Table, table: toml::Table) {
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

/// Reads the map `s.sim.map.file` names (relative to the scenario `file`) into
/// `s.sim.occupancy`, the path made absolute so that the scenario reads the same map
/// wherever its TOML is written; `at` locates the key for errors.
fn read_map_of(s: &mut Scenario, file: &str, at: &Location) -> Result<(), ScenarioError> {
    if s.sim.map.file.is_empty() || s.sim.occupancy.is_some() {
        return Ok(());
    }
    let base = Path::new(file).parent().unwrap_or(Path::new(""));
    let path = base.join(&s.sim.map.file);
    let grid =
        crate::scenario::ros_map::read_map(&path).map_err(|e| ScenarioError::OutOfRange {
            at: at.clone(),
            key: "map.file".into(),
            reason: e.to_string(),
        })?;
    s.sim.map.file = path.canonicalize().unwrap_or(path).display().to_string();
    s.sim.occupancy = Some(Arc::new(grid));
    Ok(())
}
