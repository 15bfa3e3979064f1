#pragma once
// Two doubles computed side by side: lane 0 and lane 1 hold two independent contacts. Each
// operation is the IEEE operation of each lane (in one SSE2 instruction on x86-64, two scalar
// ones elsewhere), so a law written with these types gives each contact the bits that its
// scalar code gives it, as long as it makes the same operations in the same order. What it buys
// is two contacts' chains of square roots and divisions in flight at once
// (docs/performance.md, "Two contacts at a time").
#include <cmath>

#include "talus/core/vec.hpp"

#if defined(__SSE2__)
#include <emmintrin.h>
#endif

namespace talus {

#if defined(__SSE2__)
struct lanes2 {
    __m128d v;

    static lanes2 of(double lane0, double lane1) { return {_mm_set_pd(lane1, lane0)}; }
    static lanes2 splat(double x) { return {_mm_set1_pd(x)}; }
    double lane0() const { return _mm_cvtsd_f64(v); }
    double lane1() const { return _mm_cvtsd_f64(_mm_unpackhi_pd(v, v)); }

    friend lanes2 operator+(lanes2 a, lanes2 b) { return {_mm_add_pd(a.v, b.v)}; }
    friend lanes2 operator-(lanes2 a, lanes2 b) { return {_mm_sub_pd(a.v, b.v)}; }
    friend lanes2 operator*(lanes2 a, lanes2 b) { return {_mm_mul_pd(a.v, b.v)}; }
    friend lanes2 operator/(lanes2 a, lanes2 b) { return {_mm_div_pd(a.v, b.v)}; }
    friend lanes2 operator-(lanes2 a) { return {_mm_xor_pd(a.v, _mm_set1_pd(-0.0))}; }
    friend lanes2 sqrt(lanes2 a) { return {_mm_sqrt_pd(a.v)}; }

    /// Per lane: a > b, a < b (all bits set where true).
    struct mask {
        __m128d m;
        friend mask operator&(mask a, mask b) { return {_mm_and_pd(a.m, b.m)}; }
    };
    friend mask operator>(lanes2 a, lanes2 b) { return {_mm_cmpgt_pd(a.v, b.v)}; }
    friend mask operator<(lanes2 a, lanes2 b) { return {_mm_cmplt_pd(a.v, b.v)}; }
    friend mask operator<=(lanes2 a, lanes2 b) { return {_mm_cmple_pd(a.v, b.v)}; }
    /// Per lane: where m holds, a; elsewhere b.
    friend lanes2 select(mask m, lanes2 a, lanes2 b) { return {_mm_or_pd(_mm_and_pd(m.m, a.v), _mm_andnot_pd(m.m, b.v))}; }
};
#else
struct lanes2 {
    double l0, l1;

    static lanes2 of(double lane0, double lane1) { return {lane0, lane1}; }
    static lanes2 splat(double x) { return {x, x}; }
    double lane0() const { return l0; }
    double lane1() const { return l1; }

    friend lanes2 operator+(lanes2 a, lanes2 b) { return {a.l0 + b.l0, a.l1 + b.l1}; }
    friend lanes2 operator-(lanes2 a, lanes2 b) { return {a.l0 - b.l0, a.l1 - b.l1}; }
    friend lanes2 operator*(lanes2 a, lanes2 b) { return {a.l0 * b.l0, a.l1 * b.l1}; }
    friend lanes2 operator/(lanes2 a, lanes2 b) { return {a.l0 / b.l0, a.l1 / b.l1}; }
    friend lanes2 operator-(lanes2 a) { return {-a.l0, -a.l1}; }
    friend lanes2 sqrt(lanes2 a) { return {std::sqrt(a.l0), std::sqrt(a.l1)}; }

    struct mask {
        bool m0, m1;
        friend mask operator&(mask a, mask b) { return {a.m0 && b.m0, a.m1 && b.m1}; }
    };
    friend mask operator>(lanes2 a, lanes2 b) { return {a.l0 > b.l0, a.l1 > b.l1}; }
    friend mask operator<(lanes2 a, lanes2 b) { return {a.l0 < b.l0, a.l1 < b.l1}; }
    friend mask operator<=(lanes2 a, lanes2 b) { return {a.l0 <= b.l0, a.l1 <= b.l1}; }
    friend lanes2 select(mask m, lanes2 a, lanes2 b) { return {m.m0 ? a.l0 : b.l0, m.m1 ? a.l1 : b.l1}; }
};
#endif

/// Two 3-vectors, one per lane, by component. The dot product sums as Eigen's fixed-size 3-vector
/// dot does, (x x' + y y') + z z', so that a lane's result is the scalar code's.
struct lanes2_vec3 {
    lanes2 x, y, z;

    static lanes2_vec3 of(const vec<double, 3>& a, const vec<double, 3>& b) {
        return {lanes2::of(a[0], b[0]), lanes2::of(a[1], b[1]), lanes2::of(a[2], b[2])};
    }
    vec<double, 3> lane0() const { return {x.lane0(), y.lane0(), z.lane0()}; }
    vec<double, 3> lane1() const { return {x.lane1(), y.lane1(), z.lane1()}; }

    friend lanes2 dot(const lanes2_vec3& a, const lanes2_vec3& b) { return (a.x * b.x + a.y * b.y) + a.z * b.z; }
    friend lanes2_vec3 operator*(lanes2 s, const lanes2_vec3& a) { return {s * a.x, s * a.y, s * a.z}; }
    friend lanes2_vec3 operator/(const lanes2_vec3& a, lanes2 s) { return {a.x / s, a.y / s, a.z / s}; }
    friend lanes2_vec3 operator+(const lanes2_vec3& a, const lanes2_vec3& b) { return {a.x + b.x, a.y + b.y, a.z + b.z}; }
    friend lanes2_vec3 operator-(const lanes2_vec3& a, const lanes2_vec3& b) { return {a.x - b.x, a.y - b.y, a.z - b.z}; }
    friend lanes2_vec3 operator-(const lanes2_vec3& a) { return {-a.x, -a.y, -a.z}; }
    friend lanes2_vec3 select(lanes2::mask m, const lanes2_vec3& a, const lanes2_vec3& b) {
        return {select(m, a.x, b.x), select(m, a.y, b.y), select(m, a.z, b.z)};
    }
};

} // namespace talus
