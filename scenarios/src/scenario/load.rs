//! Resolving a scenario: a built-in name or a TOML file, files extending built-ins or other
//! files (relative to themselves, at most 16 deep, no cycles).

use std::path::{Path, PathBuf};

use crate::error::ScenarioError;
use crate::scenario::builtin::{BUILTIN_NAMES, builtin, extend_builtin};
use crate::scenario::parse::from_toml_with;
use crate::scenario::types::Scenario;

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
    from_toml_with(text, file, &mut extend_builtin)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scenario::builtin::builtins;
    use qftr_sim::config::PhaseConfig;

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
