//! Eq. (1) and (2): the probability that a cell is newly occupied (issue 3).
