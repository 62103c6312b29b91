// The body of ChordTracer::Impl::traverse(), included by chords_exact.cpp
// once per vector width: LV is a vector of LW floats, the L_* macros its
// operations (SSE2, AVX2, or a single float), LUCENT_TRAVERSE the function's
// name. It collects, for each of the first `count` rays of s (all from P),
// the crossings of its chord P + t d (t in (0, 1]) by the shifted line, and
// the pieces of it lying in a face. t > 0 is decided exactly; the end only
// bounds the search (the sweep clips to [0, 1]). Only conservative float
// tests depend on the width; every decision is the exact path's, so all
// builds give the same result to the bit. The macros are undefined at the
// end, ready for the next width.
void ChordTracer::Impl::LUCENT_TRAVERSE(const int64_t P[3], FanScratch& s, size_t count) const {
    const double Pf[3] = {double(P[0]), double(P[1]), double(P[2])};
    const float o[3] = {float(P[0]), float(P[1]), float(P[2])};
    alignas(32) float inv[3][packet];
    alignas(32) float dir[3][packet];  // d rounded, for the triangle filter
    alignas(32) float dir_abs[3][packet];
    for (size_t r = 0; r < packet; ++r)
        for (size_t a = 0; a < 3; ++a) {
            const int64_t d = s.rays[r < count ? r : 0].d[a];
            inv[a][r] = d == 0 ? 1e30f : float(1.0 / double(d));
            dir[a][r] = float(d);
            dir_abs[a][r] = std::fabs(dir[a][r]);
        }
    const float margin = 1e-3f;
    const uint32_t all = count >= 32 ? ~0u : (1u << count) - 1;
    const double tolerance = surface_steps;
    const size_t used_groups = (count + LW - 1) / LW;
    const LV t_lo = L_SET1(-margin), t_hi = L_SET1(1.0f + margin);
    // Depth-first: at most one pending sibling per level.
    if (s.stack.size() < 3 * max_depth + 8) s.stack.resize(3 * max_depth + 8);
    StackEntry* stack = s.stack.data();
    size_t top = 0;
    // The rays of `in` whose chord meets the node's box.
    auto box_mask = [&](float x0, float y0, float z0, float x1, float y1, float z1, uint32_t in) {
        uint32_t mask = 0;
        const LV lx = L_SET1(x0 - o[0]), hx = L_SET1(x1 - o[0]);
        const LV ly = L_SET1(y0 - o[1]), hy = L_SET1(y1 - o[1]);
        const LV lz = L_SET1(z0 - o[2]), hz = L_SET1(z1 - o[2]);
        for (size_t g = 0; g < used_groups; ++g) {
            if (((in >> (g * LW)) & LW_MASK) == 0) continue;
            const LV ix = L_LOAD(inv[0] + g * LW), iy = L_LOAD(inv[1] + g * LW),
                         iz = L_LOAD(inv[2] + g * LW);
            const LV ax = L_MUL(lx, ix), bx = L_MUL(hx, ix);
            const LV ay = L_MUL(ly, iy), by = L_MUL(hy, iy);
            const LV az = L_MUL(lz, iz), bz = L_MUL(hz, iz);
            const LV tmin = L_MAX(L_MAX(L_MIN(ax, bx), L_MIN(ay, by)),
                                           L_MAX(L_MIN(az, bz), t_lo));
            const LV tmax = L_MIN(L_MIN(L_MAX(ax, bx), L_MAX(ay, by)),
                                           L_MIN(L_MAX(az, bz), t_hi));
            mask |= uint32_t(L_MOVEMASK(L_CMPLE(tmin, tmax))) << (g * LW);
        }
        return mask & in;
    };
    // The triangles [first, first + count) against the rays of mask.
    auto leaf = [&](uint32_t first, uint32_t count_in_leaf, uint32_t mask) {
        for (uint32_t k = first; k < first + count_in_leaf; ++k) {
            const Triangle& tri = triangles[k];
            // What the rays share: the vertices relative to the origin and
            // the edges' cross products with them.
            int64_t V[3][3];
            for (size_t v = 0; v < 3; ++v)
                for (size_t a = 0; a < 3; ++a) V[v][a] = int64_t(tri.v[v][a]) - P[a];
            int64_t X[3][3];  // X[e] = V[e] x V[e + 1]
            for (size_t e = 0; e < 3; ++e) {
                const int64_t* A = V[e];
                const int64_t* B = V[(e + 1) % 3];
                X[e][0] = A[1] * B[2] - A[2] * B[1];
                X[e][1] = A[2] * B[0] - A[0] * B[2];
                X[e][2] = A[0] * B[1] - A[1] * B[0];
            }
            const double dp = tri.nf[0] * Pf[0] + tri.nf[1] * Pf[1] + tri.nf[2] * Pf[2] - tri.offset;
            const bool start_on_plane = std::fabs(dp) <= tolerance * tri.n_length;
            uint32_t candidates = mask;
            uint32_t certain_pos = 0, certain_neg = 0;  // crossed for certain, with this sign
            // A filter in float, LW rays at a time: an edge's product whose
            // magnitude exceeds its rounding bound (well above the few float
            // roundings it takes) has a certain sign, and two certain signs
            // that differ rule the triangle out. The rest go to the exact test.
            if (!start_on_plane) {
                LV xs[3][3], xa[3][3];
                for (size_t e = 0; e < 3; ++e)
                    for (size_t a = 0; a < 3; ++a) {
                        const float f = float(X[e][a]);
                        xs[e][a] = L_SET1(f);
                        xa[e][a] = L_SET1(std::fabs(f) * 1e-6f);
                    }
                candidates = 0;
                for (size_t g = 0; g < used_groups; ++g) {
                    if (((mask >> (g * LW)) & LW_MASK) == 0) continue;
                    const LV dx = L_LOAD(dir[0] + g * LW), dy = L_LOAD(dir[1] + g * LW),
                                 dz = L_LOAD(dir[2] + g * LW);
                    const LV ax = L_LOAD(dir_abs[0] + g * LW), ay = L_LOAD(dir_abs[1] + g * LW),
                                 az = L_LOAD(dir_abs[2] + g * LW);
                    LV any_pos = L_ZERO(), any_neg = L_ZERO();
                    LV all_pos = L_ONES(), all_neg = all_pos;
                    for (size_t e = 0; e < 3; ++e) {
                        const LV v = L_ADD(L_ADD(L_MUL(dx, xs[e][0]), L_MUL(dy, xs[e][1])),
                                                    L_MUL(dz, xs[e][2]));
                        const LV b = L_ADD(L_ADD(L_MUL(ax, xa[e][0]), L_MUL(ay, xa[e][1])),
                                                    L_MUL(az, xa[e][2]));
                        const LV pos = L_CMPGT(v, b), neg = L_CMPLT(v, L_SUB(L_ZERO(), b));
                        any_pos = L_OR(any_pos, pos);
                        any_neg = L_OR(any_neg, neg);
                        all_pos = L_AND(all_pos, pos);
                        all_neg = L_AND(all_neg, neg);
                    }
                    const uint32_t out = uint32_t(L_MOVEMASK(L_AND(any_pos, any_neg)));
                    candidates |= ((~out) & LW_MASK) << (g * LW);
                    certain_pos |= uint32_t(L_MOVEMASK(all_pos)) << (g * LW);
                    certain_neg |= uint32_t(L_MOVEMASK(all_neg)) << (g * LW);
                }
                candidates &= mask;
            }
            if (candidates == 0) continue;
            const CrossingPlane plane(tri, V);
            for (uint32_t left = candidates; left != 0; left &= left - 1) {
                const size_t r = size_t(__builtin_ctz(left));
                Ray& ray = s.rays[r];
                const int64_t* d = ray.d;
                if (start_on_plane) {
                    const double dq = dp + tri.nf[0] * double(d[0]) + tri.nf[1] * double(d[1]) + tri.nf[2] * double(d[2]);
                    if (std::fabs(dq) <= tolerance * tri.n_length) add_face_overlap(tri, P, d, ray);
                }
                const uint32_t bit = 1u << r;
                int side0 = certain_pos & bit ? 1 : certain_neg & bit ? -1 : 0;
                if (side0 == 0 && !exact_sides(d, V, X, side0)) continue;
                double t;
                if (!plane.after_start(tri, V, ray, t)) continue;
                if (t > 1.0) continue;
                ray.crossings.push_back(LineCrossing{t, int16_t(-side0), tri.medium});
            }
        }
    };
    // The binary root's box, then the 4-wide nodes; entries on the stack
    // carry the rays already known to meet their node's box.
    const Node& root = nodes[0];
    const uint32_t root_mask = box_mask(root.lo[0], root.lo[1], root.lo[2], root.hi[0], root.hi[1], root.hi[2], all);
    if (root_mask == 0) return;
    if (root.count != 0) {
        leaf(root.first, root.count, root_mask);
        return;
    }
    stack[top++] = StackEntry{0, root_mask};
    while (top > 0) {
        const StackEntry entry = stack[--top];
        const WideNode& node = wide[entry.node];
        for (uint32_t c = 0; c < node.children; ++c) {
            const uint32_t mask = box_mask(node.lo[0][c], node.lo[1][c], node.lo[2][c], node.hi[0][c], node.hi[1][c],
                                           node.hi[2][c], entry.mask);
            if (mask == 0) continue;
            if (node.count[c] == 0) {
                stack[top++] = StackEntry{node.child[c], mask};
            } else {
                leaf(node.child[c], node.count[c], mask);
            }
        }
    }
}

#undef LV
#undef LW
#undef LW_MASK
#undef L_SET1
#undef L_LOAD
#undef L_ADD
#undef L_SUB
#undef L_MUL
#undef L_MIN
#undef L_MAX
#undef L_AND
#undef L_OR
#undef L_CMPLE
#undef L_CMPLT
#undef L_CMPGT
#undef L_MOVEMASK
#undef L_ZERO
#undef L_ONES
#undef LUCENT_TRAVERSE
