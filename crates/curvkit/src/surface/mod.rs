//! Surface representations: point clouds, triangle meshes and level-set grids.

pub mod level_set;
pub mod mesh;
pub mod point_cloud;
