//! NumPy .npy import of dense arrays.
