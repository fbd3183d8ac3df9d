// rotkit::graph alone (no OpenGV, no data): the certified solver on a
// noise-free cycle with chords recovers every view and certifies it.
#include <cstdio>
#include <random>

#include "rotkit/core/distance.h"
#include "rotkit/core/random.h"
#include "rotkit/graph/methods.h"

int main() {
  std::mt19937_64 rng(5);
  std::vector<Eigen::Quaterniond> truth;
  for (int i = 0; i < 30; ++i) truth.push_back(rotkit::uniform_rotation<double>(rng));
  rotkit::ViewGraph g;
  for (int i = 0; i < 30; ++i) {
    for (int j : {i + 1, i + 7}) {
      rotkit::RelativeRotation e;
      e.from = i;
      e.to = j % 30;
      e.rotation = truth[i].conjugate() * truth[j % 30];
      g.edges.push_back(e);
    }
  }
  const rotkit::graph::GraphResult r = rotkit::graph::average_graph(g, "certified");
  bool ok = r.certified && r.rotations.size() == 30;
  for (const rotkit::ViewRotation& v : r.rotations) {
    ok = ok && rotkit::geodesic_distance(v.rotation, Eigen::Quaterniond(truth[0].conjugate() * truth[v.id])) < 1e-9;
  }
  std::printf("graph: %s\n", ok ? "ok" : "FAILED");
  return ok ? 0 : 1;
}
