#include "mesh/box_pairs.hpp"

#include <CGAL/box_intersection_d.h>

#include <algorithm>

namespace diaphragm::mesh {

std::vector<std::pair<int, int>> overlapping_boxes(const std::vector<Box2>& boxes) {
  using Box = CGAL::Box_intersection_d::Box_with_info_d<double, 2, int>;
  std::vector<Box> b;
  b.reserve(boxes.size());
  for (std::size_t i = 0; i < boxes.size(); ++i) {
    double lo[2] = {boxes[i].lo[0], boxes[i].lo[1]}, hi[2] = {boxes[i].hi[0], boxes[i].hi[1]};
    b.emplace_back(lo, hi, static_cast<int>(i));
  }
  std::vector<std::pair<int, int>> out;
  auto report = [&](const Box& x, const Box& y) { out.emplace_back(std::min(x.info(), y.info()), std::max(x.info(), y.info())); };
  CGAL::box_self_intersection_d<CGAL::Sequential_tag>(b.begin(), b.end(), report, std::ptrdiff_t(10),
                                                      CGAL::Box_intersection_d::CLOSED);
  std::sort(out.begin(), out.end());
  out.erase(std::unique(out.begin(), out.end()), out.end());
  return out;
}

}  // namespace diaphragm::mesh
