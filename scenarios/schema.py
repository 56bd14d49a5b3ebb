"""Scenario files: a typed, strict schema (pydantic) for what a run drives, which faults it scripts, which
methods it compares and how it scores them. Every problem is reported as one line naming the file, the
field and what is wrong (``ScenarioError``); nothing is written before a file has passed."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated, Any, Literal

from pydantic import BaseModel, ConfigDict, Field, ValidationError, field_validator, model_validator

from alter.config import CostConfig, LabelConfig
from alter.model.shape import DEFAULT_WIDTHS, ModelInput
from scenarios.methods import DEFAULT_METHODS
from scenarios.methods import METHODS as METHOD_TABLE
from scenarios.selection_profile import load_profile
from scenarios.training_recipe import load_recipe
from sim.faults.fault import FAULTS
from sim.faults.schedule import sensor_of
from sim.sensors.camera_profile import DEFAULT_PROFILE as DEFAULT_CAMERA_PROFILE
from sim.sensors.camera_profile import load_profile as load_camera_profile
from sim.world.biome import BiomeError, load_biome
from sim.world.lighting import MAX_EVENTS as MAX_LIGHT_EVENTS
from sim.world.lighting import LightEvent, LightSchedule, validate_light_spec
from sim.world.limits import MAX_ROUTE_M, WorldSizeError
from sim.world.route import RouteSpec, Segment
from sim.world.terrain_spec import TerrainSpec
from sim.world.world_size import check_world_size, route_world_seed
from sim.yaml_file import YamlFileError, first_problem, read_budget, read_mapping

METHODS = tuple(METHOD_TABLE)
CATALOG = Path(__file__).parent / "catalog"
SEED_MAX = 2**32 - 1
"""Largest seed: numpy's generators and MuJoCo take 32-bit seeds."""


class ScenarioError(ValueError):
    """A scenario file that cannot be run; the message names the file, the field and the problem."""


class Strict(BaseModel):
    model_config = ConfigDict(extra="forbid", strict=True, frozen=True, allow_inf_nan=False)


class RouteSegment(Strict):
    """A stretch of one biome: a bundled name or a biome YAML path, which recorded sequence of it (another
    sequence is another world), and its length in metres."""

    biome: str = Field(min_length=1, max_length=4096)
    sequence: int = Field(1, ge=1, le=1_000_000)
    length_m: float = Field(gt=0, le=MAX_ROUTE_M)

    @field_validator("biome")
    @classmethod
    def _biome_exists(cls, v: str) -> str:
        try:
            load_biome(v)  # the file itself is checked with the scenario
        except BiomeError as exc:
            raise ValueError(str(exc)) from None
        return v


class CameraSettings(Strict):
    """Output image size (pixels), frame rate (Hz) and the camera profile."""

    width: int = Field(512, ge=64, le=2048)
    height: int = Field(384, ge=64, le=2048)
    hz: float = Field(1.4, gt=0, le=30)
    profile: str = Field(DEFAULT_CAMERA_PROFILE, min_length=1, max_length=4096)
    """The camera profile (``sim/cameras``: a bundled name or a YAML path): the sun's shade and what the camera
    does after the lens."""

    @field_validator("profile")
    @classmethod
    def _profile_loads(cls, v: str) -> str:
        load_camera_profile(v)  # a CameraProfileError (a ValueError) names the file and the field
        return v

    @model_validator(mode="after")
    def _fits_the_model(self) -> CameraSettings:
        """The model takes the image's top half at this size: a width or half-height off the encoder's stride
        of 32 would be accepted here and fail at the first frame."""
        ModelInput(self.width, self.height)
        return self


class LidarSettings(Strict):
    rpm: float = Field(600.0, ge=300, le=1200)
    range_noise_m: float = Field(0.03, ge=0, le=1)


