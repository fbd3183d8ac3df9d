// PCL 1.13 as a peer of the registration benchmark (tools.h). PCL stores
// float coordinates; its ICP and GICP run on one thread (only the normal and
// FPFH estimators take a thread count).
//
// Mapping of the shared stopping rule (pcl/registration/default_convergence_criteria.h):
//   max_iterations         -> setMaximumIterations
//   relative_rmse r        -> setEuclideanFitnessEpsilon(2 r): PCL tests the
//                             relative change of the MSE, ~2x that of the RMSE
//   translation_tolerance  -> setTransformationEpsilon(tol^2): PCL compares
//                             the squared translation of the update
//   rotation_tolerance     -> setTransformationRotationEpsilon(cos(tol))
// GICP has its own test (gicp.hpp): every entry of the update's rotation block
// below setRotationEpsilon and of its translation below setTransformationEpsilon.
#include <cmath>
#include <exception>

#include <pcl/features/fpfh_omp.h>
#include <pcl/features/normal_3d_omp.h>
#include <pcl/filters/voxel_grid.h>
#include <pcl/point_cloud.h>
#include <pcl/point_types.h>
#include <pcl/registration/gicp.h>
#include <pcl/registration/icp.h>
#include <pcl/registration/sample_consensus_prerejective.h>
#include <pcl/search/kdtree.h>

#include "tools.h"

namespace rotkit {
namespace bench_registration {

namespace {

using Cloud = pcl::PointCloud<pcl::PointXYZ>;
using NormalCloud = pcl::PointCloud<pcl::PointNormal>;

// PCL keeps the iteration count protected (Registration::nr_iterations_).
template <class Base>
struct Counted : Base {
  int iterations() const { return this->nr_iterations_; }
};

Cloud::Ptr to_pcl(const Eigen::Matrix3Xd& points) {
  Cloud::Ptr cloud(new Cloud);
  cloud->resize(static_cast<std::size_t>(points.cols()));
  for (Eigen::Index i = 0; i < points.cols(); ++i)
    (*cloud)[static_cast<std::size_t>(i)] = pcl::PointXYZ(static_cast<float>(points(0, i)),
                                                          static_cast<float>(points(1, i)),
                                                          static_cast<float>(points(2, i)));
  return cloud;
}

template <class Icp>
void set_stopping_rule(Icp& icp, const Settings& s, double max_distance) {
  icp.setMaxCorrespondenceDistance(max_distance);
  icp.setMaximumIterations(s.max_iterations);
  icp.setEuclideanFitnessEpsilon(2.0 * s.relative_rmse);
  icp.setTransformationEpsilon(s.translation_tolerance * s.translation_tolerance);
  icp.setTransformationRotationEpsilon(std::cos(s.rotation_tolerance));
}

// Points with k-neighbour PCA normals (timed: part of point-to-plane ICP).
NormalCloud::Ptr with_normals(const Cloud::Ptr& cloud, const Settings& s) {
  pcl::NormalEstimationOMP<pcl::PointXYZ, pcl::Normal> estimator(static_cast<unsigned>(s.threads));
  pcl::PointCloud<pcl::Normal> normals;
  estimator.setInputCloud(cloud);
  estimator.setSearchMethod(pcl::search::KdTree<pcl::PointXYZ>::Ptr(new pcl::search::KdTree<pcl::PointXYZ>));
  estimator.setKSearch(s.normal_neighbors);
  estimator.compute(normals);
  NormalCloud::Ptr out(new NormalCloud);
  pcl::concatenateFields(*cloud, normals, *out);
  return out;
}

Eigen::Matrix4d point_to_plane(const Cloud::Ptr& source, const Cloud::Ptr& target, const Eigen::Matrix4d& initial,
                               const Settings& s, int* iterations) {
  NormalCloud::Ptr src = with_normals(source, s);
  NormalCloud::Ptr tgt = with_normals(target, s);
  Counted<pcl::IterativeClosestPointWithNormals<pcl::PointNormal, pcl::PointNormal>> icp;
  set_stopping_rule(icp, s, s.max_distance);
  icp.setInputSource(src);
  icp.setInputTarget(tgt);
  NormalCloud aligned;
  icp.align(aligned, initial.cast<float>());
  *iterations = icp.iterations();
  return icp.getFinalTransformation().cast<double>();
}

class PclTool final : public Tool {
 public:
  const char* name() const override { return "PCL"; }
  void set_clouds(const Eigen::Matrix3Xd& source, const Eigen::Matrix3Xd& target) override {
    source_ = to_pcl(source);
    target_ = to_pcl(target);
  }
  Outcome align(Method method, const Eigen::Matrix4d& initial, const Settings& s) override {
    Outcome out;
    try {
      switch (method) {
        case Method::point_to_point: {
          Counted<pcl::IterativeClosestPoint<pcl::PointXYZ, pcl::PointXYZ>> icp;
          set_stopping_rule(icp, s, s.max_distance);
          icp.setInputSource(source_);
          icp.setInputTarget(target_);
          Cloud aligned;
          icp.align(aligned, initial.cast<float>());
          out.transform = icp.getFinalTransformation().cast<double>();
          out.iterations = icp.iterations();
          break;
        }
        case Method::point_to_plane:
          out.transform = point_to_plane(source_, target_, initial, s, &out.iterations);
          break;
        case Method::generalized: {
          Counted<pcl::GeneralizedIterativeClosestPoint<pcl::PointXYZ, pcl::PointXYZ>> icp;
          icp.setMaxCorrespondenceDistance(s.max_distance);
          icp.setMaximumIterations(s.max_iterations);
          icp.setCorrespondenceRandomness(s.normal_neighbors);
          icp.setTransformationEpsilon(s.translation_tolerance);
          icp.setRotationEpsilon(s.rotation_tolerance);
          icp.setInputSource(source_);
          icp.setInputTarget(target_);
          Cloud aligned;
          icp.align(aligned, initial.cast<float>());
          out.transform = icp.getFinalTransformation().cast<double>();
          out.iterations = icp.iterations();
          break;
        }
        case Method::global: out = global(s); break;
      }
    } catch (const std::exception& e) {
      out.error = e.what();
    }
    return out;
  }

