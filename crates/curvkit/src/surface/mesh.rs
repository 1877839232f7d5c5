//! Triangle meshes with the connectivity the discrete operators need.
