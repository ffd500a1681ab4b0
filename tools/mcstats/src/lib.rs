//! mcstats (work in progress).
