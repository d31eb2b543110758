// OpenSubdiv timed on the operations bench/subdivision.py times in this
// core, so that the two are measured in one run on one machine.
//
// Built by bench/subdivision.py with g++ when OpenSubdiv's headers and
// libosdCPU are installed (Debian: apt-get install libosd-dev):
//
//     g++ -O2 -std=c++17 bench/osd_driver.cpp -losdCPU -o <build>/osd_driver
//
// Usage: osd_driver MESH_FILE, then one command per line on stdin; each
// answers one JSON line on stdout. The mesh file is little-endian: int32
// vertex count, int32 face count, int32 face counts, int32 face vertex
// indices, float32 positions (x, y, z per vertex); then, optionally, int32
// crease count, int32 vertex pairs, float32 sharpness; int32 corner count,
// int32 vertices, float32 sharpness; int32 boundary rule (0 edge only,
// 1 edge and corner); int32 crease method (0 uniform, 1 Chaikin).
//
//   stencils LEVEL REPEATS        uniform refinement + StencilTableFactory::Create
//   update LEVEL REPEATS          StencilTable::UpdateValues of a moved frame
//   dump LEVEL PATH               the refined positions of the moved frame, float32, to PATH
//   limit LOCATIONS_FILE REPEATS  RefineAdaptive (isolation 3) + LimitStencilTableFactory::Create (1st
//                                 derivatives) at the locations (int32 count, then int32 ptex faces,
//                                 float32 s values, float32 t values)
//   limit_update REPEATS          the last limit table's UpdateValues + UpdateDerivs + normals
//   limit_dump PATH               the last limit table's positions and normals, float32, to PATH
//   patches ISOLATION REPEATS     RefineAdaptive + PatchTableFactory::Create, Gregory basis end caps (with
//                                 how many patches have transition and boundary masks)
//   refine LEVEL PATH             uniform refinement of the control positions (PrimvarRefiner), float32, to PATH
//   vertex_limit PATH             the control vertices' limit positions and normals (PrimvarRefiner::Limit: Sdc's
//                                 masks, tangents cross as Tan1 x Tan2), float32, to PATH
//
// Each timing is the median of REPEATS runs, in milliseconds.

#include <opensubdiv/far/patchTableFactory.h>
#include <opensubdiv/far/primvarRefiner.h>
#include <opensubdiv/far/stencilTableFactory.h>
#include <opensubdiv/far/topologyDescriptor.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <memory>
#include <sstream>
#include <string>
#include <vector>

using namespace OpenSubdiv;
using Descriptor = Far::TopologyDescriptor;

struct Vertex {
    float p[3];
    void Clear(void * = nullptr) { p[0] = p[1] = p[2] = 0.0f; }
    void AddWithWeight(Vertex const &src, float weight) {
        p[0] += weight * src.p[0];
        p[1] += weight * src.p[1];
        p[2] += weight * src.p[2];
    }
};

struct Mesh {
    std::vector<int> counts, indices, crease_pairs, corners;
    std::vector<float> crease_sharpness, corner_sharpness;
    int boundary = 0, chaikin = 0;
    std::vector<Vertex> positions, moved;
};

template <class T>
static std::vector<T> read_array(std::ifstream &in, int count) {
    std::vector<T> values(count);
    in.read(reinterpret_cast<char *>(values.data()), sizeof(T) * count);
    return values;
}

