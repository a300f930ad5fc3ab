//! Training on many scenes (issue 11): `--scenario a --scenario b --seeds 1..=5` in `train`
//! and `paper`. Every (scenario, seed) pair is simulated on its own (in parallel: each depends
//! on its seed only), and their labelled patterns are joined in a fixed order, scenario order
//! then seed order, whatever the number of threads. Each scene's scan indices are shifted
//! past the previous scene's by more than the temporal window, so folds over scans (the
//! paper's shuffled folds, blocked folds) never take one scan of two scenes for the same
//! scan, and no blocked fold's gap joins two scenes.

use super::InputError;
use super::common::{Timed, build_timed, perception_diff, resolve_scenario};
use qftr_bench::progress;
use qftr_bench::report::{Examples, SceneEntry};
use qftr_core::candidates::Candidates;
use qftr_core::dataset::Dataset;
use qftr_scenarios::{BuiltDataset, Scenario};
use rayon::prelude::*;

/// Most scenes one run may join (scenarios times seeds).
pub const MAX_SCENES: usize = 1000;

/// The seeds of a `--seeds` value (a newtype, so clap takes the list as one value).
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Seeds(pub Vec<u64>);

/// clap's parser of `--seeds`.
pub fn seeds_arg(text: &str) -> Result<Seeds, String> {
    parse_seeds(text).map(Seeds)
}

/// Parses a `--seeds` value: a comma list of seeds and ranges, `1..=5` (inclusive), `1..6`
/// (end excluded), `1,3,7`, `1..=3,9`. Seeds keep the order written; a seed given twice is an
/// error.
pub fn parse_seeds(text: &str) -> Result<Vec<u64>, String> {
    let num = |s: &str| {
        s.trim()
            .parse::<u64>()
            .map_err(|_| format!("`{}` is not a seed (an integer >= 0)", s.trim()))
    };
    let mut out: Vec<u64> = Vec::new();
    for item in text.split(',') {
        let item = item.trim();
        if item.is_empty() {
            return Err(format!("empty item in seed list `{text}`"));
        }
        let (lo, hi) = if let Some((a, b)) = item.split_once("..=") {
            (num(a)?, num(b)?)
        } else if let Some((a, b)) = item.split_once("..") {
            let (a, b) = (num(a)?, num(b)?);
            if b <= a {
                return Err(format!("`{item}` is an empty range"));
            }
            (a, b - 1)
        } else {
            let s = num(item)?;
            (s, s)
        };
        if hi < lo {
            return Err(format!("`{item}` is an empty range"));
        }
        if hi - lo >= MAX_SCENES as u64 || out.len() + (hi - lo) as usize >= MAX_SCENES {
            return Err(format!("more than {MAX_SCENES} seeds in `{text}`"));
        }
        for s in lo..=hi {
            if out.contains(&s) {
                return Err(format!("seed {s} is given twice in `{text}`"));
            }
            out.push(s);
        }
    }
    Ok(out)
}

/// The scenes of a run: each scenario of `names` (in order) with each of `seeds` (in
/// order), or with `seed` (default: the scenario's own) when `seeds` is empty; `candidates`
/// (when given) applied to each, and `target` (when given). Every scene must label for one
/// target and build its patterns with the same perception settings
/// (one knowledge base records one set).
pub fn resolve_scenes(
    names: &[String],
    seeds: &[u64],
    seed: Option<u64>,
    candidates: Option<Candidates>,
    target: &super::common::TargetArg,
) -> anyhow::Result<Vec<(Scenario, u64)>> {
    let mut scenarios = Vec::with_capacity(names.len());
    for n in names {
        let mut s = resolve_scenario(n)?;
        if let Some(c) = candidates {
            s.perception.candidates = c;
        }
        target.apply(&mut s);
        if scenarios
            .iter()
            .any(|(name, _): &(String, Scenario)| *name == s.name)
        {
            return Err(InputError(format!("--scenario `{n}` is given twice")).into());
        }
        scenarios.push((s.name.clone(), s));
    }
    let Some((first_name, first)) = scenarios.first() else {
        return Err(InputError("give --scenario S".into()).into());
    };
    for (name, s) in &scenarios[1..] {
        if s.dataset.target != first.dataset.target {
            return Err(InputError(format!(
                "scenarios `{first_name}` and `{name}` label for different targets ({} and {}): \
                 give --target",
                first.dataset.target, s.dataset.target
            ))
            .into());
        }
        let diff = perception_diff(&first.perception, &s.perception);
        if !diff.is_empty() {
            return Err(InputError(format!(
                "scenarios `{first_name}` and `{name}` build patterns with different [perception] \
                 settings ({}): one knowledge base is learned on one set",
                diff.join(", ")
            ))
            .into());
        }
    }
    if scenarios.len() * seeds.len().max(1) > MAX_SCENES {
        return Err(InputError(format!("more than {MAX_SCENES} scenes")).into());
    }
    Ok(scenarios
        .into_iter()
        .flat_map(|(_, s)| {
            let own: Vec<u64> = if seeds.is_empty() {
                vec![seed.unwrap_or(s.seed)]
            } else {
                seeds.to_vec()
            };
            own.into_iter().map(move |k| (s.clone(), k))
        })
        .collect())
}

