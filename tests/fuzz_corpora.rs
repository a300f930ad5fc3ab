//! The fuzz corpora and regressions replayed as ordinary tests (issue 15): every file under
//! `fuzz/corpus/TARGET/` and `fuzz/regressions/TARGET/` goes through the same property the
//! fuzz target checks (`fuzz/src/lib.rs`, included here), so CI needs no fuzzer. Each crash the
//! fuzzer found also has a test of its own below, named after what broke, that says what the
//! program must answer instead.

#[path = "../fuzz/src/lib.rs"]
mod props;

use std::path::{Path, PathBuf};

fn fuzz_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("fuzz")
}

/// Every input of a target: its corpus and its regressions, in name order.
fn inputs(target: &str) -> Vec<PathBuf> {
    let mut files = Vec::new();
    for kind in ["corpus", "regressions"] {
        let dir = fuzz_dir().join(kind).join(target);
        if let Ok(entries) = std::fs::read_dir(&dir) {
            files.extend(
                entries
                    .filter_map(|e| e.ok())
                    .map(|e| e.path())
                    .filter(|p| p.is_file()),
            );
        }
    }
    files.sort();
    files
}

fn replay(target: &str, check: fn(&[u8])) {
    let files = inputs(target);
    assert!(
        !files.is_empty(),
        "no corpus for the `{target}` fuzz target"
    );
    for f in &files {
        let data = std::fs::read(f).expect("corpus file");
        if let Err(e) = std::panic::catch_unwind(|| check(&data)) {
            let msg = e
                .downcast_ref::<String>()
                .cloned()
                .or_else(|| e.downcast_ref::<&str>().map(|s| s.to_string()))
                .unwrap_or_default();
            panic!("{}: the `{target}` property fails: {msg}", f.display());
        }
    }
}

#[test]
fn carmen_corpus_replays() {
    replay("carmen", props::carmen);
}

#[test]
fn scenario_corpus_replays() {
    replay("scenario", props::scenario);
}

#[test]
fn kb_corpus_replays() {
    replay("kb", props::kb);
}

#[test]
fn truth_csv_corpus_replays() {
    replay("truth_csv", props::truth_csv);
}

#[test]
fn truth_jsonl_corpus_replays() {
    replay("truth_jsonl", props::truth_jsonl);
}

#[test]
fn manifest_corpus_replays() {
    replay("manifest", props::manifest);
}

#[test]
fn report_corpus_replays() {
    replay("report", props::report);
}

#[test]
fn bag_corpus_replays() {
    replay("bag", props::bag);
}

#[test]
fn ros_map_corpus_replays() {
    replay("ros_map", props::ros_map);
}

#[test]
fn mcap_corpus_replays() {
    replay("mcap", props::mcap);
}

mod round_trips {
    //! What the program writes, it reads back equal: CARMEN logs, knowledge bases, scenarios.
    use proptest::prelude::*;
    use qftr_core::scan::{LaserScan, Pose2};
    use qftr_scenarios::formats::carmen::CarmenWriter;
    use qftr_scenarios::recordings::carmen::{ReadOptions, parse_log};

    fn pose() -> impl Strategy<Value = Pose2> {
        (-1e6f64..1e6, -1e6f64..1e6, -10f64..10.0).prop_map(|(x, y, t)| Pose2::new(x, y, t))
    }

    /// Any f32 bit pattern: NaN, infinities, negative, subnormal ranges included.
    fn range() -> impl Strategy<Value = f32> {
        prop_oneof![any::<u32>().prop_map(f32::from_bits), 0.0f32..12.0]
    }