class Fault(Strict):
    """A scripted sensor fault (``sim/faults``): its type, window in simulated seconds, severity in [0, 1]
    and, for ``scan_delay``, the delay in seconds."""

    type: Literal[tuple(FAULTS)]
    start_s: float = Field(ge=0)
    end_s: float = Field(gt=0)
    severity: float = Field(1.0, ge=0, le=1)
    delay_s: float | None = Field(None, ge=0, le=10)

    @model_validator(mode="after")
    def _ordered(self) -> Fault:
        if self.end_s <= self.start_s:
            raise ValueError(f"end_s ({self.end_s}) must be after start_s ({self.start_s})")
        if self.delay_s is not None and self.type != "scan_delay":
            raise ValueError(f"delay_s applies to scan_delay only, not {self.type}")
        return self

    def spec(self) -> dict:
        d = {"type": self.type, "start_s": self.start_s, "end_s": self.end_s, "severity": self.severity}
        if self.delay_s is not None:
            d["delay_s"] = self.delay_s
        return d


class Window(Strict):
    """An evaluation window in simulated seconds."""

    start_s: float = Field(ge=0)
    end_s: float = Field(gt=0)

    @model_validator(mode="after")
    def _ordered(self) -> Window:
        if self.end_s <= self.start_s:
            raise ValueError(f"end_s ({self.end_s}) must be after start_s ({self.start_s})")
        return self


class Training(Strict):
    """The training budget per 10 s cycle: optimizer steps (deterministic) or, if set, wall seconds; the frames
    of a step and the decoder's stages. The defaults are the paper's recipe."""

    recipe: str | None = Field(None, min_length=1, max_length=4096)
    """A training recipe (``scenarios/recipes``, or a path) whose fields apply where this mapping does not set
    them."""

    @model_validator(mode="before")
    @classmethod
    def _from_recipe(cls, data: Any) -> Any:
        if isinstance(data, dict) and isinstance(data.get("recipe"), str):
            recipe, path = load_recipe(data["recipe"])
            try:
                cls.model_validate(recipe.training)
            except ValidationError as exc:
                raise ValueError(f"{path}: training.{first_problem(exc)}") from None
            data = {**recipe.training, **data}
        return data

    steps_per_cycle: int = Field(30, ge=0, le=10_000)
    train_seconds: float | None = Field(None, ge=0, le=600)
    pretrain_steps_per_cycle: int = Field(30, ge=1, le=10_000)
    """Optimizer steps per cycle of the offline pretraining of the starting heads (not bound by the online
    10 s budget; the default keeps it equal to the online one)."""
    precision: Literal["auto", "fp32", "bf16"] = "auto"
    batch_frames: int | None = Field(None, ge=1, le=64)
    """Frames each training step draws from the cycle's 10 (None: all 10, the paper's batch)."""
    decoder_widths: list[Annotated[int, Field(ge=1, le=1024)]] = Field(
        default_factory=lambda: list(DEFAULT_WIDTHS), min_length=1, max_length=4)
    """Channels of the decoder's stages, stride 16 first; three stages predict the cost at stride 4 (the
    paper's U-Net: four, to stride 2)."""


