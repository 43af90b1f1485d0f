#include "neighbours.hpp"

#include <limits>

namespace gaitsweep::pipeline {

Neighbours nearestNeighbours(const Eigen::MatrixXd& K, int wanted, const learn::InputScaler* scaler) {
  Neighbours nb;
  nb.K = K;
  if (scaler)
    nb.scaler = *scaler;
  else
    nb.scaler.fit(K);
  const int n = static_cast<int>(K.rows());
  nb.count = std::min(wanted, n - 1);
  nb.of.resize(n);
  for (int i = 0; i < n; ++i) {
    std::vector<std::pair<double, int>> d;
    for (int j = 0; j < n; ++j)
      if (j != i)
        d.push_back({(nb.scaler.apply(K.row(j).transpose()) - nb.scaler.apply(K.row(i).transpose())).squaredNorm(), j});
    std::partial_sort(d.begin(), d.begin() + nb.count, d.end());
    for (int k = 0; k < nb.count; ++k) nb.of[i].push_back(d[k].second);
  }
  DisjointSets sets(n);
  int islands = n;
  for (int i = 0; i < n; ++i)
    for (const int j : nb.of[i]) islands -= sets.join(i, j) ? 1 : 0;
  nb.linked = nb.of;
  if (islands > 1) {
    // Prim's algorithm over the islands: the tree grows by the island of the point nearest
    // to it, joined by that shortest edge (O(n²) time, O(n) memory).
    std::vector<double> gap(n, std::numeric_limits<double>::infinity());
    std::vector<int> from(n, -1);
    std::vector<bool> in(n, false);
    const auto grow = [&](int island) {
      for (int i = 0; i < n; ++i) {
        if (sets.root(i) != island) continue;
        in[i] = true;
        for (int j = 0; j < n; ++j) {
          if (in[j] || sets.root(j) == island) continue;
          const double d = nb.distance(i, j);
          if (d < gap[j]) gap[j] = d, from[j] = i;
        }
      }
    };
    grow(sets.root(0));
    for (--islands; islands > 0; --islands) {
      int next = -1;
      for (int j = 0; j < n; ++j)
        if (!in[j] && (next < 0 || gap[j] < gap[next])) next = j;
      nb.linked[next].push_back(from[next]);
      nb.linked[from[next]].push_back(next);
      grow(sets.root(next));
    }
  }
  return nb;
}

}  // namespace gaitsweep::pipeline
