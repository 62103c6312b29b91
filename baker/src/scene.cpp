#include "lucent/baker/scene.hpp"

namespace lucent {

size_t Scene::vertex_count() const {
    size_t n = 0;
    for (const Mesh& mesh : meshes)
        for (const Primitive& prim : mesh.primitives) n += prim.positions.size();
    return n;
}

size_t Scene::triangle_count() const {
    size_t n = 0;
    for (const Mesh& mesh : meshes)
        for (const Primitive& prim : mesh.primitives) n += prim.triangle_count();
    return n;
}

Vec3 transform_point(const Mat4& m, const Vec3& p) {
    return {m[0] * p[0] + m[4] * p[1] + m[8] * p[2] + m[12],
            m[1] * p[0] + m[5] * p[1] + m[9] * p[2] + m[13],
            m[2] * p[0] + m[6] * p[1] + m[10] * p[2] + m[14]};
}

double linear_determinant(const Mat4& m) {
    return m[0] * (m[5] * m[10] - m[9] * m[6]) - m[4] * (m[1] * m[10] - m[9] * m[2]) +
           m[8] * (m[1] * m[6] - m[5] * m[2]);
}

Mat4 multiply(const Mat4& a, const Mat4& b) {
    Mat4 r{};
    for (int col = 0; col < 4; ++col)
        for (int row = 0; row < 4; ++row) {
            double s = 0.0;
            for (int k = 0; k < 4; ++k) s += a[k * 4 + row] * b[col * 4 + k];
            r[col * 4 + row] = s;
        }
    return r;
}

Mat4 invert_affine(const Mat4& m) {
    const double det = linear_determinant(m);
    const double inv = det != 0.0 ? 1.0 / det : 0.0;
    Mat4 r = identity_matrix();
    // The inverse of the 3x3 block: its adjugate over the determinant.
    r[0] = (m[5] * m[10] - m[9] * m[6]) * inv;
    r[4] = (m[8] * m[6] - m[4] * m[10]) * inv;
    r[8] = (m[4] * m[9] - m[8] * m[5]) * inv;
    r[1] = (m[9] * m[2] - m[1] * m[10]) * inv;
    r[5] = (m[0] * m[10] - m[8] * m[2]) * inv;
    r[9] = (m[8] * m[1] - m[0] * m[9]) * inv;
    r[2] = (m[1] * m[6] - m[5] * m[2]) * inv;
    r[6] = (m[4] * m[2] - m[0] * m[6]) * inv;
    r[10] = (m[0] * m[5] - m[4] * m[1]) * inv;
    for (int row = 0; row < 3; ++row)
        r[size_t(12 + row)] = -(r[size_t(row)] * m[12] + r[size_t(4 + row)] * m[13] + r[size_t(8 + row)] * m[14]);
    return r;
}

}  // namespace lucent
