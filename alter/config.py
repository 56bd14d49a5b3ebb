"""ALTER's labelling parameters in one typed config; defaults are the paper's values where it gives them
and the documented choices of ALTER-NOTES.md where it does not ([R] marks those)."""

from __future__ import annotations

from dataclasses import dataclass, field


@dataclass(frozen=True)
class MapConfig:
    """The robot-centred voxel map (metres, seconds)."""

    voxel_m: float = 0.25
    half_extent_m: float = 60.0
    """The map spans +-60 m around the robot in x and y (120 m x 120 m)."""
    half_height_m: float = 10.0
    """[R] ... and +-10 m in z around the robot."""
    min_range_m: float = 1.0
    """[R] points closer than this to the sensor are dropped (G-VOM's min_point_distance)."""
    ego_box_m: tuple[float, float, float] = (3.2, 1.8, 2.6)
    """[R] length, width, height of the box around the vehicle (base frame, centred at base + z/2 - 0.6 m)
    whose points are the vehicle itself and are dropped."""
    evict_every: int = 10
    """Scans between sweeps that free voxels the robot has left behind."""


PLANARITY_CELLS = ("pillar", "voxel")
PLANARITY_FROM = ("sv", "eig")


@dataclass(frozen=True)
class FeatureConfig:
    """Ground estimate, object height, slope and planarity (metres, m/m)."""

    dense_points: int = 3
    """[R] a voxel with at least this many points is 'dense' (ground measurement)."""
    top_points: int = 2
    """[R] voxels with fewer points do not count for the pillar's top (suppresses single-point dust)."""
    planarity_points: int = 5
    """[R] fewer points than this: pool the 3x3x3 neighbourhood; still fewer: planarity unknown."""
    planarity_cell: str = "pillar"
    """[R] "pillar": planarity of a BEV cell's points from the ground to ``planarity_band_m`` above it (the
    issue's "features per cell"; grass blades spread those points in height, a trail does not); "voxel":
    of each 0.25 m voxel alone (3x3x3 neighbourhood when sparse). Trail and grass separate far better per
    pillar (docs/method-notes.md)."""
    planarity_band_m: float = 0.5
    planarity_from: str = "sv"
    """[R] l1 >= l2 >= l3 of 2(l2 - l3)/l1 are the singular values of the cell's centred points ("sv": the
    paper's "SVD on the cell's points") or the covariance eigenvalues, their squares ("eig"). Squaring
    sinks the planarity of trail cells whose points lie along one or two scan lines (l2 << l1: most of the
    trail cells scored medium) below that of short grass made anisotropic by sampling noise (label quality
    under each: docs/benchmarks.md)."""
    filter_radius_m: float = 2.0
    filter_sharpness: float = 5.0
    filter_low_m: float = -3.0
    filter_high_m: float = 0.5
    min_filter_radius_m: float = 1.5
    min_filter_rise_m: float = 0.6
    """[R] reject ground measurements more than this above the lowest one within the radius (0: off)."""
    fill_radius_m: float = 1.0
    fill_sharpness: float = 2.0
    fill_threshold: float = 0.05
    mrf_radius_m: float = 1.0
    mrf_sharpness: float = 2.0
    mrf_iterations: int = 5
    mrf_alpha: float = 1.0
    mrf_beta: float = 1.0
    mrf_lr: float = 0.05
    slope_radius_m: float = 1.0
    max_slope: float = 2.0
    overhang_m: float | None = None
    """[R] ignore points higher than this above ground for object height (None: the paper's literal rule)."""
    base_height_m: float | None = 0.55
    """[R] height of the odometry frame above the ground under the vehicle; seeds the ground where the
    LiDAR cannot see (None: no seeding)."""
    seed_radius_m: float = 2.0

    def __post_init__(self) -> None:
        for name, allowed in (("planarity_cell", PLANARITY_CELLS), ("planarity_from", PLANARITY_FROM)):
            if getattr(self, name) not in allowed:
                raise ValueError(f"{name} must be one of {allowed}, got {getattr(self, name)!r}")


@dataclass(frozen=True)
class CostConfig:
    """J = 10 where object height >= h_thresh, else clip(6 - s_p * f_p + s_s * f_s, 0, 6)."""

    h_thresh_m: float = 1.0
    s_p: float = 6.0
    """[R] with p_offset, maps the pillar planarity of trail to J ~ 0 and of grass to J ~ 6 (the measured
    medians: docs/method-notes.md); the paper's literal s_p = 1, p_offset = 0 can never give a low cost."""
    s_s: float = 1.0
    p_offset: float = 0.25
    """[R] f_p = s_p * max(0, planarity - p_offset)."""
    inflate_m: float = 0.25
    """[R] pillars within this of an obstacle pillar (f_h >= h_thresh_m) and standing at least
    ``inflate_min_m`` above the ground are the obstacle's flanks and cost 10 too (0: the paper's per-pillar
    rule, which leaves the lower sides of a bush or rock medium)."""
    inflate_min_m: float = 0.35


@dataclass(frozen=True)
class LabelConfig:
    """Near-to-far labelling: delay, admissible region, image rows (metres, seconds)."""

    delay_s: float = 5.0
    past_s: float = 10.0
    near_m: float = 30.0
    far_m: float = 100.0
    pose_spacing_m: float = 0.5
    top_fraction: float = 0.5
    min_voxel_points: int = 2


@dataclass(frozen=True)
class AlterLabelConfig:
    """Everything the self-supervised labelling stage needs."""

    map: MapConfig = field(default_factory=MapConfig)
    features: FeatureConfig = field(default_factory=FeatureConfig)
    cost: CostConfig = field(default_factory=CostConfig)
    labels: LabelConfig = field(default_factory=LabelConfig)
