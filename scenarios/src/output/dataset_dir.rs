//! `qftr simulate`'s folder: `scans.clf`, `truth.jsonl`, `manifest.json`, and on request
//! `drow/` and `dataset.mcap`, written atomically.
//!
//! Everything is written into a hidden staging folder beside the destination, which is put in
//! place only when every file is complete ([`crate::output::staged`]): an interrupted or failed run
//! leaves no partial dataset. An existing destination is replaced only when it is empty or a
//! dataset (it has a `manifest.json`).

use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::Path;

use qftr_core::scan::{Pose2, normalize_angle};
use qftr_sim::Simulation;

use crate::error::{ScenarioError, werr};
use crate::formats::carmen::CarmenWriter;
use crate::formats::drow::{DrowOptions, DrowWriter, NAMING};
use crate::formats::foxglove::McapExporter;
use crate::formats::rig::rig_of;
use crate::formats::truth::frame_lines;
use crate::output::format::Format;
use crate::output::manifest::{MANIFEST, Manifest, write_manifest};
use crate::output::staged::StagedDir;
use crate::scenario::{Scenario, effective_laser, expected_frames};

fn create(path: &Path) -> Result<BufWriter<File>, ScenarioError> {
    Ok(BufWriter::with_capacity(
        1 << 16,
        File::create(path).map_err(werr(path))?,
    ))
}

/// Simulates `s` with `seed` and writes the dataset folder `out` in `formats`
/// (`progress(done, total)` after every frame). Returns the manifest written.
///
/// The files are written as the simulation runs (memory does not grow with the run's length)
/// into a hidden staging folder beside `out` ([`StagedDir`]), which replaces
/// `out` only when every file is complete.
pub fn write_dataset_dir(
    s: &Scenario,
    seed: u64,
    out: &Path,
    formats: &[Format],
    progress: &mut dyn FnMut(usize, usize),
) -> Result<Manifest, ScenarioError> {
    let staged = StagedDir::new(out, MANIFEST)?;
    let manifest = write_into(s, seed, staged.path(), formats, progress)
        .map_err(|e| staged.public_error(e))?;
    staged.commit()?;
    Ok(manifest)
}

