//! ROS `map_server` maps as floor plans: the YAML file (`image`, `resolution`, `origin`,
//! `negate`, `occupied_thresh`, `free_thresh`, optional `mode`) and its PGM or PNG image,
//! read as nav2's `map_io` (and ROS 1's `map_server`) read them:
//! - a pixel's shade is the mean of its red, green and blue (0 black, 1 white) and its
//!   occupancy `p = 1 - shade` (`shade` with `negate: 1`);
//! - `trinary` (the default): `p > occupied_thresh` is occupied, `p < free_thresh` free,
//!   anything between unknown;
//! - `scale`: the same, and a pixel that is not opaque is unknown;
//! - `raw`: the pixel's value `round(shade * 255)` is the occupancy in percent (0 to 100,
//!   anything above unknown), read against the thresholds as `p = value / 100`.
//!
//! Keys the map server does not read (another tool's `elevation_image`, say) are ignored, as
//! the map server ignores them; `mode` is read in any case and `negate` as 0 / 1 or false /
//! true. The image's top row is the map's far edge (`y` grows upwards from `origin`, the
//! lower-left pixel's corner). The map's yaw must be 0 (a rotated map is rare and the
//! simulator's frame is the map's). An unknown border wider than [`UNKNOWN_BORDER_M`] is cut
//! ([`cut_unknown_border`]): nothing in it is walkable or stops a beam.

use std::path::{Path, PathBuf};

use qftr_sim::{Cell, MapRaster};
use serde::Deserialize;

/// Why a map could not be read: the file and the field at fault.
#[derive(Debug, thiserror::Error, Clone, PartialEq)]
#[error("{}: {field}: {reason}", file.display())]
pub struct MapError {
    /// The YAML file (or the image it names).
    pub file: PathBuf,
    /// The field (`resolution`, `image`, ...; `line N` for a YAML syntax error).
    pub field: String,
    /// What is wrong.
    pub reason: String,
}

/// The YAML of a ROS map (the keys the map server reads; others are ignored).
#[derive(Debug, Deserialize)]
struct MapYaml {
    image: String,
    resolution: f64,
    origin: Vec<f64>,
    #[serde(default)]
    negate: Negate,
    occupied_thresh: f64,
    free_thresh: f64,
    #[serde(default)]
    mode: Option<String>,
}

/// `negate`: the map server reads an integer; hand-written files say `true` or `false` too.
#[derive(Debug, Deserialize)]
#[serde(untagged)]
enum Negate {
    Int(i64),
    Bool(bool),
    /// Anything else, refused with the key named.
    Other(serde_yaml_ng::Value),
}

impl Default for Negate {
    fn default() -> Self {
        Negate::Int(0)
    }
}

/// A decoded map image: grey as decoded, anything else as RGBA.
enum Pixels {
    Grey(image::GrayImage),
    Colour(image::RgbaImage),
}

/// How pixel values become occupancy (the YAML's `mode`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Mode {
    Trinary,
    Scale,
    Raw,
}

/// The cell of a pixel (`rgba`) under `mode`, as the map server reads it (see the module's
/// documentation).
fn cell_of(rgba: [u8; 4], mode: Mode, negate: bool, occupied: f64, free: f64) -> Cell {
    let [r, g, b, a] = rgba;
    let shade = (f64::from(r) + f64::from(g) + f64::from(b)) / 3.0 / 255.0;
    let p = match mode {
        Mode::Raw => {
            let percent = (shade * 255.0).round();
            if percent > 100.0 {
                return Cell::Unknown;
            }
            percent / 100.0
        }
        Mode::Scale if a != u8::MAX => return Cell::Unknown,
        _ if negate => shade,
        _ => 1.0 - shade,
    };
    if p > occupied {
        Cell::Occupied
    } else if p < free {
        Cell::Free
    } else {
        Cell::Unknown
    }
}