/// The joined data set of several scenes.
pub struct Union {
    /// Every scene's patterns, scenario order then seed order, scans shifted apart.
    pub built: BuiltDataset,
    /// What each scene gave.
    pub scenes: Vec<SceneEntry>,
    /// Seconds in the simulator, summed over scenes.
    pub simulate_s: f64,
    /// Seconds in perception and labelling, summed over scenes.
    pub examples_s: f64,
}

/// The name of a run over `scenes`: the scenario names joined by `+` (each once).
pub fn union_name(scenes: &[(Scenario, u64)]) -> String {
    let mut names: Vec<&str> = Vec::new();
    for (s, _) in scenes {
        if !names.contains(&s.name.as_str()) {
            names.push(&s.name);
        }
    }
    names.join("+")
}

/// Joins built scenes in order: each scene's scans are shifted past the previous one's
/// last scan by more than `gap` scans.
pub fn join(
    parts: Vec<((String, u64), BuiltDataset)>,
    gap: usize,
) -> (BuiltDataset, Vec<SceneEntry>) {
    let mut joined = BuiltDataset {
        dataset: Dataset::default(),
        scans: 0,
        sampled_scans: 0,
        simulated_s: 0.0,
    };
    let mut entries = Vec::with_capacity(parts.len());
    let mut offset = 0usize;
    for ((scenario, seed), b) in parts {
        let last = b.dataset.patterns.iter().map(|p| p.scan).max();
        entries.push(SceneEntry {
            scenario,
            seed,
            examples: Examples {
                moving: b.dataset.moving(),
                static_: b.dataset.static_count(),
            },
            scan_offset: offset,
        });
        joined.scans += b.scans;
        joined.sampled_scans += b.sampled_scans;
        joined.simulated_s += b.simulated_s;
        for mut p in b.dataset.patterns {
            p.scan += offset;
            joined.dataset.patterns.push(p);
        }
        offset += last.map_or(0, |l| l + 1) + gap;
    }
    (joined, entries)
}

/// Simulates every scene (in parallel) and joins their patterns.
pub fn build_union(scenes: &[(Scenario, u64)], quiet: bool) -> anyhow::Result<Union> {
    if let [(s, seed)] = scenes {
        let t = build_timed(s, *seed, quiet)?;
        let (built, entries) = join(vec![((s.name.clone(), *seed), t.built)], 0);
        return Ok(Union {
            built,
            scenes: entries,
            simulate_s: t.simulate_s,
            examples_s: t.examples_s,
        });
    }
    let bar = progress::bar("simulate scenes", scenes.len() as u64, quiet);
    let timed: Vec<Timed> = scenes
        .par_iter()
        .map(|(s, seed)| {
            let t = build_timed(s, *seed, true);
            bar.inc(1);
            t
        })
        .collect::<anyhow::Result<_>>()?;
    bar.finish_and_clear();
    let (simulate_s, examples_s) = timed
        .iter()
        .fold((0.0, 0.0), |a, t| (a.0 + t.simulate_s, a.1 + t.examples_s));
    let gap = scenes
        .iter()
        .map(|(s, _)| s.perception.t_before)
        .max()
        .unwrap_or(0);
    let parts = scenes
        .iter()
        .zip(timed)
        .map(|((s, seed), t)| ((s.name.clone(), *seed), t.built))
        .collect();
    let (built, entries) = join(parts, gap);
    Ok(Union {
        built,
        scenes: entries,
        simulate_s,
        examples_s,
    })
}

