//! The chromosome of Fig. 6 and the genetic operators of Sec. IV (issue 2).