    fn scan() -> impl Strategy<Value = LaserScan> {
        (
            0usize..4,
            0f64..1e9,
            -3.2f64..0.0,
            1e-4f64..0.1,
            // Above the 0.03 m range_min below: a scan whose range_max is not is refused.
            0.05f32..100.0,
            proptest::collection::vec(range(), 2..40),
        )
            .prop_map(|(laser, t, min, inc, max, ranges)| {
                let fov = inc * (ranges.len() - 1) as f64;
                LaserScan::from_fov(laser, t, min, fov, inc, 0.03, max, ranges).unwrap()
            })
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(64))]

        #[test]
        fn carmen_scans_and_poses_written_read_back_equal(
            scans in proptest::collection::vec((scan(), pose(), pose(), -5f64..5.0), 1..6),
            odom in proptest::collection::vec((pose(), -5f64..5.0, 0f64..1e9), 0..4),
        ) {
            let mut w = CarmenWriter::new(Vec::new());
            for (p, tv, t) in &odom {
                w.odom(*p, *tv, -*tv, *t).unwrap();
                w.truepos(*p, *p, *t).unwrap();
            }
            for (s, robot, laser, tv) in &scans {
                w.robot_laser(s, *robot, *laser, 0.01, *tv, 0.0).unwrap();
            }
            let text = String::from_utf8(w.into_inner().unwrap()).unwrap();
            let log = parse_log(&text, "w.clf", &ReadOptions::default()).unwrap();
            prop_assert_eq!(log.lasers.len(), scans.len());
            for (m, (s, robot, laser, tv)) in log.lasers.iter().zip(&scans) {
                // Debug spells floats exactly and NaN as NaN.
                prop_assert_eq!(format!("{:?}", m.scan), format!("{s:?}"));
                prop_assert_eq!(m.robot_pose, *robot);
                prop_assert_eq!(m.laser_pose, *laser);
                prop_assert_eq!(m.tv, *tv);
            }
            for (m, (p, tv, t)) in log.odom.iter().zip(&odom) {
                prop_assert_eq!((m.pose, m.tv, m.rv, m.timestamp), (*p, *tv, -*tv, *t));
            }
            prop_assert_eq!(log.truepos.len(), odom.len());
            // And the fuzz property holds on it (read, write, read again).
            super::props::carmen(text.as_bytes());
        }
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(6))]

        #[test]
        fn learned_knowledge_bases_saved_load_back_equal(seed in 0u64..1000, threshold in 0.05f32..=1.0) {
            use qftr_core::learner::GaParams;
            use qftr_core::learner::synthetic::{SyntheticSpec, synthetic};
            use qftr_core::method::KnowledgeBase;
            let spec = SyntheticSpec { moving: 30, statics: 60, cells: 4, ..Default::default() };
            let data = synthetic(&spec, seed);
            let refs: Vec<_> = data.iter().collect();
            let params = GaParams { max_iterations: 2, pop_size: 8, ..Default::default() }.check().unwrap();
            let mut kb = KnowledgeBase::from(qftr_core::learner::learn(&refs, &params, seed, &mut |_| {}).unwrap());
            kb.threshold = threshold;
            let json = kb.to_json();
            prop_assert_eq!(KnowledgeBase::from_json(&json).unwrap(), kb);
            super::props::kb(json.as_bytes());
        }

        #[test]
        fn scenarios_shown_load_back_equal(
            which in 0usize..6,
            seed in any::<u32>(),
            people in 0u32..30,
            length in 4.0f64..200.0,
            speed in 0.0f64..1.5,
        ) {
            let name = qftr_scenarios::BUILTIN_NAMES[which % qftr_scenarios::BUILTIN_NAMES.len()];
            let text = format!(
                "extends = \"{name}\"\nseed = {seed}\n[hall]\nlength_m = {length}\n[crowd]\npeople = {people}\n[[phase]]\nduration_s = 1.5\nrobot_speed_mps = {speed}\n"
            );
            let s = match qftr_scenarios::from_toml_str(&text, "p.toml") {
                Ok(s) => s,
                // Some combinations do not fit (people in a short hall): an input error.
                Err(e) => {
                    prop_assert!(e.is_input() && e.to_string().contains("p.toml"), "{}", e);
                    return Ok(());
                }
            };
            let back = qftr_scenarios::from_toml_str(&s.to_toml(), "shown.toml").unwrap();
            prop_assert_eq!(&back, &s);
            super::props::scenario(text.as_bytes());
        }
    }
}

mod regressions {
    //! What the fuzzers (and their properties) found, one test per bug, named after it.
    use qftr_scenarios::recordings::carmen::{ReadOptions, parse_log};

    fn regression(target: &str, name: &str) -> Vec<u8> {
        std::fs::read(
            super::fuzz_dir()
                .join("regressions")
                .join(target)
                .join(name),
        )
        .expect("regression input")
    }

    /// A `ROBOTLASER` line of one beam whose fov is one increment (the `n * increment`
    /// convention) read, but the writer wrote it with fov 0, which does not read back.
    #[test]
    fn carmen_one_beam_scan_written_reads_back() {
        let data = regression("carmen", "one-beam-scan.clf");
        let log = parse_log(
            &String::from_utf8_lossy(&data),
            "r.clf",
            &ReadOptions::default(),
        )
        .unwrap();
        assert_eq!(log.lasers[0].scan.ranges, [2.0]);
        let text = super::props::write_log(&log);
        let back = parse_log(&text, "w.clf", &ReadOptions::default()).unwrap();
        assert_eq!(back.lasers[0].scan, log.lasers[0].scan);
        super::props::carmen(&data);
    }
}

mod kb_regressions {
    //! Knowledge bases of the `geometric-rf` methods whose forest smartcore cannot score
    //! (the `kb` fuzzer's crash: a mutated tree whose node points back at earlier nodes made
    //! smartcore's `predict` unwrap a missing child; the others are the other ways the same
    //! walk panics or loops for ever, written by hand from one tree of a trained model).
    //! Each must be an error naming the tree and node, never a panic or a hang.
    use qftr_core::method::KnowledgeBase;

    fn rejected(name: &str, says: &str) {
        let path = super::fuzz_dir().join("regressions/kb").join(name);
        let text = std::fs::read_to_string(&path).expect("regression input");
        let e = KnowledgeBase::from_json(&text).expect_err(name).to_string();
        assert!(
            e.contains("forest tree ") && e.contains(says),
            "{name}: {e}"
        );
        super::props::kb(text.as_bytes());
    }