/// A short list of the scenes for the terminal: `paper-hall seeds 1-5, corridor seed 2`.
pub fn describe(scenes: &[SceneEntry]) -> String {
    let mut out: Vec<String> = Vec::new();
    let mut i = 0;
    while i < scenes.len() {
        let name = &scenes[i].scenario;
        let mut seeds = Vec::new();
        while i < scenes.len() && scenes[i].scenario == *name {
            seeds.push(scenes[i].seed);
            i += 1;
        }
        let list = if seeds.len() > 1 && seeds.windows(2).all(|w| w[1] == w[0] + 1) {
            format!("seeds {}-{}", seeds[0], seeds[seeds.len() - 1])
        } else if seeds.len() == 1 {
            format!("seed {}", seeds[0])
        } else {
            format!(
                "seeds {}",
                seeds
                    .iter()
                    .map(u64::to_string)
                    .collect::<Vec<_>>()
                    .join(",")
            )
        };
        out.push(format!("{name} {list}"));
    }
    out.join(", ")
}

#[cfg(test)]
mod tests {
    use super::*;
    use qftr_core::dataset::LabeledPattern;
    use qftr_core::pattern::Pattern;

    #[test]
    fn seed_lists_and_ranges() {
        assert_eq!(parse_seeds("1..=5").unwrap(), vec![1, 2, 3, 4, 5]);
        assert_eq!(parse_seeds("1..4").unwrap(), vec![1, 2, 3]);
        assert_eq!(parse_seeds("1,3,7").unwrap(), vec![1, 3, 7]);
        assert_eq!(parse_seeds(" 9 ").unwrap(), vec![9]);
        assert_eq!(parse_seeds("7,1..=2").unwrap(), vec![7, 1, 2]);
        for bad in [
            "", "1,", "a", "3..=1", "3..3", "1,1", "1..=3,2", "-1", "0..=5000",
        ] {
            assert!(parse_seeds(bad).is_err(), "{bad}");
        }
    }

    fn built(scans: &[(usize, bool)]) -> BuiltDataset {
        BuiltDataset {
            dataset: Dataset {
                patterns: scans
                    .iter()
                    .map(|&(scan, moving)| LabeledPattern {
                        pattern: Pattern {
                            still: false,
                            gap: 0.5,
                            beams: 0,
                            beam_ids: vec![],
                            n_cells: 0,
                            t_before: 1,
                            n_max: 0,
                            instants: 0,
                            p_new: vec![],
                            laser: 0,
                            laser_xy: [0.0; 2],
                            odom_xy: [0.0; 2],
                            shape: Default::default(),
                        },
                        moving,
                        scan,
                    })
                    .collect(),
            },
            scans: 100,
            sampled_scans: 10,
            simulated_s: 10.0,
        }
    }

    #[test]
    fn joined_scenes_keep_their_order_and_never_share_a_scan() {
        let a = built(&[(10, true), (10, false), (16, true)]);
        let b = built(&[(10, true), (22, false)]);
        let (j, e) = join(
            vec![(("a".into(), 1), a.clone()), (("b".into(), 1), b.clone())],
            10,
        );
        // a's scans stay; b's start past a's last (16) by more than the gap of 10.
        let scans: Vec<usize> = j.dataset.patterns.iter().map(|p| p.scan).collect();
        assert_eq!(scans, vec![10, 10, 16, 37, 49]);
        assert_eq!(e[1].scan_offset, 27);
        assert_eq!((e[0].examples.moving, e[0].examples.static_), (2, 1));
        assert_eq!((e[1].examples.moving, e[1].examples.static_), (1, 1));
        assert_eq!((j.scans, j.sampled_scans, j.simulated_s), (200, 20, 20.0));
        assert_eq!(j.dataset.moving(), 3);
        assert_eq!(
            describe(&[
                SceneEntry {
                    scenario: "a".into(),
                    seed: 1,
                    ..e[0].clone()
                },
                SceneEntry {
                    scenario: "a".into(),
                    seed: 2,
                    ..e[0].clone()
                },
                SceneEntry {
                    scenario: "b".into(),
                    seed: 7,
                    ..e[0].clone()
                },
            ]),
            "a seeds 1-2, b seed 7"
        );
    }
}
