//! The formats of a `qftr simulate` folder (`--format carmen,drow,drow-450,mcap`).

use serde::{Deserialize, Serialize};

/// The output formats of `qftr simulate --format`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Format {
    /// `scans.clf` (CARMEN log) and `truth.jsonl` (the default).
    Carmen,
    /// `drow/`: DROW-style CSV scans and person annotations, one sequence per laser, each in
    /// its laser's own beams.
    Drow,
    /// `drow-450/`: the same, every laser resampled to DROW's 450-beam layout (what DR-SPAAM's
    /// loader assumes).
    #[serde(rename = "drow-450", alias = "drow450")]
    Drow450,
    /// `dataset.mcap`: Foxglove MCAP with the official Foxglove schemas (protobuf).
    Mcap,
}

impl std::str::FromStr for Format {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        match s.trim().to_ascii_lowercase().as_str() {
            "carmen" | "clf" => Ok(Format::Carmen),
            "drow" | "csv" => Ok(Format::Drow),
            "drow-450" | "drow450" => Ok(Format::Drow450),
            "mcap" => Ok(Format::Mcap),
            other => Err(format!(
                "unknown format `{other}` (carmen, drow, drow-450, mcap)"
            )),
        }
    }
}

/// Parses a comma-separated list of formats (duplicates removed, sorted).
pub fn parse_formats(list: &str) -> Result<Vec<Format>, String> {
    let mut v = list
        .split(',')
        .filter(|s| !s.trim().is_empty())
        .map(str::parse)
        .collect::<Result<Vec<Format>, _>>()?;
    if v.is_empty() {
        return Err("no format given (carmen, drow, drow-450, mcap)".into());
    }
    v.sort();
    v.dedup();
    Ok(v)
}
