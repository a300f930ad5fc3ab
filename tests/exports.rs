//! The DROW and MCAP exports read right in their users' tools (issue 16). Before: DR-SPAAM's
//! loader failed on the first scan with a person (361 beams where it assumes 450), DROW's own
//! utilities spread 361 beams over 225 degrees and left a third of the people with no beam,
//! no return was written as 8.0 instead of DROW's 29.96, the odometry file was `.odom` where
//! DROW reads `.odom2` and held the base's pose, not the scanner's; and Foxglove drew every
//! no-return beam as a point on an 8 m arc. Here the files are read as DR-SPAAM's `DROWHandle`
//! reads them (CSV scans, `seq,` + JSON annotations, `.odom2`, its fixed 450-beam bearings) and
//! as Foxglove's 3D panel draws a `foxglove.LaserScan` (a range is a point when it lies in
//! [-inf, +inf], so only NaN is not drawn).

use crate::util::{qftr_in, text};
use qftr_scenarios::Manifest;
use qftr_scenarios::formats::drow::{DROW_LAYOUT, NO_RETURN};
use qftr_scenarios::recordings::carmen::read_log;
use std::collections::BTreeMap;
use std::path::Path;

/// `qftr simulate --scenario quick --seed SEED --format FORMATS` into `dir/d`.
fn simulate_quick(dir: &Path, seed: &str, formats: &str) -> std::path::PathBuf {
    let o = qftr_in(
        dir,
        &[
            "simulate",
            "--scenario",
            "quick",
            "--seed",
            seed,
            "--out",
            "d",
            "--format",
            formats,
            "--quiet",
        ],
    );
    assert!(o.status.success(), "{}", text(&o));
    dir.join("d")
}

/// A `.csv` as `np.genfromtxt(..., delimiter=",")`: every line the same number of numbers.
fn csv(path: &Path) -> Vec<(u32, f32, Vec<f32>)> {
    let text = std::fs::read_to_string(path).expect("csv");
    let rows: Vec<(u32, f32, Vec<f32>)> = text
        .lines()
        .map(|l| {
            let v: Vec<f64> = l.split(',').map(|x| x.parse().expect("a number")).collect();
            (
                v[0] as u32,
                v[1] as f32,
                v[2..].iter().map(|&x| x as f32).collect(),
            )
        })
        .collect();
    let n = rows[0].2.len();
    assert!(rows.iter().all(|r| r.2.len() == n), "ragged rows");
    rows
}

/// A `.wp` / `.wc` / `.wa` as `DROWHandle._load_det_file`: `seq,` then a JSON list.
fn dets(path: &Path) -> Vec<(u32, Vec<[f64; 2]>)> {
    std::fs::read_to_string(path)
        .expect("det file")
        .lines()
        .map(|l| {
            let (seq, tail) = l.split_once(',').expect("seq,");
            (
                seq.parse().expect("seq"),
                serde_json::from_str(tail).expect("JSON list of [r, phi]"),
            )
        })
        .collect()
}

/// `.odom2` as `DROWHandle._load_odom`: `seq (u4), t (f4), x, y, a (f4)`.
fn odom2(path: &Path) -> Vec<(u32, [f64; 4])> {
    std::fs::read_to_string(path)
        .expect("odom2")
        .lines()
        .map(|l| {
            let v: Vec<f64> = l.split(',').map(|x| x.parse().expect("number")).collect();
            assert_eq!(v.len(), 5, "seq,t,x,y,a");
            (v[0] as u32, [v[1], v[2], v[3], v[4]])
        })
        .collect()
}

/// Checks one DROW sequence read the DR-SPAAM way with the bearings `phi` of its beams:
/// annotations line up with scans, every annotated person has a beam near them at about
/// their range (what a wrong angle mapping breaks), no return is 29.96 and nothing lies
/// between the laser's range and it; returns (people annotated, scans).
fn check_sequence(stem: &Path, phi: &[f64], range_max: f32) -> (usize, usize) {
    let with = |ext: &str| stem.with_extension(ext);
    let scans = csv(&with("csv"));
    assert_eq!(scans[0].2.len(), phi.len(), "{}", stem.display());
    let (wp, wc, wa) = (dets(&with("wp")), dets(&with("wc")), dets(&with("wa")));
    assert!(
        wp.iter()
            .zip(&wc)
            .zip(&wa)
            .all(|((a, b), c)| a.0 == b.0 && b.0 == c.0)
    );
    // DROWHandle's id2is: every annotated seq is found, in order, among the scans.
    let mut is = 0;
    let mut people = 0;
    for (seq, persons) in &wp {
        while scans[is].0 != *seq {
            is += 1;
        }
        let ranges = &scans[is].2;
        for &[r, p] in persons {
            people += 1;
            let reach = 0.45;
            let near = ranges.iter().zip(phi).any(|(&x, &a)| {
                let (lx, ly) = (f64::from(x) * a.cos(), f64::from(x) * a.sin());
                (lx - r * p.cos()).hypot(ly - r * p.sin()) < reach
            });
            assert!(
                near,
                "{} scan {seq}: no beam within {reach} m of the person at r {r:.2} phi {:.1} deg",
                stem.display(),
                p.to_degrees()
            );
        }
    }
    let all: Vec<f32> = scans.iter().flat_map(|s| s.2.iter().copied()).collect();
    assert!(all.contains(&NO_RETURN), "no no-return beam");
    assert!(
        all.iter()
            .all(|&x| x == NO_RETURN || (x > 0.0 && x < range_max)),
        "a reading between the range and DROW's no-return value"
    );
    (people, scans.len())
}

