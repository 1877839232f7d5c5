//! The `curvkit` command.

use clap::Parser;

/// Curvature, classification and refinement regions for point clouds, triangle meshes and
/// level-set grids.
#[derive(Parser)]
#[command(name = "curvkit", version, about)]
struct Cli {}

fn main() {
    Cli::parse();
}
