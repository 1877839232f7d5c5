//! Point-cloud curvature: neighbourhoods, oriented normals, n-jet fitting.