/// Most pixels a map may have (4096 x 4096: gmapping's default grid of 4000 x 4000 cells,
/// 200 m x 200 m at 5 cm, fits).
const MAX_PIXELS: u64 = 4096 * 4096;

/// Unknown border kept around a map's known cells, metres: a map server's fixed-size grid
/// (gmapping's 200 m square round a 50 m building) is cut to its known part and this much
/// around it. At least the widest `map.close_m` (2 m), so that cleaning a map sees the same
/// cells cut or not.
pub const UNKNOWN_BORDER_M: f64 = 2.0;

/// `raster` cut to its known (free or occupied) cells and [`UNKNOWN_BORDER_M`] of unknown
/// around them, the origin moved by the cells cut; as it is when its unknown border is
/// narrower or it knows no cell.
pub fn cut_unknown_border(raster: MapRaster) -> MapRaster {
    let (w, h) = (raster.width, raster.height);
    let known = |i: usize, j: usize| raster.cells[j * w + i] != Cell::Unknown;
    let Some(j_lo) = (0..h).find(|&j| (0..w).any(|i| known(i, j))) else {
        return raster;
    };
    let j_hi = (0..h)
        .rev()
        .find(|&j| (0..w).any(|i| known(i, j)))
        .unwrap_or(j_lo);
    let i_lo = (0..w)
        .find(|&i| (j_lo..=j_hi).any(|j| known(i, j)))
        .unwrap_or(0);
    let i_hi = (0..w)
        .rev()
        .find(|&i| (j_lo..=j_hi).any(|j| known(i, j)))
        .unwrap_or(w - 1);
    let margin = (UNKNOWN_BORDER_M / raster.resolution).ceil() as usize;
    let (i0, i1) = (i_lo.saturating_sub(margin), (i_hi + margin).min(w - 1));
    let (j0, j1) = (j_lo.saturating_sub(margin), (j_hi + margin).min(h - 1));
    if (i0, j0, i1, j1) == (0, 0, w - 1, h - 1) {
        return raster;
    }
    let cells = (j0..=j1)
        .flat_map(|j| raster.cells[j * w + i0..=j * w + i1].iter().copied())
        .collect();
    MapRaster {
        resolution: raster.resolution,
        origin: [
            raster.origin[0] + i0 as f64 * raster.resolution,
            raster.origin[1] + j0 as f64 * raster.resolution,
        ],
        width: i1 - i0 + 1,
        height: j1 - j0 + 1,
        cells,
    }
}