class Selection(Strict):
    """Model selection's cosine-distance thresholds (the paper's by default; ``alter-sim distances`` measures
    where a log's domains lie, ALTER-NOTES.md section 5.1), and switches for ablations."""

    profile: str | None = Field(None, min_length=1, max_length=4096)
    """A selection profile (``scenarios/selection``, or a path) whose cd_new and cd_lidar apply where this
    mapping does not set them."""

    @model_validator(mode="before")
    @classmethod
    def _from_profile(cls, data: Any) -> Any:
        if isinstance(data, dict) and isinstance(data.get("profile"), str):
            profile = load_profile(data["profile"])
            data = {"cd_new": profile.cd_new, "cd_lidar": profile.cd_lidar, **data}
        return data

    cd_new: float = Field(0.45, gt=0, le=1)
    """Above this distance to every head, training copies the nearest into a new head."""
    cd_lidar: float = Field(0.75, gt=0, le=1)
    """Above this distance to the nearest usable head, inference falls back to the LiDAR-only view."""
    inference_window_s: float | None = Field(None, gt=0, le=60)
    """Inference compares the frames of the last this many seconds with the heads' banks (None: the last 10
    frames, the paper's window, which is 7 s at 1.4 Hz)."""
    straddle: Literal["mixed", "new", "neither"] = "mixed"
    """What chooses the head a buffer trains: its validation frames with the previous buffer's (the paper's),
    its own only, or neither head trains when the two lie more than cd_new apart (alter/learner.py)."""
    serve: Literal["nearest", "latest"] = "nearest"
    """Which head inference serves: the nearest to the recent frames (the paper's) or, as an ablation that
    ignores the distances, the head published last (still subject to cd_lidar and the usability check)."""
    lidar_beyond: Literal["cd_lidar", "cd_new"] = "cd_lidar"
    """Past which distance from the recent frames to the nearest head inference serves LiDAR: cd_lidar (the
    paper's) or cd_new (a new environment, where training makes a new head, is LiDAR's until it serves)."""
    usable_frames: Literal["recent", "own"] = "recent"
    """Which labelled frames of the last 20 s judge a head usable after its cycle: all (the paper's) or those of
    the buffers that trained it ("own": the old head is not judged on a new environment's frames)."""
    model_selection: bool = True
    """False: ALTER trains and serves one head (what ``alter_no_ms`` runs), for every ALTER method."""
    lidar_fallback: bool = True
    """False: once a head is published, ALTER serves its nearest head on every frame, never the LiDAR view."""


class Labelling(Strict):
    """The self-supervised labels: the near-to-far delay (s) and the cost's scales (alter.config; ALTER's
    values by default, others script an ablation)."""

    delay_s: float = Field(LabelConfig.delay_s, ge=0, le=60)
    """An image is labelled from the map accumulated until this long after it was taken."""
    planarity_scale: float = Field(CostConfig.s_p, ge=0, le=100)
    """s_p of the cost's planarity term (0: the cost ignores planarity)."""
    slope_scale: float = Field(CostConfig.s_s, ge=0, le=100)
    """s_s of the cost's slope term."""
    obstacle_height_m: float = Field(CostConfig.h_thresh_m, gt=0, le=10)
    """Object height at or above which a pillar costs 10."""


