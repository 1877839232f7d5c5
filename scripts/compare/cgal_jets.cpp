// CGAL's jet fitting (Monge_via_jet_fitting, Cazals & Pouget 2005) at every point of a cloud,
// as a CGAL user computes point-cloud curvature: k nearest neighbours from CGAL's k-d tree, a
// degree-d jet and its Monge form per point, the points split over the machine's threads.
// For scripts/compare/validation_peers.py (the validation report's side-by-side, issue 11).
//
// build: c++ -O3 -std=c++17 -DCGAL_EIGEN3_ENABLED -I/usr/include/eigen3 \
//            scripts/compare/cgal_jets.cpp -o /tmp/cgal_jets -lpthread
//        (Debian: apt-get install libcgal-dev libeigen3-dev)
// usage: /tmp/cgal_jets IN.xyz OUT.txt K DEGREE
//        IN.xyz: one "x y z" per line; OUT.txt: "k1 k2" per point in input order. Prints the
//        seconds of the neighbour search and fits (reading and writing excluded).
#include <CGAL/Monge_via_jet_fitting.h>
#include <CGAL/Orthogonal_k_neighbor_search.h>
#include <CGAL/Search_traits_3.h>
#include <CGAL/Simple_cartesian.h>

#include <algorithm>
#include <chrono>
#include <fstream>
#include <iostream>
#include <thread>
#include <vector>

using Kernel = CGAL::Simple_cartesian<double>;
using Point = Kernel::Point_3;
using Traits = CGAL::Search_traits_3<Kernel>;
using Search = CGAL::Orthogonal_k_neighbor_search<Traits>;
using Tree = Search::Tree;
using Fitting = CGAL::Monge_via_jet_fitting<Kernel>;

int main(int argc, char** argv) {
    if (argc != 5) {
        std::cerr << "usage: cgal_jets IN.xyz OUT.txt K DEGREE\n";
        return 2;
    }
    std::ifstream in(argv[1]);
    std::vector<Point> points;
    double x, y, z;
    while (in >> x >> y >> z) points.emplace_back(x, y, z);
    const unsigned k = std::stoi(argv[3]);
    const int degree = std::stoi(argv[4]);
    std::vector<double> k1(points.size()), k2(points.size());

    const auto start = std::chrono::steady_clock::now();
    Tree tree(points.begin(), points.end());
    tree.build();
    const unsigned threads = std::max(1u, std::thread::hardware_concurrency());
    std::vector<std::thread> workers;
    for (unsigned t = 0; t < threads; ++t) {
        workers.emplace_back([&, t] {
            std::vector<Point> neighbours;
            Fitting fitting;
            for (std::size_t i = t; i < points.size(); i += threads) {
                neighbours.clear();
                Search search(tree, points[i], k);
                for (const auto& hit : search) neighbours.push_back(hit.first);
                const auto monge = fitting(neighbours.begin(), neighbours.end(), degree, 2);
                k1[i] = monge.principal_curvatures(0);
                k2[i] = monge.principal_curvatures(1);
            }
        });
    }
    for (auto& w : workers) w.join();
    const double seconds =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();

    std::ofstream out(argv[2]);
    out.precision(17);
    for (std::size_t i = 0; i < points.size(); ++i) out << k1[i] << ' ' << k2[i] << '\n';
    std::cout << seconds << '\n';
    return 0;
}
