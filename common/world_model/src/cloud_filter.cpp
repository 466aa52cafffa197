// The only translation unit with PCL headers: voxel grid, then radius outlier removal.
#include "vsearch/world_model/cloud_filter.hpp"

#include <pcl/filters/radius_outlier_removal.h>
#include <pcl/filters/voxel_grid.h>
#include <pcl/point_cloud.h>
#include <pcl/point_types.h>

#include <cmath>

namespace vsearch::world {

std::vector<Eigen::Vector3f> filter_cloud(const std::vector<Eigen::Vector3f>& points,
                                          const CloudFilterParams& params,
                                          CloudFilterStats* stats) {
  using Cloud = pcl::PointCloud<pcl::PointXYZ>;
  CloudFilterStats st;
  st.input = points.size();

  auto in = std::make_shared<Cloud>();
  in->reserve(points.size());
  for (const auto& p : points) {
    if (p.allFinite()) in->push_back(pcl::PointXYZ(p.x(), p.y(), p.z()));
  }
  in->is_dense = true;  // non-finite points dropped above

  auto down = std::make_shared<Cloud>();
  if (params.leaf_size > 0.0 && !in->empty()) {
    pcl::VoxelGrid<pcl::PointXYZ> grid;
    const float leaf = static_cast<float>(params.leaf_size);
    grid.setLeafSize(leaf, leaf, leaf);
    grid.setInputCloud(in);
    grid.filter(*down);
  } else {
    down = in;
  }
  down->is_dense = true;
  st.after_voxel_grid = down->size();

  Cloud::Ptr kept = down;
  if (params.outlier_min_neighbors > 0 && params.outlier_radius > 0.0 && !down->empty()) {
    kept = std::make_shared<Cloud>();
    pcl::RadiusOutlierRemoval<pcl::PointXYZ> ror;
    ror.setInputCloud(down);
    ror.setRadiusSearch(params.outlier_radius);
    ror.setMinNeighborsInRadius(params.outlier_min_neighbors);
    ror.filter(*kept);
  }
  st.after_outlier_removal = kept->size();

  std::vector<Eigen::Vector3f> out;
  out.reserve(kept->size());
  for (const auto& p : kept->points) out.emplace_back(p.x, p.y, p.z);
  if (stats) *stats = st;
  return out;
}

}  // namespace vsearch::world
