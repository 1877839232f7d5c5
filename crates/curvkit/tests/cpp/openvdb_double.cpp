// Writes a double-precision OpenVDB level-set sphere for tests/openvdb_vdb.rs, with OpenVDB's
// own createLevelSetSphere and io::File (Debian's python3-openvdb and vdb_tool write float
// grids only), and lists its active voxels beside it as text: "i j k value" per line.
//
// usage: openvdb_double OUT.vdb RADIUS VOXEL none|zip|blosc
// build: c++ -std=c++17 openvdb_double.cpp -lopenvdb -ltbb -o openvdb_double
#include <openvdb/openvdb.h>
#include <openvdb/tools/LevelSetSphere.h>

#include <fstream>
#include <iostream>
#include <string>

int main(int argc, char** argv) {
    if (argc != 5) {
        std::cerr << "usage: openvdb_double OUT.vdb RADIUS VOXEL none|zip|blosc\n";
        return 2;
    }
    openvdb::initialize();
    const std::string path = argv[1];
    const float radius = std::stof(argv[2]);
    const float voxel = std::stof(argv[3]);
    const std::string codec = argv[4];
    auto grid = openvdb::tools::createLevelSetSphere<openvdb::DoubleGrid>(
        radius, openvdb::Vec3f(0.25f, -0.5f, 0.125f), voxel, 3.0f);
    grid->setName("double_sphere");
    uint32_t compression = openvdb::io::COMPRESS_NONE;
    if (codec == "zip") {
        compression = openvdb::io::COMPRESS_ZIP | openvdb::io::COMPRESS_ACTIVE_MASK;
    } else if (codec == "blosc") {
        compression = openvdb::io::COMPRESS_BLOSC | openvdb::io::COMPRESS_ACTIVE_MASK;
    }
    openvdb::io::File file(path);
    file.setCompression(compression);
    openvdb::GridPtrVec grids{grid};
    file.write(grids);
    file.close();
    std::ofstream active(path + ".active.txt");
    active.precision(17);
    for (auto it = grid->cbeginValueOn(); it; ++it) {
        if (it.isVoxelValue()) {
            const openvdb::Coord c = it.getCoord();
            active << c.x() << ' ' << c.y() << ' ' << c.z() << ' ' << *it << '\n';
        }
    }
    return 0;
}