    #[test]
    fn kb_forest_children_before_their_parent_are_an_error() {
        // Tree 44's node 2 points back at nodes 1 and 2: smartcore unwrapped a child of a
        // node it reached by going round.
        rejected(
            "forest-fuzzer-crash-children-before-parent.json",
            "tree 44: decision tree 0 node 2: children 1 and 2 must come after it",
        );
    }

    #[test]
    fn kb_forest_node_with_one_child_is_an_error() {
        rejected(
            "forest-node-with-one-child.json",
            "one child without the other",
        );
    }

    #[test]
    fn kb_forest_child_out_of_range_is_an_error() {
        rejected(
            "forest-child-out-of-range.json",
            "must come after it among 3 nodes",
        );
    }

    #[test]
    fn kb_forest_node_that_is_its_own_child_is_an_error_not_a_hang() {
        rejected("forest-node-is-its-own-child.json", "must come after it");
    }

    #[test]
    fn kb_forest_split_feature_out_of_range_is_an_error() {
        rejected("forest-split-feature-out-of-range.json", "split_feature");
    }

    #[test]
    fn kb_forest_leaf_output_that_is_not_a_class_is_an_error() {
        rejected(
            "forest-leaf-output-not-a-class.json",
            "not one of 2 classes",
        );
    }

    #[test]
    fn kb_forest_tree_without_nodes_is_an_error() {
        rejected("forest-tree-without-nodes.json", "has no nodes");
    }

    #[test]
    fn kb_forest_without_trees_is_an_error() {
        rejected("forest-without-trees.json", "no trees");
    }

    #[test]
    fn kb_forest_without_classes_is_an_error() {
        rejected("forest-without-classes.json", "no classes");
    }
}

mod mcap_regressions {
    /// The `mcap` fuzzer's crash: a record inside a compressed chunk of our Foxglove export
    /// whose length decompressed to ~1.5 * 10^19 made the mcap crate panic (capacity overflow)
    /// allocating it; it is an error naming the record and its length.
    #[test]
    fn mcap_record_in_a_chunk_with_a_huge_length_is_an_error() {
        let path = super::fuzz_dir().join("regressions/mcap/chunk-record-with-huge-length.mcap");
        let bytes = std::fs::read(path).expect("regression input");
        let e = qftr_scenarios::recordings::mcap_in::read_mcap_bytes(&bytes, "r.mcap")
            .expect_err("a corrupt record")
            .to_string();
        assert!(
            e.starts_with("r.mcap: the record after message ")
                && e.contains("length exceeds limit"),
            "{e}"
        );
        super::props::mcap(&bytes);
    }
}

/// The `mcap` fuzzer's second crash: a top-level record length of nearly 2^64 made the
/// chunk-size walk's next offset overflow (a panic with overflow checks, a wrapped offset
/// without); the file is an error naming the record.
#[test]
fn mcap_record_length_overflowing_the_offset_is_an_error() {
    let path = fuzz_dir().join("regressions/mcap/record-length-overflowing-the-offset.mcap");
    let bytes = std::fs::read(path).expect("regression input");
    let e = qftr_scenarios::recordings::mcap_in::read_mcap_bytes(&bytes, "r.mcap")
        .expect_err("a corrupt record length")
        .to_string();
    assert!(e.starts_with("r.mcap: "), "{e}");
    props::mcap(&bytes);
}

mod ros_map_seeds {
    //! The `ros_map` seeds are maps `map_server` reads: the tiny PNG one (written by
    //! `fuzz/seeds/ros_map.py`, every PNG row filter) reads to the pixels it was written with.
    use qftr_sim::Cell;

    fn read_seed(name: &str) -> qftr_sim::MapRaster {
        let data = std::fs::read(super::fuzz_dir().join("corpus/ros_map").join(name)).unwrap();
        let nul = data.iter().position(|&b| b == 0).unwrap();
        let dir = tempfile::tempdir().unwrap();
        std::fs::write(dir.path().join("map.yaml"), &data[..nul]).unwrap();
        std::fs::write(dir.path().join("tiny.png"), &data[nul + 1..]).unwrap();
        qftr_scenarios::scenario::ros_map::read_map(&dir.path().join("map.yaml")).unwrap()
    }

    #[test]
    fn ros_map_png_seeds_read_to_their_pixels() {
        for name in ["seed-tiny-png", "seed-tiny-png-negate"] {
            let g = read_seed(name);
            assert_eq!((g.width, g.height), (8, 6), "{name}");
            // Rows bottom first: the image's top row (a wall) is row 5; pixel (0, 4) of the
            // image is row 1; pixel (3, 2), grey 205, is unknown.
            let at = |i: usize, j: usize| g.cells[j * 8 + i];
            assert!((0..8).all(|i| at(i, 5) == Cell::Occupied), "{name}");
            assert_eq!(at(0, 1), Cell::Occupied, "{name}");
            assert_eq!(at(3, 3), Cell::Unknown, "{name}");
            let occupied = g.cells.iter().filter(|c| **c == Cell::Occupied).count();
            let unknown = g.cells.iter().filter(|c| **c == Cell::Unknown).count();
            assert_eq!((occupied, unknown), (9, 1), "{name}");
        }
    }
}
