//! End-to-end tests of scenarios, `qftr simulate` and the file formats (issue 5).
