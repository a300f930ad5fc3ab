//! Every documented key with its default, for `qftr scenarios --keys`: `paper-hall`'s value,
//! or what a key missing from a `[[phase]]` or `[[rig]]` entry takes.

use qftr_sim::config::{PhaseConfig, RigLaserConfig};

use crate::keys::{self, KeyDoc};
use crate::scenario::builtin::builtin;
use crate::scenario::types::to_table;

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
