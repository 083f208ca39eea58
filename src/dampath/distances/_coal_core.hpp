// The narrow phase in C++: coal's exact distances of chosen pairs of shapes, with no
// Python between the pairs. The same calls as Pinocchio's computeDistances (one
// coal::ComputeDistance per pair, a request per pair) on the same shapes; the shapes'
// world poses are given per call (moving ones) or fixed at the identity (the scene).
#pragma once

#include <coal/distance.h>
#include <coal/shape/convex.h>
#include <coal/shape/geometric_shapes.h>

#include <memory>
#include <stdexcept>
#include <vector>

namespace dampath {

class CoalPairs {
 public:
  int add_sphere(double radius) { return add(std::make_shared<coal::Sphere>(radius)); }
  int add_capsule(double radius, double length) {
    return add(std::make_shared<coal::Capsule>(radius, length));
  }
  int add_box(double x, double y, double z) { return add(std::make_shared<coal::Box>(x, y, z)); }
  int add_cylinder(double radius, double length) {
    return add(std::make_shared<coal::Cylinder>(radius, length));
  }
  // points (n, 3) and triangles (m, 3), row-major
  int add_convex(const double* points, int n, const long* triangles, int m) {
    for (int i = 0; i < 3 * m; ++i)
      if (triangles[i] < 0 || triangles[i] >= n) throw std::out_of_range("vertex index out of range");
    auto vertices = std::make_shared<std::vector<coal::Vec3s>>();
    for (int i = 0; i < n; ++i)
      vertices->emplace_back(points[3 * i], points[3 * i + 1], points[3 * i + 2]);
    auto faces = std::make_shared<std::vector<coal::Triangle>>();
    for (int i = 0; i < m; ++i)
      faces->emplace_back(triangles[3 * i], triangles[3 * i + 1], triangles[3 * i + 2]);
    return add(std::make_shared<coal::Convex<coal::Triangle>>(
        vertices, static_cast<unsigned int>(n), faces, static_cast<unsigned int>(m)));
  }
  void add_pair(int first, int second, double gjk_tolerance) {
    if (first < 0 || second < 0 || first >= size() || second >= size())
      throw std::out_of_range("pair of shapes out of range");
    first_.push_back(first);
    second_.push_back(second);
    functors_.emplace_back(shapes_[first].get(), shapes_[second].get());
    coal::DistanceRequest request(true);  // nearest points, signed distances
    request.gjk_tolerance = gjk_tolerance;
    request.gjk_initial_guess = coal::GJKInitialGuess::DefaultGuess;
    requests_.push_back(request);
    results_.emplace_back();
  }
  int size() const { return static_cast<int>(shapes_.size()); }
  int pairs() const { return static_cast<int>(functors_.size()); }

  // poses (moving, 4, 4) row-major: the first `moving` shapes; then the pairs' distances
  void measure(const double* poses, int moving, const long* pairs, int k, double* out) {
    if (moving > size()) throw std::out_of_range("more poses than shapes");
    for (int s = 0; s < moving; ++s) {
      const double* m = poses + 16 * s;
      coal::Matrix3s rotation;
      rotation << m[0], m[1], m[2], m[4], m[5], m[6], m[8], m[9], m[10];
      tf_[s].setTransform(rotation, coal::Vec3s(m[3], m[7], m[11]));
    }
    for (int i = 0; i < k; ++i) {
      const long p = pairs[i];
      if (p < 0 || p >= this->pairs()) throw std::out_of_range("pair out of range");
      coal::DistanceResult& result = results_[p];
      result.clear();
      functors_[p](tf_[first_[p]], tf_[second_[p]], requests_[p], result);
      out[i] = result.min_distance;
    }
  }
  // of measured pairs: the nearest point on the first shape (k, 3), that on the second as
  // the first plus the distance times the normal (k, 3), and the unit normal (k, 3)
  void witnesses(const long* pairs, int k, double* point, double* other, double* normal) const {
    for (int i = 0; i < k; ++i) {
      const long p = pairs[i];
      if (p < 0 || p >= this->pairs()) throw std::out_of_range("pair out of range");
      const coal::DistanceResult& result = results_[p];
      for (int c = 0; c < 3; ++c) {
        point[3 * i + c] = result.nearest_points[0][c];
        normal[3 * i + c] = result.normal[c];
        other[3 * i + c] = point[3 * i + c] + result.min_distance * normal[3 * i + c];
      }
    }
  }

 private:
  int add(std::shared_ptr<coal::CollisionGeometry> shape) {
    shapes_.push_back(shape);
    tf_.emplace_back(coal::Transform3s::Identity());
    return size() - 1;
  }
  std::vector<std::shared_ptr<coal::CollisionGeometry>> shapes_;
  std::vector<coal::Transform3s> tf_;
  std::vector<int> first_, second_;
  std::vector<coal::ComputeDistance> functors_;
  std::vector<coal::DistanceRequest> requests_;
  std::vector<coal::DistanceResult> results_;
};

}  // namespace dampath
