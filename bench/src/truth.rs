//! `truth.csv`, the annotated people of a real log (`scan_index,timestamp,person_id,x,y`, laser
//! frame, a header line first): with their ids per scan for CLEAR-MOT ([`crate::clear_mot`]),
//! positions only for person-level scoring ([`crate::person`]).

use crate::clear_mot::Labelled;
use std::collections::BTreeMap;
use thiserror::Error;

/// A `truth.csv` could not be read.
#[derive(Debug, Error, PartialEq)]
#[error("{file}:{line}: {reason}")]
pub struct TruthError {
    /// The file.
    pub file: String,
    /// 1-based line.
    pub line: usize,
    /// What is wrong.
    pub reason: String,
}

/// Annotated people per scan (laser frame), from `truth.csv`
/// (`scan_index,timestamp,person_id,x,y`, a header line first).
pub fn parse_truth(text: &str, file: &str) -> Result<BTreeMap<usize, Vec<[f64; 2]>>, TruthError> {
    Ok(parse_truth_ids(text, file)?
        .into_iter()
        .map(|(scan, people)| (scan, people.into_iter().map(|p| p.xy).collect()))
        .collect())
}

/// Annotated people with their ids per scan (laser frame), from `truth.csv`
/// (`scan_index,timestamp,person_id,x,y`, a header line first).
pub fn parse_truth_ids(
    text: &str,
    file: &str,
) -> Result<BTreeMap<usize, Vec<Labelled>>, TruthError> {
    let mut out: BTreeMap<usize, Vec<Labelled>> = BTreeMap::new();
    for (i, line) in text.lines().enumerate() {
        let line = line.trim();
        if line.is_empty() || (i == 0 && line.starts_with("scan_index")) {
            continue;
        }
        let err = |reason: String| TruthError {
            file: file.to_owned(),
            line: i + 1,
            reason,
        };
        let f: Vec<&str> = line.split(',').map(str::trim).collect();
        if f.len() != 5 {
            return Err(err(format!(
                "expected 5 fields (scan_index,timestamp,person_id,x,y), got {}",
                f.len()
            )));
        }
        let scan: usize = f[0]
            .parse()
            .map_err(|_| err(format!("field `scan_index`: not an index: {}", f[0])))?;
        let id: u64 = f[2]
            .parse()
            .map_err(|_| err(format!("field `person_id`: not an id: {}", f[2])))?;
        let num = |k: usize, name: &str| -> Result<f64, TruthError> {
            f[k].parse::<f64>()
                .ok()
                .filter(|v| v.is_finite())
                .ok_or_else(|| err(format!("field `{name}`: not a number: {}", f[k])))
        };
        let xy = [num(3, "x")?, num(4, "y")?];
        out.entry(scan).or_default().push(Labelled { id, xy });
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn l(id: u64, x: f64, y: f64) -> Labelled {
        Labelled { id, xy: [x, y] }
    }

    #[test]
    fn bad_truth_names_file_line_and_field() {
        let e = parse_truth(
            "scan_index,timestamp,person_id,x,y\n3,1.0,1,abc,0\n",
            "t.csv",
        )
        .unwrap_err();
        assert_eq!(e.line, 2);
        assert!(
            e.to_string().contains("t.csv:2") && e.to_string().contains("`x`"),
            "{e}"
        );
        assert!(parse_truth("1,2,3\n", "t.csv").is_err());
    }

    #[test]
    fn truth_with_ids_and_errors() {
        let t = parse_truth_ids(
            "scan_index,timestamp,person_id,x,y\n3,0.5,2,1.0,-1.0\n",
            "t.csv",
        )
        .unwrap();
        assert_eq!(t[&3], vec![l(2, 1.0, -1.0)]);
        let e = parse_truth_ids(
            "scan_index,timestamp,person_id,x,y\n3,0.5,x,1.0,-1.0\n",
            "t.csv",
        )
        .unwrap_err();
        assert_eq!((e.line, e.file.as_str()), (2, "t.csv"));
        assert!(e.reason.contains("person_id"));
    }
}