static Mesh read_mesh(const char *path) {
    std::ifstream in(path, std::ios::binary);
    int32_t vertices = 0, faces = 0;
    in.read(reinterpret_cast<char *>(&vertices), 4);
    in.read(reinterpret_cast<char *>(&faces), 4);
    Mesh mesh;
    mesh.counts.resize(faces);
    in.read(reinterpret_cast<char *>(mesh.counts.data()), 4 * faces);
    int corners = 0;
    for (int c : mesh.counts) corners += c;
    mesh.indices.resize(corners);
    in.read(reinterpret_cast<char *>(mesh.indices.data()), 4 * corners);
    mesh.positions.resize(vertices);
    in.read(reinterpret_cast<char *>(mesh.positions.data()), 12 * vertices);
    int32_t creases = 0, corner_count = 0;
    if (in.read(reinterpret_cast<char *>(&creases), 4)) {
        mesh.crease_pairs = read_array<int>(in, 2 * creases);
        mesh.crease_sharpness = read_array<float>(in, creases);
        in.read(reinterpret_cast<char *>(&corner_count), 4);
        mesh.corners = read_array<int>(in, corner_count);
        mesh.corner_sharpness = read_array<float>(in, corner_count);
        in.read(reinterpret_cast<char *>(&mesh.boundary), 4);
        in.read(reinterpret_cast<char *>(&mesh.chaikin), 4);
    }
    // The frame every update evaluates: the control vertices moved, the topology not.
    mesh.moved = mesh.positions;
    for (int i = 0; i < vertices; ++i) {
        float scale = 1.0f + 0.05f * std::sin(0.7f * i);
        for (float &x : mesh.moved[i].p) x *= scale;
    }
    return mesh;
}

static Far::TopologyRefiner *make_refiner(Mesh const &mesh) {
    Sdc::Options options;
    options.SetVtxBoundaryInterpolation(mesh.boundary ? Sdc::Options::VTX_BOUNDARY_EDGE_AND_CORNER
                                                      : Sdc::Options::VTX_BOUNDARY_EDGE_ONLY);
    options.SetCreasingMethod(mesh.chaikin ? Sdc::Options::CREASE_CHAIKIN : Sdc::Options::CREASE_UNIFORM);
    Descriptor desc;
    desc.numVertices = static_cast<int>(mesh.positions.size());
    desc.numFaces = static_cast<int>(mesh.counts.size());
    desc.numVertsPerFace = mesh.counts.data();
    desc.vertIndicesPerFace = mesh.indices.data();
    desc.numCreases = static_cast<int>(mesh.crease_sharpness.size());
    desc.creaseVertexIndexPairs = mesh.crease_pairs.data();
    desc.creaseWeights = mesh.crease_sharpness.data();
    desc.numCorners = static_cast<int>(mesh.corner_sharpness.size());
    desc.cornerVertexIndices = mesh.corners.data();
    desc.cornerWeights = mesh.corner_sharpness.data();
    return Far::TopologyRefinerFactory<Descriptor>::Create(
        desc, Far::TopologyRefinerFactory<Descriptor>::Options(Sdc::SCHEME_CATMARK, options));
}

template <class Work>
static double median_ms(int repeats, Work work) {
    std::vector<double> times;
    for (int r = 0; r < std::max(repeats, 1); ++r) {
        auto start = std::chrono::steady_clock::now();
        work();
        times.push_back(std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count());
    }
    std::sort(times.begin(), times.end());
    return times[times.size() / 2];
}

static Far::StencilTable const *uniform_table(Mesh const &mesh, int level) {
    std::unique_ptr<Far::TopologyRefiner> refiner(make_refiner(mesh));
    refiner->RefineUniform(Far::TopologyRefiner::UniformOptions(level));
    Far::StencilTableFactory::Options options;
    options.generateIntermediateLevels = false;
    options.generateOffsets = true;
    return Far::StencilTableFactory::Create(*refiner, options);
}

