//! `*.tess`: the LDPM tessellation written by `tessellate` and read by `ldpm-run`.
