// What an OpenVDB user runs for the curvature of a level-set sphere (issue 17's side-by-side):
// read a .vdb and evaluate math::CurvatureStencil (mean and Gaussian curvature, 19 points) at
// every surface voxel, in parallel over the leaf nodes with TBB, storing the results in
// per-voxel arrays as a field would. Also writes the sphere first, so that `curvkit curvature`
// can read the same file.
//
// build: c++ -O3 -std=c++17 scripts/compare/openvdb_curvature.cpp -lopenvdb -ltbb -lImath-3_1 \
//            -o /tmp/openvdb_curvature
// usage: /tmp/openvdb_curvature write OUT.vdb RADIUS VOXEL    (a float sphere, half-width 3)
//        /tmp/openvdb_curvature time IN.vdb RUNS [OUT.txt]    (read + CurvatureStencil, best of;
//                                                              OUT: "i j k H" per surface voxel)
//
// A surface voxel is one with |φ| ≤ Δx/2 (the voxels ViennaLS and curvkit's `viennals`
// sampling evaluate; curvkit's default takes the voxels next to a sign change, about as many).
#include <openvdb/math/Stencils.h>
#include <openvdb/openvdb.h>
#include <openvdb/tools/LevelSetSphere.h>
#include <tbb/enumerable_thread_specific.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <fstream>
#include <iostream>
#include <string>
#include <vector>

using Clock = std::chrono::steady_clock;

static double seconds(Clock::time_point a, Clock::time_point b) {
    return std::chrono::duration<double>(b - a).count();
}

int main(int argc, char** argv) {
    openvdb::initialize();
    const std::string mode = argc > 1 ? argv[1] : "";
    if (mode == "write" && argc == 5) {
        auto grid = openvdb::tools::createLevelSetSphere<openvdb::FloatGrid>(
            std::stof(argv[3]), openvdb::Vec3f(0.0f), std::stof(argv[4]), 3.0f);
        grid->setName("sphere");
        openvdb::io::File file(argv[2]);
        file.write({grid});
        file.close();
        return 0;
    }
    if (mode != "time" || (argc != 4 && argc != 5)) {
        std::cerr << "usage: openvdb_curvature write OUT.vdb RADIUS VOXEL | time IN.vdb RUNS "
                     "[OUT.txt]\n";
        return 2;
    }
    std::vector<openvdb::Coord> coords;
    std::vector<double> last_mean;
    const int runs = std::stoi(argv[3]);
    double best_read = 1e30, best_curvature = 1e30;
    size_t surface = 0;
    double mean_sum = 0.0;
    for (int run = 0; run < runs; ++run) {
        auto t0 = Clock::now();
        openvdb::io::File file(argv[2]);
        file.open();
        auto grid = openvdb::gridPtrCast<openvdb::FloatGrid>(file.readGrid("sphere"));
        file.close();
        auto t1 = Clock::now();
        const float half = 0.5f * float(grid->voxelSize()[0]);
        using LeafManager = openvdb::tree::LeafManager<const openvdb::FloatTree>;
        LeafManager leaves(grid->tree());
        // per leaf: surface voxel count, then an exclusive prefix sum places each leaf's output
        std::vector<size_t> offsets(leaves.leafCount() + 1, 0);
        tbb::parallel_for(tbb::blocked_range<size_t>(0, leaves.leafCount()), [&](auto& r) {
            for (size_t i = r.begin(); i != r.end(); ++i) {
                size_t n = 0;
                for (auto v = leaves.leaf(i).cbeginValueOn(); v; ++v) n += std::abs(*v) <= half;
                offsets[i + 1] = n;
            }
        });
        std::partial_sum(offsets.begin(), offsets.end(), offsets.begin());
        const size_t count = offsets.back();
        std::vector<double> mean(count), gauss(count);
        coords.assign(count, openvdb::Coord());
        tbb::enumerable_thread_specific<openvdb::math::CurvatureStencil<openvdb::FloatGrid>>
            stencils([&] { return openvdb::math::CurvatureStencil<openvdb::FloatGrid>(*grid); });
        tbb::parallel_for(tbb::blocked_range<size_t>(0, leaves.leafCount()), [&](auto& r) {
            auto& stencil = stencils.local();
            for (size_t i = r.begin(); i != r.end(); ++i) {
                size_t k = offsets[i];
                for (auto v = leaves.leaf(i).cbeginValueOn(); v; ++v) {
                    if (std::abs(*v) > half) continue;
                    stencil.moveTo(v.getCoord());
                    float h = 0.0f, g = 0.0f;
                    stencil.curvatures(h, g);
                    mean[k] = h;
                    gauss[k] = g;
                    coords[k] = v.getCoord();
                    ++k;
                }
            }
        });
        auto t2 = Clock::now();
        best_read = std::min(best_read, seconds(t0, t1));
        best_curvature = std::min(best_curvature, seconds(t1, t2));
        surface = count;
        mean_sum = 0.0;
        for (double h : mean) mean_sum += h;
        last_mean = std::move(mean);
    }
    if (argc == 5) {
        std::ofstream out(argv[4]);
        out.precision(9);
        for (size_t i = 0; i < coords.size(); ++i) {
            out << coords[i].x() << ' ' << coords[i].y() << ' ' << coords[i].z() << ' '
                << last_mean[i] << '\n';
        }
    }
    std::cout << "surface voxels " << surface << ", mean H " << mean_sum / double(surface)
              << "\nread " << best_read << " s, CurvatureStencil " << best_curvature << " s ("
              << double(surface) / best_curvature << " voxels/s), total "
              << best_read + best_curvature << " s (best of " << runs << ")\n";
    return 0;
}
