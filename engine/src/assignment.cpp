// Optimal rectangular assignment by shortest augmenting paths with potentials (the Hungarian method
// in its O(n^2 m) form). Rows <= cols is solved directly; otherwise the transpose.
#include <algorithm>
#include <limits>
#include <vector>

#include "aff/reward.h"

namespace aff {

double assignment_min_cost(const double* cost, int rows, int cols, std::vector<int>* match) {
    if (match) match->assign(size_t(std::max(rows, 0)), -1);
    if (rows <= 0 || cols <= 0) return 0.0;
    const bool transpose = rows > cols;
    const int n = transpose ? cols : rows;  // n <= m
    const int m = transpose ? rows : cols;
    auto a = [&](int i, int j) { return transpose ? cost[size_t(j) * cols + i] : cost[size_t(i) * cols + j]; };
    const double inf = std::numeric_limits<double>::infinity();
    // 1-based arrays as in the classic formulation; p[j] = row matched to column j.
    std::vector<double> u(size_t(n) + 1, 0.0), v(size_t(m) + 1, 0.0), minv(size_t(m) + 1);
    std::vector<int> p(size_t(m) + 1, 0), way(size_t(m) + 1, 0);
    std::vector<char> used(size_t(m) + 1);
    for (int i = 1; i <= n; ++i) {
        p[0] = i;
        int j0 = 0;
        std::fill(minv.begin(), minv.end(), inf);
        std::fill(used.begin(), used.end(), 0);
        do {
            used[size_t(j0)] = 1;
            const int i0 = p[size_t(j0)];
            double delta = inf;
            int j1 = 0;
            for (int j = 1; j <= m; ++j) {
                if (used[size_t(j)]) continue;
                const double cur = a(i0 - 1, j - 1) - u[size_t(i0)] - v[size_t(j)];
                if (cur < minv[size_t(j)]) {
                    minv[size_t(j)] = cur;
                    way[size_t(j)] = j0;
                }
                if (minv[size_t(j)] < delta) {
                    delta = minv[size_t(j)];
                    j1 = j;
                }
            }
            for (int j = 0; j <= m; ++j) {
                if (used[size_t(j)]) {
                    u[size_t(p[size_t(j)])] += delta;
                    v[size_t(j)] -= delta;
                } else {
                    minv[size_t(j)] -= delta;
                }
            }
            j0 = j1;
        } while (p[size_t(j0)] != 0);
        do {
            const int j1 = way[size_t(j0)];
            p[size_t(j0)] = p[size_t(j1)];
            j0 = j1;
        } while (j0 != 0);
    }
    double total = 0;
    for (int j = 1; j <= m; ++j) {
        if (p[size_t(j)] == 0) continue;
        const int i = p[size_t(j)] - 1, jj = j - 1;
        total += a(i, jj);
        if (match) {
            if (transpose) (*match)[size_t(jj)] = i;
            else (*match)[size_t(i)] = jj;
        }
    }
    return total;
}

}  // namespace aff
