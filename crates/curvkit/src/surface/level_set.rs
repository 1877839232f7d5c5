//! Level-set grids, 2D and 3D, dense and sparse narrow band.