/// Reads the ROS map whose YAML is `yaml`.
pub fn read_map(yaml: &Path) -> Result<MapRaster, MapError> {
    let err = |file: &Path, field: &str, reason: String| MapError {
        file: file.to_path_buf(),
        field: field.into(),
        reason,
    };
    let text = std::fs::read_to_string(yaml).map_err(|e| err(yaml, "file", e.to_string()))?;
    let m: MapYaml = serde_yaml_ng::from_str(&text).map_err(|e| {
        let field = match e.location() {
            Some(l) => format!("line {}", l.line()),
            None => "yaml".into(),
        };
        err(yaml, &field, format!("not a ROS map YAML: {e}"))
    })?;
    if !(m.resolution.is_finite() && m.resolution > 0.0 && m.resolution <= 10.0) {
        return Err(err(
            yaml,
            "resolution",
            format!("must be in (0, 10] m per pixel, got {}", m.resolution),
        ));
    }
    if m.origin.len() != 3 || m.origin.iter().any(|v| !v.is_finite()) {
        return Err(err(
            yaml,
            "origin",
            format!(
                "must be [x, y, yaw], three finite numbers, got {:?}",
                m.origin
            ),
        ));
    }
    if m.origin[2].abs() > 1e-9 {
        return Err(err(
            yaml,
            "origin",
            format!(
                "a rotated map (yaw {}) is not supported: its yaw must be 0",
                m.origin[2]
            ),
        ));
    }
    let negate = match m.negate {
        Negate::Int(0) | Negate::Bool(false) => false,
        Negate::Int(1) | Negate::Bool(true) => true,
        Negate::Int(v) => {
            return Err(err(yaml, "negate", format!("must be 0 or 1, got {v}")));
        }
        Negate::Other(v) => {
            let v = serde_yaml_ng::to_string(&v).unwrap_or_default();
            return Err(err(
                yaml,
                "negate",
                format!("must be 0, 1, false or true, got {}", v.trim()),
            ));
        }
    };
    for (v, f) in [
        (m.occupied_thresh, "occupied_thresh"),
        (m.free_thresh, "free_thresh"),
    ] {
        if !(v.is_finite() && (0.0..=1.0).contains(&v)) {
            return Err(err(yaml, f, format!("must be in [0, 1], got {v}")));
        }
    }
    if m.free_thresh >= m.occupied_thresh {
        return Err(err(
            yaml,
            "free_thresh",
            format!(
                "must be below occupied_thresh ({}), got {}",
                m.occupied_thresh, m.free_thresh
            ),
        ));
    }
    let mode = match m.mode.as_deref().map(str::to_ascii_lowercase).as_deref() {
        None | Some("trinary") => Mode::Trinary,
        Some("scale") => Mode::Scale,
        Some("raw") => Mode::Raw,
        Some(_) => {
            return Err(err(
                yaml,
                "mode",
                format!(
                    "must be trinary, scale or raw, got {}",
                    m.mode.unwrap_or_default()
                ),
            ));
        }
    };
    let image = yaml.parent().unwrap_or(Path::new("")).join(&m.image);
    let bad = |e: &dyn std::fmt::Display| err(yaml, "image", format!("{}: {e}", image.display()));
    let mut reader = image::io::Reader::open(&image).map_err(|e| bad(&e))?;
    // The decoder may allocate no more than a map of MAX_PIXELS needs (4 bytes a pixel for
    // the widest colour type decoded, and some slack): a header claiming a huge image is an
    // error before any buffer is made.
    let mut limits = image::io::Limits::default();
    limits.max_alloc = Some(MAX_PIXELS * 4 + (1 << 20));
    reader.limits(limits);
    let img = reader.decode().map_err(|e| bad(&e))?;
    let (w, h) = (img.width() as usize, img.height() as usize);
    if w == 0 || h == 0 || (w as u64) * (h as u64) > MAX_PIXELS {
        return Err(err(
            yaml,
            "image",
            format!("{}: {w} x {h} pixels (1 to {MAX_PIXELS})", image.display()),
        ));
    }
    // A grey image (PGM, a grey PNG: what map savers write) is read as it is; a colour one
    // through a copy with its alpha.
    let pixels = match img {
        image::DynamicImage::ImageLuma8(g) => Pixels::Grey(g),
        other => Pixels::Colour(other.into_rgba8()),
    };
    let pixel = |i: u32, j: u32| match &pixels {
        Pixels::Grey(g) => {
            let v = g.get_pixel(i, j).0[0];
            [v, v, v, u8::MAX]
        }
        Pixels::Colour(c) => c.get_pixel(i, j).0,
    };
    let mut cells = Vec::with_capacity(w * h);
    // Bottom row first: the image's last row.
    for j in (0..h).rev() {
        for i in 0..w {
            cells.push(cell_of(
                pixel(i as u32, j as u32),
                mode,
                negate,
                m.occupied_thresh,
                m.free_thresh,
            ));
        }
    }
    Ok(cut_unknown_border(MapRaster {
        resolution: m.resolution,
        origin: [m.origin[0], m.origin[1]],
        width: w,
        height: h,
        cells,
    }))
}