class Scenario(Strict):
    name: str = Field(pattern=r"^[A-Za-z0-9_.-]+$", max_length=100)
    description: str = Field("", max_length=10_000)
    seed: int = Field(0, ge=0, le=SEED_MAX)
    sensor_seed: int | None = Field(None, ge=0, le=SEED_MAX)
    """Seeds the sensors' random draws (LiDAR and odometry noise, fault draws) apart from the world and the
    learners; by default the scenario seed. Another value is another noise realisation of the same drive."""
    route: list[RouteSegment] = Field(min_length=1, max_length=100)
    speed_mps: float = Field(12.0, gt=1, le=20)
    duration_s: float | None = Field(None, ge=1)
    """Simulated seconds to run; by default the route's length at the target speed."""
    camera: CameraSettings = CameraSettings()
    lidar: LidarSettings = LidarSettings()
    faults: list[Fault] = Field([], max_length=256)
    faults_may_overlap: bool = False
    """Two faults of one sensor at once are an error unless this is set."""
    methods: list[Literal[METHODS]] = Field(list(DEFAULT_METHODS), min_length=1)
    evaluation: list[Window] = Field(min_length=1, max_length=1000)
    pretrained: list[str] = Field([], max_length=8)
    """Scenarios (catalog names or paths) whose drives pretrain the starting heads; none: a fresh head."""
    supervised_from: list[str] = Field([], max_length=8)
    """Scenarios whose drives' perfect truth trains the offline supervised baseline (``offline_supervised``);
    none: the ``pretrained`` ones."""
    training: Training = Training()
    selection: Selection = Selection()
    ablation_starts: Literal["each", "first"] = "each"
    """With several pretrained heads, ALTER w/o model selection runs from each and scores their mean (the
    paper's protocol), or from the first only (half the training: CI-sized scenarios)."""
    labels: Labelling = Labelling()
    light: list[dict] = Field([], max_length=MAX_LIGHT_EVENTS)
    """Light and weather events (sim/world/lighting.py): ``{at_s, ramp_s, preset}`` and/or sky fields; none:
    the first biome's sky throughout."""

    def light_events(self) -> tuple[LightEvent, ...]:
        """The light events, checked (``validate_light_spec``)."""
        return tuple(validate_light_spec(s, f"light[{i}]") for i, s in enumerate(self.light))

    @property
    def truth_sources(self) -> list[str]:
        """The scenarios whose truth trains the offline supervised baseline."""
        return self.supervised_from or self.pretrained

    @property
    def seconds(self) -> float:
        return self.duration_s if self.duration_s is not None else self.route_seconds

    @property
    def sensors_seed(self) -> int:
        """The seed of the sensors' random draws."""
        return self.seed if self.sensor_seed is None else self.sensor_seed

    @property
    def route_seconds(self) -> float:
        """How long the route takes at the target speed (the 40 m lead-in is driven first)."""
        return sum(s.length_m for s in self.route) / self.speed_mps

    @model_validator(mode="after")
    def _timeline(self) -> Scenario:
        if self.duration_s is not None and self.duration_s > self.route_seconds + 1e-9:
            raise ValueError(f"duration_s: {self.duration_s} s is longer than the route ({self.route_seconds:.1f} s "
                             f"at {self.speed_mps} m/s)")
        for kind, items in (("evaluation", self.evaluation), ("faults", self.faults)):
            for i, w in enumerate(items):
                if w.end_s > self.seconds + 1e-9:
                    raise ValueError(f"{kind}[{i}]: ends at {w.end_s} s, after the run's {self.seconds:.1f} s")
        if not self.faults_may_overlap:
            for i, a in enumerate(self.faults):
                for b in self.faults[i + 1:]:
                    if sensor_of(a.type) == sensor_of(b.type) and a.start_s < b.end_s and b.start_s < a.end_s:
                        raise ValueError(f"faults: {a.type} ({a.start_s}-{a.end_s} s) and {b.type} ({b.start_s}-"
                                         f"{b.end_s} s) act on the {sensor_of(a.type)} at once: they overlap "
                                         f"(set faults_may_overlap to allow it)")
        for i, e in enumerate(self.light_events()):
            if e.at_s > self.seconds + 1e-9:
                raise ValueError(f"light[{i}]: starts at {e.at_s} s, after the run's {self.seconds:.1f} s")
        LightSchedule(load_biome(self.route[0].biome).sky, self.light_events())  # every event's sky is valid
        self._profile_fits_the_camera()
        if len(set(self.methods)) != len(self.methods):
            raise ValueError("methods: a method is listed twice")
        for field in ("pretrained", "supervised_from"):
            names = getattr(self, field)
            if len(set(names)) != len(names):
                raise ValueError(f"{field}: a scenario is listed twice (it would be driven twice)")
        supervised = [m for m in self.methods if METHOD_TABLE[m].supervised]
        if supervised and not self.truth_sources:
            raise ValueError(f"methods: {supervised[0]} is trained on the truth of other drives: name them in "
                             f"supervised_from (or pretrained)")
        if set(self.name) == {"."}:
            raise ValueError(f"name: {self.name!r} is not a name (it names a directory)")
        return self

    def _profile_fits_the_camera(self) -> None:
        """A calibrated profile holds for the model input it was measured at (distances move with it)."""
        if self.selection.profile is None:
            return
        profile = load_profile(self.selection.profile)
        size = [self.camera.width, self.camera.height]
        if profile.input is not None and profile.input != size:
            raise ValueError(f"selection.profile: {profile.name} was calibrated at a {profile.input[0]}x"
                             f"{profile.input[1]} model input, the camera is {size[0]}x{size[1]}: name a profile "
                             f"calibrated at this size (alter-sim calibrate --width --height) or set cd_new and "
                             f"cd_lidar")

    @property
    def world_seed(self) -> int:
        """The world's seed: stable in the scenario seed and the route's (biome, sequence) pairs."""
        return route_world_seed(self.seed, [(s.biome, s.sequence) for s in self.route])

    @model_validator(mode="after")
    def _world_size(self) -> Scenario:
        """The world the route lays must fit the limits (sim/world/limits.py), checked before it is built."""
        route = RouteSpec(segments=tuple(Segment(s.biome, s.length_m) for s in self.route))
        try:
            check_world_size(route, TerrainSpec(), self.world_seed, {s.biome: load_biome(s.biome) for s in self.route},
                             shared=True)
        except WorldSizeError as exc:
            raise ValueError(str(exc)) from None
        return self




