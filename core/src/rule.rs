//! QFTR rules (Fig. 4) and knowledge bases (issue 2).