/// Writes `raster` as a ROS map, `STEM.yaml` and `STEM.png` in `dir`, as `map_saver` writes
/// one: occupied 0, free 254, unknown 205, `negate: 0`, `occupied_thresh: 0.65`,
/// `free_thresh: 0.196`; [`read_map`] reads it back cell for cell. Returns the YAML's path.
pub fn write_map(raster: &MapRaster, dir: &Path, stem: &str) -> Result<PathBuf, MapError> {
    let yaml = dir.join(format!("{stem}.yaml"));
    let png = dir.join(format!("{stem}.png"));
    let err = |file: &Path, e: &dyn std::fmt::Display| MapError {
        file: file.to_path_buf(),
        field: "file".into(),
        reason: e.to_string(),
    };
    let (w, h) = (raster.width, raster.height);
    let img = image::GrayImage::from_fn(w as u32, h as u32, |i, row| {
        // The image's top row is the map's last.
        let j = h - 1 - row as usize;
        image::Luma([match raster.cells[j * w + i as usize] {
            Cell::Occupied => 0u8,
            Cell::Free => 254,
            Cell::Unknown => 205,
        }])
    });
    img.save_with_format(&png, image::ImageFormat::Png)
        .map_err(|e| err(&png, &e))?;
    let text = format!(
        "image: {stem}.png\nresolution: {:?}\norigin: [{:?}, {:?}, 0.0]\nnegate: 0\noccupied_thresh: 0.65\nfree_thresh: 0.196\n",
        raster.resolution, raster.origin[0], raster.origin[1]
    );
    std::fs::write(&yaml, text).map_err(|e| err(&yaml, &e))?;
    Ok(yaml)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn write_map(dir: &Path, yaml: &str, pgm: &[u8]) -> PathBuf {
        std::fs::write(dir.join("m.pgm"), pgm).unwrap();
        let p = dir.join("m.yaml");
        std::fs::write(&p, yaml).unwrap();
        p
    }

    /// A 4 x 2 PGM: top row occupied, free, unknown, free; bottom row free.
    fn pgm() -> Vec<u8> {
        let mut v = b"P5\n4 2\n255\n".to_vec();
        v.extend([0u8, 254, 205, 254, 254, 254, 254, 254]);
        v
    }

    #[test]
    fn a_written_map_reads_back_cell_for_cell() {
        let dir = tempfile::tempdir().unwrap();
        let cells: Vec<Cell> = (0..35)
            .map(|k| match k % 3 {
                0 => Cell::Free,
                1 => Cell::Occupied,
                _ => Cell::Unknown,
            })
            .collect();
        let m = MapRaster {
            resolution: 0.05,
            origin: [-1.25, 3.5],
            width: 7,
            height: 5,
            cells,
        };
        let yaml = super::write_map(&m, dir.path(), "floor").unwrap();
        assert_eq!(read_map(&yaml).unwrap(), m);
    }

    const YAML: &str = "image: m.pgm\nresolution: 0.05\norigin: [-1.0, 2.0, 0.0]\nnegate: 0\noccupied_thresh: 0.65\nfree_thresh: 0.196\n";

    #[test]
    fn a_ros_map_reads_as_map_server_reads_it() {
        let dir = tempfile::tempdir().unwrap();
        let g = read_map(&write_map(dir.path(), YAML, &pgm())).unwrap();
        assert_eq!(
            (g.width, g.height, g.resolution, g.origin),
            (4, 2, 0.05, [-1.0, 2.0])
        );
        // The image's top row is the map's upper row (j = 1).
        assert_eq!(
            &g.cells[4..],
            &[Cell::Occupied, Cell::Free, Cell::Unknown, Cell::Free]
        );
        assert!(g.cells[..4].iter().all(|c| *c == Cell::Free));
        // negate: 1 turns black into free and white into occupied.
        let neg = YAML.replace("negate: 0", "negate: 1");
        let g = read_map(&write_map(dir.path(), &neg, &pgm())).unwrap();
        assert_eq!(g.cells[4], Cell::Free);
        assert_eq!(g.cells[5], Cell::Occupied);
    }

    /// Pixels read as nav2's `map_io` reads them, by hand: occupancy `1 - mean(r, g, b) / 255`.
    #[test]
    fn pixels_read_as_the_map_server_reads_them() {
        use Cell::{Free, Occupied, Unknown};
        let t = |rgba, mode, negate| cell_of(rgba, mode, negate, 0.65, 0.196);
        // map_saver's three values: 0 occupied, 254 free (p = 1/255), 205 unknown (p = 50/255
        // = 0.19608, just above free_thresh).
        assert_eq!(t([0, 0, 0, 255], Mode::Trinary, false), Occupied);
        assert_eq!(t([254, 254, 254, 255], Mode::Trinary, false), Free);
        assert_eq!(t([205, 205, 205, 255], Mode::Trinary, false), Unknown);
        assert_eq!(t([0, 0, 0, 255], Mode::Trinary, true), Free);
        // Pure green: the mean shade is 1/3, p = 2/3 > 0.65 (a luma weighting, 0.7152, would
        // give p = 0.285: unknown).
        assert_eq!(t([0, 255, 0, 255], Mode::Trinary, false), Occupied);
        // Trinary ignores alpha; scale reads a pixel that is not opaque as unknown.
        assert_eq!(t([254, 254, 254, 128], Mode::Trinary, false), Free);
        assert_eq!(t([254, 254, 254, 128], Mode::Scale, false), Unknown);
        assert_eq!(t([254, 254, 254, 255], Mode::Scale, false), Free);
        // Raw: the value is the occupancy in percent; above 100 unknown; negate not applied.
        for (v, cell) in [
            (0, Free),
            (19, Free),
            (20, Unknown),
            (65, Unknown),
            (66, Occupied),
            (100, Occupied),
            (101, Unknown),
            (255, Unknown),
        ] {
            assert_eq!(t([v, v, v, 255], Mode::Raw, false), cell, "raw {v}");
            assert_eq!(t([v, v, v, 255], Mode::Raw, true), cell, "raw {v}, negate");
        }
    }

    /// What other tools write into a map's YAML loads: keys the map server does not read,
    /// `negate: true`, a capitalised mode; a colour PNG with alpha in `scale` mode.
    #[test]
    fn maps_other_tools_write_load() {
        let dir = tempfile::tempdir().unwrap();
        let png = dir.path().join("c.png");
        let mut img = image::RgbaImage::new(3, 1);
        img.put_pixel(0, 0, image::Rgba([0, 0, 0, 255]));
        img.put_pixel(1, 0, image::Rgba([254, 254, 254, 255]));
        img.put_pixel(2, 0, image::Rgba([254, 254, 254, 0]));
        img.save(&png).unwrap();
        let yaml = dir.path().join("c.yaml");
        std::fs::write(
            &yaml,
            "image: c.png\nmode: Scale\nresolution: 0.1\norigin: [0, 0, 0]\nnegate: false\n\
             occupied_thresh: 0.65\nfree_thresh: 0.25\nelevation_image: e.pgm\nmin_height: -1.2\n",
        )
        .unwrap();
        let g = read_map(&yaml).unwrap();
        assert_eq!(g.cells, [Cell::Occupied, Cell::Free, Cell::Unknown]);
        assert_eq!((g.width, g.height, g.origin), (3, 1, [0.0, 0.0]));
        // negate: true, in trinary mode (alpha ignored).
        let text = std::fs::read_to_string(&yaml).unwrap();
        std::fs::write(
            &yaml,
            text.replace("negate: false", "negate: true")
                .replace("mode: Scale", "mode: TRINARY"),
        )
        .unwrap();
        let g = read_map(&yaml).unwrap();
        assert_eq!(g.cells, [Cell::Free, Cell::Occupied, Cell::Occupied]);
    }

    /// A fixed-size grid that knows a small part of itself is cut to that part and 2 m round
    /// it, each cell where it was in the world; one with a narrower border is as read.
    #[test]
    fn an_unknown_border_is_cut_to_two_metres() {
        // 200 x 150 cells of 0.05 m, unknown but for a 3 x 2 block at i 100..103, j 60..62.
        let (w, h) = (200, 150);
        let mut cells = vec![Cell::Unknown; w * h];
        for j in 60..62 {
            for i in 100..103 {
                cells[j * w + i] = if i == 101 { Cell::Occupied } else { Cell::Free };
            }
        }
        let big = MapRaster {
            resolution: 0.05,
            origin: [-5.0, -3.0],
            width: w,
            height: h,
            cells,
        };
        let cut = cut_unknown_border(big.clone());
        // 40 cells (2 m) of border: i 60..=142, j 20..=101.
        assert_eq!((cut.width, cut.height), (83, 82));
        assert!((cut.origin[0] - (-5.0 + 60.0 * 0.05)).abs() < 1e-12);
        assert!((cut.origin[1] - (-3.0 + 20.0 * 0.05)).abs() < 1e-12);
        for j in 0..cut.height {
            for i in 0..cut.width {
                assert_eq!(
                    cut.cells[j * cut.width + i],
                    big.cells[(j + 20) * w + i + 60]
                );
            }
        }
        assert_eq!(cut.cells.iter().filter(|c| **c != Cell::Unknown).count(), 6);
        // Cut again: nothing changes; nor does a map that knows nothing.
        assert_eq!(cut_unknown_border(cut.clone()), cut);
        let blank = MapRaster {
            cells: vec![Cell::Unknown; w * h],
            ..big
        };
        assert_eq!(cut_unknown_border(blank.clone()), blank);
    }

    /// A 20-byte PGM whose header claims 16000 x 16000 pixels is refused by the decoder's
    /// allocation limit, before a 256 MB buffer is made, with the `image` field named.
    #[test]
    fn an_image_claiming_a_huge_size_is_an_error_before_any_buffer() {
        let dir = tempfile::tempdir().unwrap();
        let mut huge = b"P5\n16000 16000\n255\n".to_vec();
        huge.extend([0u8; 64]);
        let e = read_map(&write_map(dir.path(), YAML, &huge)).unwrap_err();
        assert_eq!(e.field, "image", "{e}");
        assert!(e.to_string().contains("m.pgm"), "{e}");
        // Refused for its size, not for the missing pixels a full decode would find.
        assert!(e.reason.to_lowercase().contains("limit"), "{e}");
    }

    #[test]
    fn bad_maps_name_the_file_and_the_field() {
        let dir = tempfile::tempdir().unwrap();
        let cases = [
            (
                YAML.replace("resolution: 0.05", "resolution: -1"),
                "resolution",
            ),
            (
                YAML.replace("occupied_thresh: 0.65", "occupied_thresh: 1.5"),
                "occupied_thresh",
            ),
            (
                YAML.replace("free_thresh: 0.196", "free_thresh: 0.9"),
                "free_thresh",
            ),
            (YAML.replace("[-1.0, 2.0, 0.0]", "[1.0]"), "origin"),
            (YAML.replace("m.pgm", "missing.pgm"), "image"),
            ("image: [\nresolution".to_string(), "line"),
            (YAML.replace("negate: 0", "negate: 2"), "negate"),
            (YAML.replace("negate: 0", "negate: 0\nmode: fuzzy"), "mode"),
            (YAML.replace("negate: 0", "negate: maybe"), "negate"),
        ];
        for (yaml, field) in cases {
            let e = read_map(&write_map(dir.path(), &yaml, &pgm())).unwrap_err();
            assert!(e.field.starts_with(field), "{field}: {e}");
            let text = e.to_string();
            assert!(text.contains("m.yaml"), "{text}");
        }
        let e = read_map(&dir.path().join("none.yaml")).unwrap_err();
        assert!(e.to_string().contains("none.yaml"), "{e}");
        // A corrupt image.
        let e = read_map(&write_map(dir.path(), YAML, b"P5\n4 2\n255\nxx")).unwrap_err();
        assert_eq!(e.field, "image", "{e}");
    }
}
