//! PolyData point clouds (`.vtp`): particles with diameter, kind and intensity, to glyph in
//! ParaView. (Written by the `place` stage.)
