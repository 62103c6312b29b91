// The body of ChordTracer::Impl::traverse(), included by chords_exact.cpp
// once per vector width: LV is a vector of LW floats, the L_* macros its
// operations (SSE2, AVX2, or a single float), LUCENT_TRAVERSE the function's
// name. It collects, for each of the first `count` rays of s (all from P),
// the crossings of its chord P + t d (t in (0, 1]) by the shifted line, and
// the pieces of it lying in a face, for every triangle without P as a
// vertex (ring_crossings() has done those; each ray's box tests start at
// its t_start, past P's clearance, which spares it the leaves at P once
// the clearance exceeds their boxes' widening). t > 0 is decided exactly;
// crossings at t >= 1 are left out (they change nothing before the end;
// the sweep clips to [0, 1]). Only the box tests depend on the width (the
// leaves' filter, filter_leaf(), is four lanes in both builds), and only
// conservatively: every decision is the exact path's, so all builds give
// the same result to the bit. The macros are undefined at the end, ready
// for the next width.
void ChordTracer::Impl::LUCENT_TRAVERSE(const int64_t P[3], FanScratch& s, size_t count, uint32_t hull_rays) const {
    const double Pf[3] = {double(P[0]), double(P[1]), double(P[2])};
    const float o[3] = {float(P[0]), float(P[1]), float(P[2])};
    alignas(32) float inv[3][packet];
    alignas(32) float dir[3][packet];  // d rounded, for the triangle filter
    alignas(32) float mom[3][packet];  // P x d rounded: the line's moment
    alignas(32) float dir_norm[packet], mom_norm[packet];
    alignas(32) float t_start[packet];  // Ray::t_start: the box tests' start
    alignas(32) float t_end[packet];    // Ray::t_end: their end
    for (size_t r = 0; r < packet; ++r) {
        const Ray& ray = s.rays[r < count ? r : 0];
        const int64_t* d = ray.d;
        // |P| <= 2^29 and |d| <= 2^30: P x d fits 61 bits, exactly.
        const int64_t w[3] = {P[1] * d[2] - P[2] * d[1], P[2] * d[0] - P[0] * d[2], P[0] * d[1] - P[1] * d[0]};
        double w2 = 0.0;
        for (size_t a = 0; a < 3; ++a) {
            inv[a][r] = d[a] == 0 ? 1e30f : float(1.0 / double(d[a]));
            dir[a][r] = float(d[a]);
            mom[a][r] = float(w[a]);
            w2 += double(w[a]) * double(w[a]);
        }
        dir_norm[r] = float(ray.length);
        t_start[r] = ray.t_start;
        t_end[r] = ray.t_end;
        mom_norm[r] = float(std::sqrt(w2));
    }
    const uint32_t all = count >= 32 ? ~0u : (1u << count) - 1;
    const double tolerance = surface_steps;
    const bool one_group = count <= LW;
    // Depth-first: at most three pending siblings per level, for the
    // packet's stack and a single ray's alike.
    const size_t stack_size = 3 * max_depth + 12;  // and room for the unconditional writes
    if (s.stack.size() < stack_size) s.stack.resize(stack_size);
    StackEntry* stack = s.stack.data();
    size_t top = 0;
    // The rays of `in` whose chord meets the node's box: group g's lanes.
    auto group_mask = [&](size_t g, const LV& lx, const LV& hx, const LV& ly, const LV& hy, const LV& lz,
                          const LV& hz) {
        const LV ix = L_LOAD(inv[0] + g * LW), iy = L_LOAD(inv[1] + g * LW), iz = L_LOAD(inv[2] + g * LW);
        const LV ax = L_MUL(lx, ix), bx = L_MUL(hx, ix);
        const LV ay = L_MUL(ly, iy), by = L_MUL(hy, iy);
        const LV az = L_MUL(lz, iz), bz = L_MUL(hz, iz);
        const LV tmin = L_MAX(L_MAX(L_MIN(ax, bx), L_MIN(ay, by)), L_MAX(L_MIN(az, bz), L_LOAD(t_start + g * LW)));
        const LV tmax = L_MIN(L_MIN(L_MAX(ax, bx), L_MAX(ay, by)), L_MIN(L_MAX(az, bz), L_LOAD(t_end + g * LW)));
        return uint32_t(L_MOVEMASK(L_CMPLE(tmin, tmax)));
    };
    auto box_mask = [&](float x0, float y0, float z0, float x1, float y1, float z1, uint32_t in) {
        const LV lx = L_SET1(x0 - o[0]), hx = L_SET1(x1 - o[0]);
        const LV ly = L_SET1(y0 - o[1]), hy = L_SET1(y1 - o[1]);
        const LV lz = L_SET1(z0 - o[2]), hz = L_SET1(z1 - o[2]);
        // One group for a single vector of rays (the start's winding, a
        // lone chord); else every group, even past `count` (those lanes
        // repeat ray 0 and are masked off): a fixed trip count the compiler
        // unrolls.
        if (one_group) return group_mask(0, lx, hx, ly, hy, lz, hz) & in;
        uint32_t mask = 0;
        for (size_t g = 0; g < packet / LW; ++g) {
            // With eight lanes, every group, empty or not: a test costs less
            // than the mispredicted branch that would skip it (measured).
            if (LW < 8 && ((in >> (g * LW)) & LW_MASK) == 0) continue;
            mask |= group_mask(g, lx, hx, ly, hy, lz, hz) << (g * LW);
        }
        return mask & in;
    };
    // The leaf's triangles [first, first + count) against the rays of mask
    // (count_and_number: WideNode::count's, the count and the leaf's number).
    auto leaf = [&](uint32_t first, uint32_t count_and_number, uint32_t mask) {
        const LeafFilter& f = filters[count_and_number >> 3];
        LeafVisit visit;
        // Lanes near the origin's plane in float are decided in double, on
        // the triangle; those with the origin as a vertex were decided for
        // every ray before the traversal (ring_crossings()) and are skipped.
        const uint32_t near = begin_visit(f, o, visit);
        for (uint32_t kk = near; kk != 0; kk &= kk - 1) {
            const uint32_t k = uint32_t(__builtin_ctz(kk));
            const ExactTriangle& tri = triangles[first + k];
            const TrianglePlane& plane = planes[first + k];
            const double dp = plane_dp(plane, Pf);
            const bool start_on_plane = std::fabs(dp) <= tolerance * plane.n_length;
            const float toward = dp < 0.0 ? 1.0f : -1.0f;
            for (size_t a = 0; a < 3; ++a) visit.toward_n[a][k] = toward * f.n[a][k];
            visit.reach[k] = start_on_plane ? -INFINITY : float(std::fabs(dp) * 0.9997);
            if (!start_on_plane) continue;
            // In s.origin.ring, decided by ring_crossings(). (Every ring triangle
            // is near in float, its dp's error being below plane_error, and
            // on the plane in double, so none is also decided below.)
            if (has_vertex(tri, P)) {
                visit.reach[k] = INFINITY;
                continue;
            }
            // The chords that lie in the plane (within the tolerance): their
            // part over the triangle counts, crossed or not.
            for (uint32_t left = mask; left != 0; left &= left - 1)
                add_if_in_plane(tri, plane, dp, P, s.rays[size_t(__builtin_ctz(left))]);
        }
        // What the exact tests of a triangle share, built on its first
        // candidate: the vertices relative to the origin, the plane, and
        // (when some sign is not certain) the edges' cross products.
        struct Exact {
            bool ready = false, have_X = false, missed = false;
            int64_t V[3][3], X[3][3];
            CrossingPlane plane;
        } exact[leaf_size];
        for (uint32_t left = mask; left != 0; left &= left - 1) {
            const size_t r = size_t(__builtin_ctz(left));
            const float d[3] = {dir[0][r], dir[1][r], dir[2][r]};
            const float w[3] = {mom[0][r], mom[1][r], mom[2][r]};
            const LaneMasks lanes = filter_leaf(f, visit, d, w, dir_norm[r], mom_norm[r], s.rays[r].end_scale);
            Ray& ray = s.rays[r];
            for (uint32_t kk = lanes.keep; kk != 0; kk &= kk - 1) {
                const uint32_t k = uint32_t(__builtin_ctz(kk));
                const ExactTriangle& tri = triangles[first + k];
                Exact& x = exact[k];
                if (!x.ready) {
                    for (size_t v = 0; v < 3; ++v)
                        for (size_t a = 0; a < 3; ++a) x.V[v][a] = int64_t(tri.v[v][a]) - P[a];
                    x.plane.init(tri, x.V);
                    x.ready = true;
                    // P exactly in the plane (init() decides num exactly
                    // when it is near 0) but off the closed triangle: the
                    // shifted line meets the plane within an infinitesimal
                    // of P, or runs beside it, so no chord from P crosses
                    // the triangle. Decided once a visit, not by after_start()
                    // and exact_sides() for each chord the filter keeps (on
                    // the bottle at 56, 2.65 M of the 9.33 M lanes kept in
                    // every 16th block of columns: the triangles of its
                    // flat discs around each origin there).
                    x.missed = x.plane.have_exact && x.plane.num_sign == 0 && !in_plane_point_on(tri, P);
                }
                if (x.missed) continue;
                // Where the line meets the plane first (cheaper than the
                // sides): a crossing at or past the end (t >= 1) changes no
                // part of the chord before it.
                double t;
                if (!x.plane.after_start(tri, x.V, ray, t)) continue;
                if (t >= 1.0) continue;
                // A triangle with the chord's end as a vertex: its plane
                // holds the end, so the line meets it at t = 1 exactly (or
                // lies in it), which changes no part of the chord; t above
                // is num / n . d rounded, which can fall below 1. (Checked
                // after t, which drops most of them: with end clearances
                // the filter has dropped all but those in the chord's plane.)
                if (ends_at_vertex(x.V, ray.d)) continue;
                // pos and neg are never both set.
                int side0 = int((lanes.pos >> k) & 1) - int((lanes.neg >> k) & 1);
                if (side0 == 0) {
                    if (!x.have_X) {
                        edge_products(x.V, x.X);
                        x.have_X = true;
                    }
                    if (!exact_sides(ray.d, x.V, x.X, side0)) continue;
                }
                add_crossing(ray.crossings, t, -side0, tri.medium);
            }
        }
    };
    // The binary root's box, then the 4-wide nodes; entries on the stack
    // carry the rays already known to meet their node's box.
    const Node& root = nodes[0];
    const uint32_t root_mask = box_mask(root.lo[0], root.lo[1], root.lo[2], root.hi[0], root.hi[1], root.hi[2], all);
    if (root_mask == 0) return;
    if (root.count != 0) {
        leaf(root.first, root.count | (root.leaf << 3), root_mask);
        return;
    }
    // A subtree that few rays reach is traversed by each of them alone: one
    // test of a node's four boxes a ray, where the packet's tests every
    // vector of the packet against each box.
    if (s.ray_stack.size() < stack_size) s.ray_stack.resize(stack_size);
    uint32_t* ray_stack = s.ray_stack.data();
    // What visiting child c of a node will read: the inner node, or the
    // leaf's filter block and its triangles' exact records.
    auto prefetch_child = [&](const WideNode& node, uint32_t c) {
        if (node.count[c] == 0) {
            prefetch_bytes(&wide[node.child[c]], sizeof(WideNode));
        } else {
            prefetch_bytes(&filters[node.count[c] >> 3], sizeof(LeafFilter));
            prefetch_bytes(&triangles[node.child[c]], (node.count[c] & 7) * sizeof(ExactTriangle));
        }
    };
    auto single_ray = [&](uint32_t subtree, size_t r) {
        const float ray_inv[3] = {inv[0][r], inv[1][r], inv[2][r]};
        size_t ray_top = 0;
        ray_stack[ray_top++] = subtree;
        while (ray_top > 0) {
            const WideNode& node = wide[ray_stack[--ray_top]];
            uint32_t leaf_children = 0;
            for (uint32_t hit = ray_node_mask(node, o, ray_inv, t_start[r], t_end[r]); hit != 0; hit &= hit - 1) {
                const uint32_t c = uint32_t(__builtin_ctz(hit));
                prefetch_child(node, c);
                if (node.count[c] == 0) ray_stack[ray_top++] = node.child[c];
                else leaf_children |= 1u << c;
            }
            for (uint32_t left = leaf_children; left != 0; left &= left - 1) {
                const uint32_t c = uint32_t(__builtin_ctz(left));
                leaf(node.child[c], node.count[c], 1u << r);
            }
        }
    };
    if (hull_split) {
        // The root's two subtrees (build()): the hull triangles' for the
        // rays of hull_rays only.
        const WideNode& node = wide[0];
        for (uint32_t c = 0; c < 2; ++c) {
            const uint32_t in = c == 0 ? root_mask : root_mask & hull_rays;
            if (in == 0) continue;
            const uint32_t mask = box_mask(node.lo[0][c], node.lo[1][c], node.lo[2][c], node.hi[0][c], node.hi[1][c],
                                           node.hi[2][c], in);
            if (mask == 0) continue;
            if (node.count[c] == 0) stack[top++] = StackEntry{node.child[c], mask};
            else leaf(node.child[c], node.count[c], mask);
        }
    } else {
        stack[top++] = StackEntry{0, root_mask};
    }
    while (top > 0) {
        const StackEntry entry = stack[--top];
        if (__builtin_popcount(entry.mask) <= int(single_ray_rays)) {
            for (uint32_t left = entry.mask; left != 0; left &= left - 1) single_ray(entry.node, size_t(__builtin_ctz(left)));
            continue;
        }
        const WideNode& node = wide[entry.node];
        // The children's boxes first, then the leaves among them: what a
        // leaf visit reads (its filter block, its triangles' exact records)
        // and the inner children pushed are prefetched meanwhile. A table's
        // fans sweep the whole hierarchy, larger than the L2 cache on the
        // bottle (1.04x on its fans, measured alone; the torus and the
        // cube-cavity, whose triangles are fewer, gain next to nothing).
        // All four slots (empty ones meet no chord), and the pushes without
        // a branch: the entry is written, the top moved past it when the
        // child is an inner node some chord reaches.
        uint32_t leaf_mask[4];
        uint32_t leaf_children = 0, hit = 0;
        for (uint32_t c = 0; c < 4; ++c) {
            const uint32_t mask = box_mask(node.lo[0][c], node.lo[1][c], node.lo[2][c], node.hi[0][c], node.hi[1][c],
                                           node.hi[2][c], entry.mask);
            const uint32_t reached = mask != 0, inner = node.count[c] == 0;
            stack[top] = StackEntry{node.child[c], mask};
            top += reached & inner;
            leaf_mask[c] = mask;
            leaf_children |= (reached & (inner ^ 1)) << c;
            hit |= reached << c;
        }
        for (uint32_t left = hit; left != 0; left &= left - 1) prefetch_child(node, uint32_t(__builtin_ctz(left)));
        for (uint32_t left = leaf_children; left != 0; left &= left - 1) {
            const uint32_t c = uint32_t(__builtin_ctz(left));
            leaf(node.child[c], node.count[c], leaf_mask[c]);
        }
    }
}

#undef LV
#undef LW
#undef LW_MASK
#undef L_SET1
#undef L_LOAD
#undef L_MUL
#undef L_MIN
#undef L_MAX
#undef L_CMPLE
#undef L_MOVEMASK
#undef LUCENT_TRAVERSE