def resolve_scenario_path(name_or_path: str | Path) -> Path:
    """A catalog name (``smoke``) or a path to a YAML file."""
    p = Path(name_or_path)
    try:
        if p.suffix in (".yaml", ".yml") or ("\0" not in str(p) and p.exists()):
            return p
    except OSError:  # a name too long for the file system
        pass
    return CATALOG / f"{name_or_path}.yaml"


def merged(raw: dict, overrides: dict) -> dict:
    """``raw`` with ``overrides`` laid over it, mappings merged key by key (a scripted change of a few fields)."""
    out = dict(raw)
    for key, value in overrides.items():
        out[key] = merged(out[key], value) if isinstance(value, dict) and isinstance(out.get(key), dict) else value
    return out


def load_scenario(name_or_path: str | Path, seed: int | None = None, overrides: dict | None = None) -> Scenario:
    """Parse and validate a scenario, and the scenarios it pretrains on; ``seed`` overrides the file's,
    ``overrides`` any fields (merged into the file's mappings). Raises ScenarioError."""
    with read_budget():
        return _load_with_sources(resolve_scenario_path(name_or_path), seed, overrides)


def _load_with_sources(path: Path, seed: int | None, overrides: dict | None) -> Scenario:
    sc = _load(path, seed, overrides)
    for field in ("pretrained", "supervised_from"):
        for i, name in enumerate(getattr(sc, field)):
            source = resolve_scenario_path(name)
            try:
                same = source.resolve() == path.resolve()
            except OSError:
                same = False
            if same:
                raise ScenarioError(f"{path}: {field}.{i}: names this scenario itself (it would train on the "
                                    f"drive it is scored on)")
            try:
                _load(source)
            except ScenarioError as exc:
                raise ScenarioError(f"{path}: {field}.{i}: {exc}") from None
    return sc


def _load(path: Path, seed: int | None = None, overrides: dict | None = None) -> Scenario:
    """One scenario file, validated (its ``pretrained`` names are not followed)."""
    try:
        is_file = path.is_file()
    except OSError:
        is_file = False
    if not is_file:
        names = ", ".join(sorted(p.stem for p in CATALOG.glob("*.yaml")))
        shown = str(path) if len(str(path)) <= 160 else str(path)[:160] + "..."
        raise ScenarioError(f"{shown}: no such scenario file (catalog: {names})")
    try:
        raw = read_mapping(path, "scenario", "scenario")
    except YamlFileError as exc:
        raise ScenarioError(str(exc)) from None
    if seed is not None:
        raw["seed"] = seed
    return validate_scenario(merged(raw, overrides or {}), str(path))


def validate_scenario(raw: dict, origin: str) -> Scenario:
    """A scenario from its fields; raises ScenarioError naming ``origin``, the field and the problem."""
    try:
        return Scenario.model_validate(raw)
    except ValidationError as exc:
        raise ScenarioError(f"{origin}: {first_problem(exc)}") from None
