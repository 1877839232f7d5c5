//! VTK XML: ImageData (.vti) read and write, PolyData (.vtp) write.
