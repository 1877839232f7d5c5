//! Mesh formats: PLY, OBJ, STL, OFF.
