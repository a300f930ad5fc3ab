//! What a detector is taught to find: the paper's moving objects, or every person.
//!
//! Under [`Target::Moving`] (the paper's, the default) a pattern is positive when most of its
//! beams hit the legs of people who walk (and what they push or pull); a person standing is a
//! static object. Under [`Target::People`] a pattern is positive when most of its beams hit
//! anyone's legs, walking or standing; trolleys, cases, static structure and clutter are
//! negative. A model file records the target it was learned for.

use serde::{Deserialize, Serialize};

/// The class a detector finds.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Target {
    /// Moving objects: people walking (paper Sec. I).
    #[default]
    Moving,
    /// Every person's legs, walking or standing (the authors' journal follow-up).
    People,
}

impl Target {
    /// The values as written in files and on the command line.
    pub const NAMES: [&'static str; 2] = ["moving", "people"];

    /// The name of the target.
    pub fn as_str(self) -> &'static str {
        match self {
            Target::Moving => "moving",
            Target::People => "people",
        }
    }

    /// The target named `s`, if any.
    pub fn parse(s: &str) -> Option<Target> {
        match s {
            "moving" => Some(Target::Moving),
            "people" => Some(Target::People),
            _ => None,
        }
    }

    /// `true` for [`Target::Moving`] (serde: the default is left out of files).
    pub fn is_moving(&self) -> bool {
        *self == Target::Moving
    }
}

impl std::fmt::Display for Target {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.as_str())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_parse_back_and_the_default_is_the_papers() {
        for n in Target::NAMES {
            assert_eq!(Target::parse(n).map(Target::as_str), Some(n));
            let json = serde_json::to_string(&Target::parse(n).unwrap()).unwrap();
            assert_eq!(json, format!("\"{n}\""));
        }
        assert_eq!(Target::parse("walking"), None);
        assert_eq!(Target::default(), Target::Moving);
        assert!(Target::default().is_moving() && !Target::People.is_moving());
    }
}
