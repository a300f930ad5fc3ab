//! Log-odds occupancy grid with a history of the last T_BEFORE scans (issue 3).
