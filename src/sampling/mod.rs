//! Sample warps, discrete and piecewise-constant distributions, and MIS heuristics.