#[test]
fn drow_export_reads_as_dr_spaam_reads_it() {
    let tmp = tempfile::tempdir().expect("tmp");
    let d = simulate_quick(tmp.path(), "3", "carmen,drow,drow-450");
    let m: Manifest =
        serde_json::from_str(&std::fs::read_to_string(d.join("manifest.json")).expect("manifest"))
            .expect("manifest parses");
    assert_eq!(m.drow.len(), 4, "two lasers, two layouts");
    let log = read_log(&d.join("scans.clf")).expect("scans.clf");
    for seq in &m.drow {
        let rig = &m.rig[seq.laser];
        let layout = seq.layout;
        let phi: Vec<f64> = if seq.resampled {
            // DR-SPAAM's get_laser_phi: linspace(-fov / 2, fov / 2, 450), 0.5 degree steps.
            let fov = 449.0 * 0.5f64.to_radians();
            (0..450)
                .map(|i| -fov / 2.0 + fov * i as f64 / 449.0)
                .collect()
        } else {
            (0..layout.beams).map(|i| layout.angle(i)).collect()
        };
        if seq.resampled {
            assert_eq!(layout, DROW_LAYOUT);
        } else {
            assert_eq!(
                (layout.beams, layout.angle_min, layout.angle_increment),
                (rig.beams, rig.angle_min, rig.angle_increment)
            );
        }
        let (people, scans) = check_sequence(&d.join(&seq.stem), &phi, rig.range_max as f32);
        assert!(people > 20, "{}: {people} people annotated", seq.stem);
        // `.odom2` holds the scanner's pose, as scans.clf's ROBOTLASER lines do.
        let lasers: Vec<_> = log.lasers.iter().filter(|l| l.laser == seq.laser).collect();
        let odom = odom2(&d.join(&seq.stem).with_extension("odom2"));
        assert_eq!((odom.len(), lasers.len()), (scans, scans));
        for (o, l) in odom.iter().zip(&lasers) {
            let [_, x, y, a] = o.1;
            let p = l.laser_pose;
            let da = qftr_core::scan::normalize_angle(a - p.theta);
            assert!(
                (x - p.x).abs() < 1e-4 && (y - p.y).abs() < 1e-4 && da.abs() < 1e-4,
                "{}: odom2 {:?} vs laser pose {p:?}",
                seq.stem,
                o.1
            );
        }
    }
    // The rear laser faces backwards: its `.odom2` heading is the base's plus pi.
    let rear = odom2(&d.join("drow/quick-s3-rear.odom2"));
    let base = &log.odom[0].pose;
    let da = qftr_core::scan::normalize_angle(rear[0].1[3] - base.theta - std::f64::consts::PI);
    assert!(da.abs() < 1e-6, "rear heading {}", rear[0].1[3]);
}

#[test]
fn mcap_export_uses_foxglove_schemas_and_hides_no_returns() {
    use foxglove::Encode;
    let tmp = tempfile::tempdir().expect("tmp");
    let d = simulate_quick(tmp.path(), "2", "carmen,mcap");
    let bytes = std::fs::read(d.join("dataset.mcap")).expect("mcap");
    let summary = mcap::Summary::read(&bytes)
        .expect("summary")
        .expect("a summary section");
    let official: BTreeMap<String, foxglove::Schema> = [
        foxglove::schemas::LaserScan::get_schema(),
        foxglove::schemas::FrameTransforms::get_schema(),
        foxglove::schemas::PoseInFrame::get_schema(),
        foxglove::schemas::SceneUpdate::get_schema(),
    ]
    .into_iter()
    .flatten()
    .map(|s| (s.name.clone(), s))
    .collect();
    assert_eq!(summary.channels.len(), 7);
    for c in summary.channels.values() {
        let s = c.schema.as_ref().expect("a schema");
        let o = &official[&s.name];
        assert_eq!(
            (
                s.encoding.as_str(),
                &s.data[..],
                c.message_encoding.as_str()
            ),
            (o.encoding.as_str(), &o.data[..], "protobuf"),
            "{}: not the official schema",
            c.topic
        );
    }
    // What Foxglove draws of each scan: the ranges in [-inf, +inf] (NaN is skipped).
    let scans = qftr_scenarios::formats::foxglove::read_laser_scans(&d.join("dataset.mcap"))
        .expect("scans");
    let log = read_log(&d.join("scans.clf")).expect("log");
    assert_eq!(scans.len(), log.lasers.len());
    let (mut drawn, mut returns, mut hidden) = (0, 0, 0);
    for ((_, _, fox), l) in scans.iter().zip(&log.lasers) {
        assert_eq!(fox.ranges.len(), l.scan.ranges.len());
        for (&f, &r) in fox.ranges.iter().zip(&l.scan.ranges) {
            let is_return = r < l.scan.range_max;
            let shown = (f64::NEG_INFINITY..=f64::INFINITY).contains(&f);
            drawn += usize::from(shown);
            returns += usize::from(is_return);
            hidden += usize::from(!is_return);
            if shown {
                assert!(is_return && (f - f64::from(r)).abs() < 1e-6);
            }
        }
    }
    assert!(hidden > 0, "no beam without a return in the run");
    assert_eq!(drawn, returns, "Foxglove would draw no-return beams");
}
