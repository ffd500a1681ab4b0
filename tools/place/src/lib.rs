//! `place` (under construction in this session).
