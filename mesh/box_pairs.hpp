#pragma once
// The broad phase of a contact search: every pair of overlapping axis-aligned boxes in the plane, by CGAL's
// box intersection (Zomorodian & Edelsbrunner 2002: O(n log^2 n + k) for n boxes and k pairs). Closed boxes:
// boxes that only touch make a pair.
#include <array>
#include <utility>
#include <vector>

namespace diaphragm::mesh {

struct Box2 {
  double lo[2], hi[2];
};

// Pairs (i, j), i < j, of boxes that overlap, sorted (the same input gives the same list).
std::vector<std::pair<int, int>> overlapping_boxes(const std::vector<Box2>& boxes);

}  // namespace diaphragm::mesh