int main(int argc, char **argv) {
    if (argc != 2) {
        std::fprintf(stderr, "usage: osd_driver MESH_FILE (commands on stdin)\n");
        return 2;
    }
    Mesh mesh = read_mesh(argv[1]);
    std::unique_ptr<Far::StencilTable const> table;
    int table_level = -1;
    std::unique_ptr<Far::LimitStencilTable const> limits;
    std::vector<Vertex> refined, limit_p, limit_du, limit_dv;
    std::vector<float> normals;
    std::string line;
    while (std::getline(std::cin, line)) {
        std::istringstream words(line);
        std::string command;
        words >> command;
        std::ostringstream out;
        if (command == "stencils") {
            int level = 0, repeats = 1;
            words >> level >> repeats;
            double ms = median_ms(repeats, [&] { delete uniform_table(mesh, level); });
            std::unique_ptr<Far::StencilTable const> built(uniform_table(mesh, level));
            long weights = 0;
            for (int i = 0; i < built->GetNumStencils(); ++i) weights += built->GetSizes()[i];
            out << "{\"ms\": " << ms << ", \"stencils\": " << built->GetNumStencils() << ", \"weights\": " << weights << "}";
        } else if (command == "update" || command == "dump") {
            int level = 0, repeats = 1;
            std::string path;
            words >> level;
            if (command == "update") words >> repeats; else words >> path;
            if (level != table_level) {
                table.reset(uniform_table(mesh, level));
                table_level = level;
            }
            refined.resize(table->GetNumStencils());
            double ms = median_ms(command == "update" ? repeats : 1,
                                  [&] { table->UpdateValues(mesh.moved.data(), refined.data()); });
            if (command == "dump") {
                std::ofstream file(path, std::ios::binary);
                file.write(reinterpret_cast<char const *>(refined.data()), 12 * refined.size());
            }
            out << "{\"ms\": " << ms << ", \"vertices\": " << refined.size() << "}";
        } else if (command == "limit") {
            std::string path;
            int repeats = 1;
            words >> path >> repeats;
            std::ifstream in(path, std::ios::binary);
            int32_t count = 0;
            in.read(reinterpret_cast<char *>(&count), 4);
            std::vector<int32_t> faces(count);
            std::vector<float> s(count), t(count);
            in.read(reinterpret_cast<char *>(faces.data()), 4 * count);
            in.read(reinterpret_cast<char *>(s.data()), 4 * count);
            in.read(reinterpret_cast<char *>(t.data()), 4 * count);
            // One location array per run of equal ptex faces, as the factory takes them.
            Far::LimitStencilTableFactory::LocationArrayVec arrays;
            for (int i = 0; i < count;) {
                int j = i;
                while (j < count && faces[j] == faces[i]) ++j;
                Far::LimitStencilTableFactory::LocationArray array;
                array.ptexIdx = faces[i];
                array.numLocations = j - i;
                array.s = &s[i];
                array.t = &t[i];
                arrays.push_back(array);
                i = j;
            }
            auto build = [&] {
                // The factory evaluates patches of an adaptively refined mesh (isolation 3, as for the
                // patch table; its own patch table has Gregory basis end caps).
                std::unique_ptr<Far::TopologyRefiner> refiner(make_refiner(mesh));
                refiner->RefineAdaptive(Far::TopologyRefiner::AdaptiveOptions(3));
                return Far::LimitStencilTableFactory::Create(*refiner, arrays);
            };
            double ms = median_ms(repeats, [&] { delete build(); });
            limits.reset(build());
            out << "{\"ms\": " << ms << ", \"locations\": " << limits->GetNumStencils() << "}";
        } else if (command == "limit_update" || command == "limit_dump") {
            int repeats = 1;
            std::string path;
            if (command == "limit_update") words >> repeats; else words >> path;
            int n = limits->GetNumStencils();
            limit_p.resize(n);
            limit_du.resize(n);
            limit_dv.resize(n);
            normals.resize(3 * n);
            double ms = median_ms(command == "limit_update" ? repeats : 1, [&] {
                limits->UpdateValues(mesh.moved.data(), limit_p.data());
                limits->UpdateDerivs(mesh.moved.data(), limit_du.data(), limit_dv.data());
                for (int i = 0; i < n; ++i) {
                    float const *a = limit_du[i].p, *b = limit_dv[i].p;
                    float x = a[1] * b[2] - a[2] * b[1], y = a[2] * b[0] - a[0] * b[2], z = a[0] * b[1] - a[1] * b[0];
                    float inverse = 1.0f / std::sqrt(x * x + y * y + z * z);
                    normals[3 * i] = x * inverse;
                    normals[3 * i + 1] = y * inverse;
                    normals[3 * i + 2] = z * inverse;
                }
            });
            if (command == "limit_dump") {
                std::ofstream file(path, std::ios::binary);
                file.write(reinterpret_cast<char const *>(limit_p.data()), 12 * n);
                file.write(reinterpret_cast<char const *>(normals.data()), 12 * n);
            }
            out << "{\"ms\": " << ms << ", \"locations\": " << n << "}";
        } else if (command == "patches") {
            int isolation = 3, repeats = 1;
            words >> isolation >> repeats;
            Far::PatchTableFactory::Options options(isolation);
            options.SetEndCapType(Far::PatchTableFactory::Options::ENDCAP_GREGORY_BASIS);
            auto build = [&] {
                std::unique_ptr<Far::TopologyRefiner> refiner(make_refiner(mesh));
                refiner->RefineAdaptive(options.GetRefineAdaptiveOptions());
                return Far::PatchTableFactory::Create(*refiner, options);
            };
            double ms = median_ms(repeats, [&] { delete build(); });
            std::unique_ptr<Far::PatchTable> patches(build());
            int regular = 0, irregular = 0, transition = 0, boundary = 0;
            for (int a = 0; a < patches->GetNumPatchArrays(); ++a) {
                auto type = patches->GetPatchArrayDescriptor(a).GetType();
                int count = patches->GetNumPatches(a);
                if (type == Far::PatchDescriptor::REGULAR) regular += count; else irregular += count;
                for (int i = 0; i < count; ++i) {
                    Far::PatchParam param = patches->GetPatchParam(a, i);
                    transition += param.GetTransition() != 0;
                    boundary += param.GetBoundary() != 0;
                }
            }
            out << "{\"ms\": " << ms << ", \"regular\": " << regular << ", \"irregular\": " << irregular
                << ", \"with_transitions\": " << transition << ", \"with_boundaries\": " << boundary << "}";
        } else if (command == "refine") {
            int level = 0;
            std::string path;
            words >> level >> path;
            std::unique_ptr<Far::TopologyRefiner> refiner(make_refiner(mesh));
            refiner->RefineUniform(Far::TopologyRefiner::UniformOptions(level));
            std::vector<Vertex> all(refiner->GetNumVerticesTotal());
            std::copy(mesh.positions.begin(), mesh.positions.end(), all.begin());
            Vertex *source = all.data();
            for (int k = 1; k <= level; ++k) {
                Vertex *destination = source + refiner->GetLevel(k - 1).GetNumVertices();
                Far::PrimvarRefiner(*refiner).Interpolate(k, source, destination);
                source = destination;
            }
            int count = refiner->GetLevel(level).GetNumVertices();
            std::ofstream file(path, std::ios::binary);
            file.write(reinterpret_cast<char const *>(source), 12 * count);
            out << "{\"vertices\": " << count << "}";
        } else if (command == "vertex_limit") {
            std::string path;
            words >> path;
            std::unique_ptr<Far::TopologyRefiner> refiner(make_refiner(mesh));
            refiner->RefineUniform(Far::TopologyRefiner::UniformOptions(0));
            int n = refiner->GetLevel(0).GetNumVertices();
            std::vector<Vertex> position(n), tan1(n), tan2(n);
            Vertex const *source = mesh.positions.data();
            Vertex *to_position = position.data(), *to_tan1 = tan1.data(), *to_tan2 = tan2.data();
            Far::PrimvarRefiner(*refiner).Limit(source, to_position, to_tan1, to_tan2);
            std::vector<float> normal(3 * n);
            for (int i = 0; i < n; ++i) {
                float const *a = tan1[i].p, *b = tan2[i].p;
                float x = a[1] * b[2] - a[2] * b[1], y = a[2] * b[0] - a[0] * b[2], z = a[0] * b[1] - a[1] * b[0];
                float length = std::sqrt(x * x + y * y + z * z);
                normal[3 * i] = x / length;
                normal[3 * i + 1] = y / length;
                normal[3 * i + 2] = z / length;
            }
            std::ofstream file(path, std::ios::binary);
            file.write(reinterpret_cast<char const *>(position.data()), 12 * n);
            file.write(reinterpret_cast<char const *>(normal.data()), 12 * n);
            out << "{\"vertices\": " << n << "}";
        } else {
            out << "{\"error\": \"unknown command " << command << "\"}";
        }
        std::cout << out.str() << std::endl;
    }
    return 0;
}
