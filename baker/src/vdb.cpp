// OpenVDB output of the grid stage: storage and viewers, never the sign.
#include "lucent/baker/cells.hpp"
#include "lucent/baker/error.hpp"

#include <openvdb/openvdb.h>

#include <mutex>

namespace lucent {

void write_vdb(const std::vector<const Solid*>& solids, const Voxelization& vox, const Cells& cells,
               const std::string& path) {
    static std::once_flag once;
    std::call_once(once, [] { openvdb::initialize(); });
    const Grid& g = vox.grid;
    // Index (i, j, k) sits at voxel (i, j, k)'s centre in world space.
    openvdb::math::Transform::Ptr xform = openvdb::math::Transform::createLinearTransform(g.voxel_size);
    xform->postTranslate(openvdb::Vec3d(g.origin[0] + 0.5 * g.voxel_size, g.origin[1] + 0.5 * g.voxel_size,
                                        g.origin[2] + 0.5 * g.voxel_size));
    openvdb::GridPtrVec grids;
    for (size_t m = 0; m < solids.size(); ++m) {
        openvdb::BoolGrid::Ptr inside = openvdb::BoolGrid::create(false);
        inside->setName("inside_" + solids[m]->name);
        inside->setTransform(xform);
        inside->setGridClass(openvdb::GRID_UNKNOWN);
        openvdb::BoolGrid::Accessor acc = inside->getAccessor();
        for (uint32_t k = 0; k < g.dims[2]; ++k)
            for (uint32_t j = 0; j < g.dims[1]; ++j)
                for (uint32_t i = 0; i < g.dims[0]; ++i)
                    if (vox.inside[m][g.index(i, j, k)]) acc.setValueOn(openvdb::Coord(int(i), int(j), int(k)), true);
        grids.push_back(inside);
    }
    openvdb::Int32Grid::Ptr ids = openvdb::Int32Grid::create(-1);
    ids->setName("cells");
    ids->setTransform(xform);
    openvdb::Int32Grid::Accessor acc = ids->getAccessor();
    for (size_t id = 0; id < cells.cells.size(); ++id) {
        const auto& v = cells.cells[id].voxel;
        acc.setValueOn(openvdb::Coord(int(v[0]), int(v[1]), int(v[2])), int32_t(id));
    }
    grids.push_back(ids);
    try {
        openvdb::io::File file(path);
        file.write(grids);
        file.close();
    } catch (const std::exception& e) {
        throw Error(Status::io, "cannot write '" + path + "': " + e.what());
    }
}

}  // namespace lucent
