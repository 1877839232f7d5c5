//! Level-set curvature: General Formula, Shape Operator, Variation of Normal, 2D curves.
