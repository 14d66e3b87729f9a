"""Perception: depth image → segmented object cloud → object frame → 20³ voxel grid → PCA-15.

The paper's visual pipeline (Lu & Hermans 2019, Sec. III-B). Entry point:
:func:`extract_features`; the planners' 14-D configuration lives in the object frame, see
:func:`theta_from_world` / :func:`theta_to_world`. Details and timings: ``docs/perception.md``.
"""

from grasp_type_bench.perception.config import RANSAC_BACKENDS, PerceptionConfig, default_workspace
from grasp_type_bench.perception.errors import (
    EmptySegmentationError,
    PCAFileError,
    PerceptionInputError,
    TablePlaneNotFoundError,
)
from grasp_type_bench.perception.features import Features, extract_features
from grasp_type_bench.perception.frame import ObjectFrame, OrientedBox, object_frame, oriented_box
from grasp_type_bench.perception.pca import PCA_FORMAT, PCA_SCHEMA_VERSION, VoxelPCA
from grasp_type_bench.perception.pointcloud import backproject, camera_rays, valid_depth_mask
from grasp_type_bench.perception.segmentation import (
    Segmentation,
    crop_workspace,
    fit_table_plane,
    segment_object,
)
from grasp_type_bench.perception.table_box import table_aligned_box
from grasp_type_bench.perception.transforms import (
    N_PRESHAPE,
    N_THETA,
    palm_pose_to_object_frame,
    palm_pose_to_world,
    theta_from_world,
    theta_to_world,
)
from grasp_type_bench.perception.voxels import voxel_centers, voxel_grid

__all__ = [
    "N_PRESHAPE",
    "N_THETA",
    "PCA_FORMAT",
    "PCA_SCHEMA_VERSION",
    "RANSAC_BACKENDS",
    "EmptySegmentationError",
    "Features",
    "ObjectFrame",
    "OrientedBox",
    "PCAFileError",
    "PerceptionConfig",
    "PerceptionInputError",
    "Segmentation",
    "TablePlaneNotFoundError",
    "VoxelPCA",
    "backproject",
    "camera_rays",
    "crop_workspace",
    "default_workspace",
    "extract_features",
    "fit_table_plane",
    "object_frame",
    "oriented_box",
    "palm_pose_to_object_frame",
    "palm_pose_to_world",
    "segment_object",
    "table_aligned_box",
    "theta_from_world",
    "theta_to_world",
    "valid_depth_mask",
    "voxel_centers",
    "voxel_grid",
]