fn write_into(
    s: &Scenario,
    seed: u64,
    dir: &Path,
    formats: &[Format],
    progress: &mut dyn FnMut(usize, usize),
) -> Result<Manifest, ScenarioError> {
    let start = std::time::Instant::now();
    let mut sim = Simulation::new(&s.sim, seed)?;
    let setup_s = start.elapsed().as_secs_f64();
    let rig_mounts = sim.rig();
    let rig = rig_of(&sim);
    // The configuration simulated: a `mix` scenario draws its sensors per seed, so the rig's
    // heights and noise are the drawn ones, not the file's.
    let drawn = sim.config().clone();
    let accuracy: Vec<f64> = drawn
        .rig
        .iter()
        .map(|r| effective_laser(&drawn, r).range_noise_sd_m)
        .collect();
    let mut files = Vec::new();

    let carmen = formats.contains(&Format::Carmen);
    let clf_path = dir.join("scans.clf");
    let truth_path = dir.join("truth.jsonl");
    let mut clf = None;
    let mut truth = None;
    if carmen {
        let mut w = CarmenWriter::new(create(&clf_path)?);
        let mut header = format!(
            "qftr simulate: scenario {} seed {seed} (qftr {})\n\
             ROBOTLASERk is rig laser k-1 (CARMEN laser ids: 1 front, 2 rear); poses in the odometry frame; TRUEPOS: true pose (world) then odometry\n\
             ranges >= max_range mean no return; readings below min_range are invalid (REP 117)",
            s.name,
            env!("CARGO_PKG_VERSION")
        );
        for (e, r) in rig.iter().zip(&drawn.rig) {
            let l = effective_laser(&drawn, r);
            header.push_str(&format!(
                "\n{}: {} x {} y {} yaw_deg {} height {} fov_deg {} resolution_deg {} rate_hz {} min_range {} max_range {}",
                e.message, e.name, r.x_m, r.y_m, r.yaw_deg, r.height_m, r.fov_deg, l.resolution_deg, l.rate_hz, l.min_range_m, l.max_range_m
            ));
        }
        w.comment(&header).map_err(werr(&clf_path))?;
        clf = Some(w);
        truth = Some(create(&truth_path)?);
        files.push("scans.clf".to_string());
        files.push("truth.jsonl".to_string());
    }
    let mut drow = Vec::new();
    for (format, folder, resample) in [
        (Format::Drow, "drow", false),
        (Format::Drow450, "drow-450", true),
    ] {
        if formats.contains(&format) {
            let options = DrowOptions { resample, every: 1 };
            let d = DrowWriter::create(&dir.join(folder), folder, &s.name, seed, &rig, options)?;
            files.extend(d.files());
            drow.push(d);
        }
    }
    let mut mcap = if formats.contains(&Format::Mcap) {
        files.push("dataset.mcap".to_string());
        Some(McapExporter::create(
            &dir.join("dataset.mcap"),
            &rig,
            &sim.scene(),
        )?)
    } else {
        None
    };

    let total = expected_frames(s);
    let mut scans = 0;
    let mut frames = 0;
    let mut prev: Option<(f64, Pose2)> = None;
    while let Some(frame) = sim.next_frame() {
        let (tv, rv) = match prev {
            Some((t0, p0)) if frame.time > t0 => {
                let dt = frame.time - t0;
                let (dx, dy) = (frame.odom.x - p0.x, frame.odom.y - p0.y);
                let along = dx * p0.theta.cos() + dy * p0.theta.sin();
                (
                    along / dt,
                    normalize_angle(frame.odom.theta - p0.theta) / dt,
                )
            }
            _ => (0.0, 0.0),
        };
        prev = Some((frame.time, frame.odom));
        if let (Some(w), Some(t)) = (clf.as_mut(), truth.as_mut()) {
            let e = werr(&clf_path);
            w.odom(frame.odom, tv, rv, frame.time).map_err(&e)?;
            w.truepos(frame.true_pose, frame.odom, frame.time)
                .map_err(&e)?;
            for scan in &frame.scans {
                let mount = rig_mounts.get(scan.laser).copied().unwrap_or_default();
                let laser_pose = frame.odom.compose(&mount.pose());
                let acc = accuracy.get(scan.laser).copied().unwrap_or(0.0);
                w.robot_laser(scan, frame.odom, laser_pose, acc, tv, rv)
                    .map_err(&e)?;
            }
            for line in frame_lines(&frame, scans) {
                // Straight into the buffered file: no string of the line in between.
                serde_json::to_writer(&mut *t, &line).map_err(|e| werr(&truth_path)(e.into()))?;
                t.write_all(b"\n").map_err(werr(&truth_path))?;
            }
        }
        for d in &mut drow {
            d.frame(&frame, scans)?;
        }
        if let Some(m) = mcap.as_mut() {
            m.frame(&frame, &rig)?;
        }
        scans += frame.scans.len();
        frames += 1;
        progress(frames, total.max(frames));
    }
    if let Some(w) = clf {
        w.into_inner()
            .map_err(werr(&clf_path))?
            .into_inner()
            .map_err(|e| werr(&clf_path)(e.into_error()))?
            .sync_all()
            .map_err(werr(&clf_path))?;
    }
    if let Some(t) = truth {
        t.into_inner()
            .map_err(|e| werr(&truth_path)(e.into_error()))?
            .sync_all()
            .map_err(werr(&truth_path))?;
    }
    let mut drow_sequences = Vec::new();
    for d in drow {
        drow_sequences.extend(d.finish()?);
    }
    if let Some(m) = mcap {
        m.finish()?;
    }
    files.push(MANIFEST.to_string());
    let manifest = Manifest {
        scenario: s.clone(),
        seed,
        version: env!("CARGO_PKG_VERSION").to_string(),
        simulated_s: sim.duration_s(),
        wall_s: start.elapsed().as_secs_f64(),
        setup_s,
        scans,
        frames,
        rig,
        files,
        drow_naming: (!drow_sequences.is_empty()).then(|| NAMING.to_string()),
        drow: drow_sequences,
    };
    write_manifest(dir, &manifest)?;
    Ok(manifest)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::output::staged::folder_path;
    use crate::{build_dataset, builtin, dataset_from_dir};
    use std::path::PathBuf;

    fn files(dir: &Path) -> Vec<(String, Vec<u8>)> {
        let mut out = Vec::new();
        let mut stack = vec![dir.to_path_buf()];
        while let Some(d) = stack.pop() {
            for e in std::fs::read_dir(&d).unwrap() {
                let p = e.unwrap().path();
                if p.is_dir() {
                    stack.push(p);
                } else if p.file_name().unwrap() != MANIFEST {
                    out.push((
                        p.strip_prefix(dir).unwrap().display().to_string(),
                        std::fs::read(&p).unwrap(),
                    ));
                }
            }
        }
        out.sort();
        out
    }

    #[test]
    fn same_seed_same_bytes_and_the_folder_gives_the_in_memory_dataset() {
        let s = builtin("quick").unwrap();
        let tmp = tempfile::tempdir().unwrap();
        let all = [Format::Carmen, Format::Drow, Format::Mcap];
        let (a, b, c) = (
            tmp.path().join("a"),
            tmp.path().join("b"),
            tmp.path().join("c"),
        );
        let ma = write_dataset_dir(&s, 3, &a, &all, &mut |_, _| {}).unwrap();
        let mb = write_dataset_dir(&s, 3, &b, &all, &mut |_, _| {}).unwrap();
        write_dataset_dir(&s, 4, &c, &[Format::Carmen], &mut |_, _| {}).unwrap();
        assert_eq!(files(&a), files(&b));
        assert_eq!(
            Manifest {
                wall_s: 0.0,
                setup_s: 0.0,
                ..ma.clone()
            },
            Manifest {
                wall_s: 0.0,
                setup_s: 0.0,
                ..mb
            }
        );
        assert_ne!(
            std::fs::read(a.join("scans.clf")).unwrap(),
            std::fs::read(c.join("scans.clf")).unwrap()
        );
        // Nothing but the destinations is left in the parent.
        let names: Vec<String> = std::fs::read_dir(tmp.path())
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .collect();
        assert_eq!(names.len(), 3, "{names:?}");
        // Every file the manifest lists exists.
        for f in &ma.files {
            assert!(a.join(f).is_file(), "{f}");
        }
        let from_dir = dataset_from_dir(&a, &mut |_, _| {}).unwrap();
        let in_memory = build_dataset(&s, 3, &mut |_, _| {}).unwrap();
        assert!(in_memory.dataset.moving() > 0 && in_memory.dataset.static_count() > 0);
        assert_eq!(from_dir, in_memory);
        // Rewriting an existing dataset replaces it.
        write_dataset_dir(&s, 4, &a, &[Format::Carmen], &mut |_, _| {}).unwrap();
        assert_eq!(
            std::fs::read(a.join("scans.clf")).unwrap(),
            std::fs::read(c.join("scans.clf")).unwrap()
        );
        assert!(!a.join("dataset.mcap").exists());
    }

    #[test]
    fn folder_paths_name_their_folder() {
        assert_eq!(folder_path(Path::new("d/.")), PathBuf::from("d"));
        assert_eq!(folder_path(Path::new("./a/./b/")), PathBuf::from("a/b"));
        let here = std::env::current_dir().unwrap();
        let dot = folder_path(Path::new("."));
        assert!(dot.is_absolute() && dot.file_name().is_some(), "{dot:?}");
        assert_eq!(
            std::fs::canonicalize(&dot).unwrap(),
            std::fs::canonicalize(&here).unwrap()
        );
        let s = builtin("quick").unwrap();
        let tmp = tempfile::tempdir().unwrap();
        let out = tmp.path().join("d").join(".");
        write_dataset_dir(&s, 1, &out, &[Format::Carmen], &mut |_, _| {}).unwrap();
        assert!(tmp.path().join("d").join(MANIFEST).is_file());
        // Only the folder: no temporary left beside it.
        assert_eq!(std::fs::read_dir(tmp.path()).unwrap().count(), 1);
    }

    #[test]
    fn a_folder_that_is_not_a_dataset_is_never_overwritten() {
        let s = builtin("quick").unwrap();
        let tmp = tempfile::tempdir().unwrap();
        let d = tmp.path().join("precious");
        std::fs::create_dir(&d).unwrap();
        std::fs::write(d.join("thesis.tex"), "x").unwrap();
        let e = write_dataset_dir(&s, 1, &d, &[Format::Carmen], &mut |_, _| {}).unwrap_err();
        assert!(e.is_input() && e.to_string().contains("refusing"), "{e}");
        assert_eq!(std::fs::read_dir(&d).unwrap().count(), 1);
        assert_eq!(std::fs::read_dir(tmp.path()).unwrap().count(), 1);
    }

    #[test]
    fn a_hand_edited_manifest_is_rejected() {
        let s = builtin("quick").unwrap();
        let tmp = tempfile::tempdir().unwrap();
        let d = tmp.path().join("d");
        let mut m = write_dataset_dir(&s, 1, &d, &[Format::Carmen], &mut |_, _| {}).unwrap();
        m.scenario.sim.crowd.people = 1_000_000;
        std::fs::write(d.join(MANIFEST), serde_json::to_string(&m).unwrap()).unwrap();
        let e = crate::dataset_from_dir(&d, &mut |_, _| {}).unwrap_err();
        assert!(
            e.is_input()
                && e.to_string().contains("manifest.json")
                && e.to_string().contains("crowd.people"),
            "{e}"
        );
        std::fs::write(d.join(MANIFEST), "{\n  \"seed\": 1,\n  oops\n}").unwrap();
        let e = crate::dataset_from_dir(&d, &mut |_, _| {}).unwrap_err();
        assert!(
            e.is_input() && e.to_string().contains("manifest.json:3"),
            "{e}"
        );
    }

    #[test]
    fn the_mcap_file_has_every_channel() {
        let s = builtin("quick").unwrap();
        let tmp = tempfile::tempdir().unwrap();
        let d = tmp.path().join("m");
        let m = write_dataset_dir(&s, 1, &d, &[Format::Mcap], &mut |_, _| {}).unwrap();
        let summary = crate::formats::foxglove::summarize(&d.join("dataset.mcap")).unwrap();
        let topics: Vec<&str> = summary.iter().map(|(t, _, _)| t.as_str()).collect();
        assert_eq!(
            topics,
            [
                "/laser/front",
                "/laser/rear",
                "/tf",
                "/robot/true_pose",
                "/robot/odom_pose",
                "/people",
                "/scene"
            ]
        );
        for (topic, schema, n) in &summary {
            let expected = match topic.as_str() {
                "/scene" => 1,
                t if t.starts_with("/laser/") => m.scans / 2,
                _ => m.frames,
            };
            assert_eq!(*n, expected, "{topic}");
            assert!(schema.starts_with("foxglove."), "{schema}");
        }
        assert!(!d.join("scans.clf").exists());
    }
}
