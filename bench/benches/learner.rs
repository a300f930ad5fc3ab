//! criterion bench (placeholder until its issue lands)
fn main() {}
