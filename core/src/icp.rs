//! Scan matching: ICP against the previous scans (issue 3).
