//! Strokes from a skeleton: basic-stroke tracing with the direction vector (paper §III-A),
//! connection into strokes (§III-B), writing order, the decision log, operator edits, scoring.
