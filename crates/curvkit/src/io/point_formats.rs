//! Point-cloud text formats: XYZ, CSV, PTS.
