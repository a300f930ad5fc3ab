//! The scenario keys: type, range and a one-line doc for each (`qftr scenarios --keys`).
//!
//! The table drives both the documentation and the validation of scenario files, so a key
//! cannot be accepted without being documented. `[perception]` keys come from
//! `PerceptionParams`' own serialisation (see [`perception_keys`]).
//!
//! The index of the tables: the entry types ([`KeyKind`], [`KeyDoc`]) are in `kind`, the
//! limits in `limits`, each table in its own module ([`fixed`], [`artefacts`], [`behaviour`],
//! [`plan`], [`perception`]); [`all_keys`] gathers them in `--keys` order.

use qftr_sim::config::SimConfig;

pub mod artefacts;
pub mod behaviour;
pub mod fixed;
mod kind;
mod limits;
pub mod perception;
pub mod plan;

pub use fixed::fixed_keys;
pub use kind::{KeyDoc, KeyKind, is_points};
pub use limits::{FLOOR_PER_PERSON_M2, MAX_BEAMS_PER_SCAN, MAX_HALL_M, MAX_LASERS, MAX_SCANS};
pub use perception::perception_keys;

use kind::{f, int};

/// Simulator keys that `SimConfig` serialises but the fixed table does not list (a setting
/// the simulator added later): accepted with the type of their default, checked by
/// `SimConfig::check`.
fn extra_sim_keys(fixed: &[KeyDoc]) -> Vec<KeyDoc> {
    let Ok(table) = toml::Table::try_from(SimConfig::default()) else {
        return Vec::new();
    };
    let mut out = Vec::new();
    let mut push = |key: String, v: &toml::Value| {
        if fixed.iter().any(|k| k.key == key) {
            return;
        }
        let kind = match v {
            toml::Value::Float(_) => f(f64::MIN, f64::MAX),
            toml::Value::Integer(_) => int(0, i64::MAX),
            toml::Value::Boolean(_) => KeyKind::Bool,
            toml::Value::String(_) => KeyKind::Str { nonempty: false },
            _ => return,
        };
        out.push(KeyDoc {
            key,
            kind,
            doc: "simulator setting (see qftr_sim::config)".into(),
        });
    };
    for (section, v) in &table {
        match v {
            toml::Value::Table(t) => {
                for (k, v) in t {
                    push(format!("{section}.{k}"), v);
                }
            }
            toml::Value::Array(items) => {
                if let Some(toml::Value::Table(t)) = items.first() {
                    for (k, v) in t {
                        push(format!("{section}[].{k}"), v);
                    }
                }
            }
            _ => {}
        }
    }
    out
}

/// Every key: the fixed ones, the artefact, behaviour and plan ones, the simulator's extra
/// ones, then `[perception]`.
pub fn all_keys() -> Vec<KeyDoc> {
    let mut keys = fixed_keys();
    keys.extend(artefacts::keys());
    keys.extend(behaviour::keys());
    keys.extend(plan::keys());
    let extra = extra_sim_keys(&keys);
    keys.extend(extra);
    keys.extend(perception_keys());
    keys
}
