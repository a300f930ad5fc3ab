//! ROS `map_server` maps as floor plans: the YAML file (`image`, `resolution`, `origin`,
//! `negate`, `occupied_thresh`, `free_thresh`, optional `mode`) and its PGM or PNG image,
//! read as `map_server` reads them: a pixel's occupancy is `p = (255 - v) / 255` (`v / 255`
//! with `negate: 1`); `p > occupied_thresh` is occupied, `p < free_thresh` free, anything
//! between unknown. The image's top row is the map's far edge (`y` grows upwards from
//! `origin`, the lower-left pixel's corner). The map's yaw must be 0 (a rotated map is rare and
//! the simulator's frame is the map's).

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

/// The YAML of a ROS map.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct MapYaml {
    image: String,
    resolution: f64,
    origin: Vec<f64>,
    #[serde(default)]
    negate: i64,
    occupied_thresh: f64,
    free_thresh: f64,
    #[serde(default)]
    mode: Option<String>,
}

/// Most pixels a map may have (4 million: 100 m x 100 m at 5 cm, 2 km x 2 km at 1 m).
const MAX_PIXELS: u64 = 4_000_000_000 / 1000;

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
    if m.negate != 0 && m.negate != 1 {
        return Err(err(
            yaml,
            "negate",
            format!("must be 0 or 1, got {}", m.negate),
        ));
    }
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
    if let Some(mode) = &m.mode
        && !["trinary", "scale", "raw"].contains(&mode.as_str())
    {
        return Err(err(
            yaml,
            "mode",
            format!("must be trinary, scale or raw, got {mode}"),
        ));
    }
    let image = yaml.parent().unwrap_or(Path::new("")).join(&m.image);
    let bad = |e: &dyn std::fmt::Display| err(yaml, "image", format!("{}: {e}", image.display()));
    let mut reader = image::io::Reader::open(&image).map_err(|e| bad(&e))?;
    // The decoder may allocate no more than a map of MAX_PIXELS needs (4 bytes a pixel for
    // the widest colour type decoded, and some slack): a header claiming a huge image is an
    // error before any buffer is made.
    let mut limits = image::io::Limits::default();
    limits.max_alloc = Some(MAX_PIXELS * 4 + (1 << 20));
    reader.limits(limits);
    let img = reader.decode().map_err(|e| bad(&e))?.to_luma8();
    let (w, h) = (img.width() as usize, img.height() as usize);
    if w == 0 || h == 0 || (w as u64) * (h as u64) > MAX_PIXELS {
        return Err(err(
            yaml,
            "image",
            format!("{}: {w} x {h} pixels (1 to {MAX_PIXELS})", image.display()),
        ));
    }
    let mut cells = Vec::with_capacity(w * h);
    // Bottom row first: the image's last row.
    for j in (0..h).rev() {
        for i in 0..w {
            let v = f64::from(img.get_pixel(i as u32, j as u32).0[0]);
            let p = if m.negate == 1 {
                v / 255.0
            } else {
                (255.0 - v) / 255.0
            };
            cells.push(if p > m.occupied_thresh {
                Cell::Occupied
            } else if p < m.free_thresh {
                Cell::Free
            } else {
                Cell::Unknown
            });
        }
    }
    Ok(MapRaster {
        resolution: m.resolution,
        origin: [m.origin[0], m.origin[1]],
        width: w,
        height: h,
        cells,
    })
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
            (YAML.replace("negate: 0", "negate: 0\ncolour: red"), "line"),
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
