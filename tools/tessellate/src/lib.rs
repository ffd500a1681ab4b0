//! `tessellate` (under construction in this session).
