// Fuzz target for the grid and cells stages: the bytes become a small
// triangle soup on a coarse integer lattice (so coincident vertices, shared
// edges, grid-aligned faces and degenerate triangles are common), and the
// resolution. Bakeable inputs must voxelize and get cells without a crash;
// the rest must be refused with lucent::Error.
#include "lucent/baker/error.hpp"
#include "lucent/baker/pipeline.hpp"

#include <cstddef>
#include <cstdint>

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
    if (size < 2) return 0;
    lucent::Scene scene;
    lucent::Material m;
    m.name = "m";
    m.has_volume = true;
    scene.materials.push_back(m);
    lucent::Mesh mesh;
    lucent::Primitive prim;
    prim.material = 0;
    const uint32_t resolution = 4 + data[0] % 29;
    const size_t vertices = 4 + data[1] % 12;
    size_t at = 2;
    for (size_t v = 0; v < vertices; ++v) {
        lucent::Vec3 p{0, 0, 0};
        for (double& c : p) c = at < size ? double(data[at++] % 8) : 0.0;
        prim.positions.push_back(p);
    }
    while (at + 3 <= size && prim.indices.size() < 3 * 64)
        for (int k = 0; k < 3; ++k) prim.indices.push_back(uint32_t(data[at++] % vertices));
    if (prim.indices.empty()) return 0;
    mesh.primitives.push_back(prim);
    scene.meshes.push_back(mesh);
    scene.instances.push_back(lucent::Instance{});
    lucent::CellsJob job;
    job.resolution = resolution;
    try {
        const lucent::CellsResult r = lucent::run_to_cells(scene, job);
        if (r.cells.vertices_mapped > r.cells.vertices) __builtin_trap();
        for (const lucent::Cell& c : r.cells.cells)
            if (r.cells.cell_at(c.voxel) == lucent::no_cell) __builtin_trap();
    } catch (const lucent::Error&) {
    }
    return 0;
}
