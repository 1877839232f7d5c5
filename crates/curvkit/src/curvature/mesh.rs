//! Triangle-mesh curvature: discrete operators and curvature tensors.
