//! `qftr scenarios`: list the built-in scenarios, document every key (`--keys`), or print a
//! scenario as a complete TOML file (`--show S`).

use super::common::scenario_error;
use super::{CmdResult, Outcome};
use qftr_scenarios::{Scenario, builtins, documented_keys};

/// Arguments of `qftr scenarios`.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// Document every scenario-file key: type and range, default, one line of doc.
    #[arg(long)]
    pub keys: bool,
    /// Print this scenario (a built-in name or a TOML file), resolved, as a TOML scenario file.
    #[arg(long, value_name = "S", conflicts_with = "keys")]
    pub show: Option<String>,
    /// Print JSON instead of text.
    #[arg(long)]
    pub json: bool,
}

fn summary(s: &Scenario) -> String {
    let c = &s.sim.crowd;
    let phases: Vec<String> = s
        .sim
        .phase
        .iter()
        .map(|p| {
            if p.robot_speed_mps == 0.0 {
                format!("{} s still", p.duration_s)
            } else {
                format!("{} s at {} m/s", p.duration_s, p.robot_speed_mps)
            }
        })
        .collect();
    format!(
        "{:.0} x {:.0} m, {} walking (groups <= {}), {} standing; {}",
        s.sim.hall.length_m,
        s.sim.hall.width_m,
        c.people,
        c.max_group_size,
        c.standing,
        phases.join(", ")
    )
}

/// Runs `qftr scenarios`.
pub fn run(args: Args) -> CmdResult {
    if let Some(name) = &args.show {
        let s = qftr_scenarios::resolve(name).map_err(scenario_error)?;
        if args.json {
            println!("{}", serde_json::to_string_pretty(&s)?);
        } else {
            print!("{}", s.to_toml());
        }
        return Ok(Outcome::Ok);
    }
    if args.keys {
        let keys = documented_keys();
        if args.json {
            let v: Vec<serde_json::Value> = keys
                .iter()
                .map(|(k, d)| {
                    serde_json::json!({"key": k.key, "type": k.kind.describe(), "default": d, "doc": k.doc})
                })
                .collect();
            println!("{}", serde_json::to_string_pretty(&v)?);
        } else {
            println!("Scenario-file keys (lengths m, speeds m/s, angles degrees, times s).");
            println!(
                "Defaults are paper-hall's; keys missing from a [[phase]] or [[rig]] entry take the default shown."
            );
            println!(
                "A file's `extends` names the built-in (or .toml file) its other defaults come from.\n"
            );
            let w = keys.iter().map(|(k, _)| k.key.len()).max().unwrap_or(0);
            for (k, d) in &keys {
                let d = d.clone().unwrap_or_else(|| "(from [laser])".into());
                println!(
                    "{:w$}  {}  default {}\n{:w$}  {}",
                    k.key,
                    k.kind.describe(),
                    d,
                    "",
                    k.doc,
                    w = w
                );
            }
        }
        return Ok(Outcome::Ok);
    }
    let all = builtins();
    if args.json {
        let v: Vec<serde_json::Value> = all
            .iter()
            .map(|s| {
                serde_json::json!({"name": s.name, "description": s.description, "duration_s": s.sim.duration_s(),
                                   "people": s.sim.crowd.people, "seed": s.seed})
            })
            .collect();
        println!("{}", serde_json::to_string_pretty(&v)?);
        return Ok(Outcome::Ok);
    }
    let w = all.iter().map(|s| s.name.len()).max().unwrap_or(0);
    for s in &all {
        println!(
            "{:w$}  {}\n{:w$}  {}",
            s.name,
            s.description,
            "",
            summary(s),
            w = w
        );
    }
    println!(
        "\nA TOML file works wherever a name does (`--scenario my.toml`); `qftr scenarios --keys` documents every key."
    );
    Ok(Outcome::Ok)
}
