//! Point clouds in 2D and 3D.
