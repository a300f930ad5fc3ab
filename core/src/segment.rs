//! Local minima of the merged range histogram (issue 3).
