//! `mmed` (under construction in this session).