 private:
  // Voxel grid, normals and FPFH (OMP estimators), SampleConsensusPrerejective
  // over nearest-feature matches, then point-to-plane ICP on the full clouds.
  Outcome global(const Settings& s) {
    struct Prepared {
      Cloud::Ptr points{new Cloud};
      pcl::PointCloud<pcl::FPFHSignature33>::Ptr features{new pcl::PointCloud<pcl::FPFHSignature33>};
    };
    auto prepare = [&](const Cloud::Ptr& cloud) {
      Prepared p;
      pcl::VoxelGrid<pcl::PointXYZ> grid;
      grid.setLeafSize(static_cast<float>(s.voxel), static_cast<float>(s.voxel), static_cast<float>(s.voxel));
      grid.setInputCloud(cloud);
      grid.filter(*p.points);
      pcl::search::KdTree<pcl::PointXYZ>::Ptr tree(new pcl::search::KdTree<pcl::PointXYZ>);
      pcl::PointCloud<pcl::Normal>::Ptr normals(new pcl::PointCloud<pcl::Normal>);
      pcl::NormalEstimationOMP<pcl::PointXYZ, pcl::Normal> ne(static_cast<unsigned>(s.threads));
      ne.setInputCloud(p.points);
      ne.setSearchMethod(tree);
      ne.setRadiusSearch(s.normal_radius);
      ne.compute(*normals);
      pcl::FPFHEstimationOMP<pcl::PointXYZ, pcl::Normal, pcl::FPFHSignature33> fe(static_cast<unsigned>(s.threads));
      fe.setInputCloud(p.points);
      fe.setInputNormals(normals);
      fe.setSearchMethod(tree);
      fe.setRadiusSearch(s.feature_radius);
      fe.compute(*p.features);
      return p;
    };
    const Prepared src = prepare(source_);
    const Prepared tgt = prepare(target_);
    pcl::SampleConsensusPrerejective<pcl::PointXYZ, pcl::PointXYZ, pcl::FPFHSignature33> sac;
    sac.setInputSource(src.points);
    sac.setSourceFeatures(src.features);
    sac.setInputTarget(tgt.points);
    sac.setTargetFeatures(tgt.features);
    sac.setMaximumIterations(s.ransac_iterations);
    sac.setNumberOfSamples(3);
    sac.setCorrespondenceRandomness(1);  // the nearest feature, as Open3D and rotkit match
    sac.setSimilarityThreshold(0.9f);    // edge-length prerejection, Open3D's CorrespondenceCheckerBasedOnEdgeLength(0.9)
    sac.setMaxCorrespondenceDistance(s.inlier_threshold);
    sac.setInlierFraction(0.25f);
    srand(s.seed);  // SampleConsensusPrerejective draws with rand()
    Cloud aligned;
    sac.align(aligned);
    Outcome out;
    if (!sac.hasConverged()) {
      out.error = "SampleConsensusPrerejective found no alignment";
      return out;
    }
    int iterations = 0;
    out.transform = point_to_plane(source_, target_, sac.getFinalTransformation().cast<double>(), s, &iterations);
    out.iterations = iterations;
    return out;
  }

  Cloud::Ptr source_, target_;
};

}  // namespace

std::unique_ptr<Tool> make_pcl_tool() { return std::make_unique<PclTool>(); }

}  // namespace bench_registration
}  // namespace rotkit
