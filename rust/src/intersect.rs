//! Segment R-tree (rstar) and the intersection queries built on it (in progress).
