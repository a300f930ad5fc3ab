//! The evolutionary algorithm of Sec. IV, Fig. 7 (issue 6).
