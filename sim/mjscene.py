"""Assemble the MuJoCo model: terrain heightfield tiles with painted textures, merged object meshes,
sky, sun and haze from the biomes, plus the vehicle.

Rendering cost follows triangles, so every tile (its heightfield and its objects) can be hidden by moving
its geoms to a geom group the renderer switches off; ``TileCuller`` keeps only tiles near and ahead of the
camera visible.
"""

from __future__ import annotations

import ctypes
from dataclasses import dataclass
from functools import lru_cache

import mujoco
import numpy as np

from sim.vehicle.atv import AtvSpec, actuators_xml, atv_body_xml
from sim.world.biome import SkySpec
from sim.world.objects import ObjectPart
from sim.world.textures import GroundPainter, paint_atlas
from sim.world.world import World

EXTENT_M = 100.0
"""MuJoCo's model extent; znear, zfar and fog distances are given relative to it."""
VISIBLE_GROUP, HIDDEN_GROUP = 0, 4
TIMESTEP_S = 0.005
SKY_TEXTURE_PX = 256
"""Side of each face of the sky's gradient cube texture (texels)."""
SUN_LIGHT = "sun"


def sun_direction(azimuth_deg: float, elevation_deg: float) -> np.ndarray:
    """The direction the sun's light travels (unit, world frame) for its azimuth and elevation (degrees)."""
    az, el = np.radians(azimuth_deg), np.radians(elevation_deg)
    return -np.array([np.cos(el) * np.cos(az), np.cos(el) * np.sin(az), np.sin(el)])


def _sky_texture_xml(zenith, horizon) -> str:
    def rgb(c):
        return " ".join(f"{v:.3f}" for v in c)

    return (f'<texture name="sky" type="skybox" builtin="gradient" rgb1="{rgb(zenith)}" rgb2="{rgb(horizon)}" '
            f'width="{SKY_TEXTURE_PX}" height="{SKY_TEXTURE_PX}"/>')


@lru_cache(maxsize=1)
def sky_gradient_weights() -> np.ndarray:
    """(texels, 1) weight of the zenith colour in each texel of the sky texture (the horizon's is 1 - w):
    MuJoCo's own gradient, read from a sky made white at the zenith and black at the horizon."""
    xml = f"<mujoco><asset>{_sky_texture_xml((1, 1, 1), (0, 0, 0))}</asset></mujoco>"
    model = mujoco.MjModel.from_xml_string(xml)
    return (model.tex_data.reshape(-1, 3)[:, :1] / 255.0).astype(np.float32)


def _base_xml(world: World, atv: AtvSpec, width: int, height: int) -> str:
    sky = world.start_sky
    sun = sun_direction(sky.sun_azimuth_deg, sky.sun_elevation_deg)
    start, yaw = world.start_pose()
    start = start + [0, 0, atv.ride_height_m + 0.05]

    def rgb(c):
        return " ".join(f"{v:.3f}" for v in c)

    return f"""
<mujoco model="alter_world">
  <compiler angle="radian" autolimits="true"/>
  <option timestep="{TIMESTEP_S}" integrator="implicitfast" cone="elliptic"/>
  <statistic extent="{EXTENT_M}" center="{start[0]} {start[1]} {start[2]}"/>
  <visual>
    <global offwidth="{width}" offheight="{height}"/>
    <quality shadowsize="0" offsamples="0"/>
    <map znear="{0.05 / EXTENT_M}" zfar="{1200 / EXTENT_M}" fogstart="{sky.haze_start_m / EXTENT_M}"
         fogend="{sky.haze_end_m / EXTENT_M}" haze="0.4"/>
    <headlight ambient="{rgb(sky.ambient)}" diffuse="0 0 0" specular="0 0 0"/>
    <rgba fog="{rgb(sky.haze_color)} 1" haze="{rgb(sky.haze_color)} 1"/>
  </visual>
  <asset>
    {_sky_texture_xml(sky.zenith, sky.horizon)}
  </asset>
  <worldbody>
    <light name="{SUN_LIGHT}" directional="true" castshadow="false" dir="{sun[0]:.4f} {sun[1]:.4f} {sun[2]:.4f}"
           diffuse="{rgb(sky.sun_color)}" specular="0.05 0.05 0.05" pos="0 0 500"/>
    {atv_body_xml(atv, start, yaw)}
  </worldbody>
  {actuators_xml(atv)}
</mujoco>"""


MJ_TO_CV = np.diag([1.0, -1.0, -1.0])
"""MuJoCo cameras look along -z with y up; OpenCV cameras look along +z with y down."""


def clock(t: float) -> float:
    """MuJoCo's time (a sum of time steps, off by rounding) on whole nanoseconds: every stamp the simulator
    gives is read from it, so a sensor log and its ROS bag (integer nanoseconds) carry the same times."""
    return round(float(t) * 1e9) / 1e9


@dataclass

class SceneIndex:
    """Which geoms belong to which terrain tile, for culling."""

    tile_centres: np.ndarray
    """(T, 2) world xy of each tile's centre."""
    tile_geoms: list[np.ndarray]
    """Per tile, the ids of its geoms (heightfield and object meshes)."""


@dataclass(frozen=True)
class CameraView:
    """What a camera renders: the compiled scene, its live state, which of its cameras, and its tiles. A
    renderer culls tiles by setting their geoms' group in ``model`` (drawn, or hidden)."""

    model: mujoco.MjModel
    data: mujoco.MjData
    camera_id: int
    tiles: SceneIndex
    sky: SkySpec | None = None
    """The sky the scene was compiled under (its first biome's)."""

    def pose(self) -> np.ndarray:
        """T_world_camera (4x4) now, in the OpenCV convention (x right, y down, z forward)."""
        T = np.eye(4)
        T[:3, :3] = self.data.cam_xmat[self.camera_id].reshape(3, 3) @ MJ_TO_CV
        T[:3, 3] = self.data.cam_xpos[self.camera_id]
        return T

    @property
    def time(self) -> float:
        """Simulated seconds now, on whole nanoseconds (``clock``)."""
        return clock(self.data.time)


def _tile_mesh(world: World, r: int, c: int) -> tuple[list, list, list]:
    """Vertices, faces and texture coordinates of one terrain tile's render mesh: the world's own terrain
    triangles (two per grid cell, the same diagonal).

    Texture coordinates put the tile's edge vertices on the centres of the texture's edge texels, which
    ``GroundPainter`` paints at the edge positions, so neighbouring tiles meet without a wrap-around seam.
    """
    t = world.terrain
    k = t.tile_cells
    rows, cols = np.mgrid[r * k:(r + 1) * k + 1, c * k:(c + 1) * k + 1]
    x, y = t.vertex_xy(rows, cols)
    verts = np.stack([x, y, t.height[rows, cols]], -1).reshape(-1, 3)
    n = world.spec.texture_px
    i, j = np.mgrid[0:k + 1, 0:k + 1]
    u = (0.5 + j / k * (n - 1)) / n
    v = (0.5 + (k - i) / k * (n - 1)) / n  # texture row 0 is the tile's +y edge
    uv = np.stack([u, v], -1).reshape(-1, 2)
    a = (np.arange(k)[:, None] * (k + 1) + np.arange(k)[None, :]).ravel()
    faces = np.concatenate([np.stack([a, a + 1, a + k + 2], 1), np.stack([a, a + k + 2, a + k + 1], 1)])
    return verts.ravel(), faces.ravel().astype(np.int32), uv.ravel()


def _add_tiles(spec: mujoco.MjSpec, world: World, painter: GroundPainter) -> list[list[str]]:
    """Per tile: a collision heightfield (never drawn) and a textured render mesh of the same grid."""
    t = world.terrain
    k, half = t.tile_cells, t.tile_m / 2
    names = []
    for r, c in t.tiles:
        h = t.height[r * k:(r + 1) * k + 1, c * k:(c + 1) * k + 1]
        lo, hi = float(h.min()), float(h.max())
        span = max(hi - lo, 0.01)
        tag = f"{r}_{c}"
        spec.add_hfield(name=f"hf_{tag}", size=[half, half, span, 0.5], nrow=k + 1, ncol=k + 1,
                        userdata=((h - lo) / span).ravel().tolist())
        x, y = t.origin + (np.array([c, r]) + 0.5) * t.tile_m
        spec.worldbody.add_geom(name=f"hfield_{tag}", type=mujoco.mjtGeom.mjGEOM_HFIELD, hfieldname=f"hf_{tag}",
                                pos=[x, y, lo], contype=1, conaffinity=1, group=3, friction=[1.0, 0.02, 0.002])
        img = painter.paint(int(r), int(c))
        tex = spec.add_texture(name=f"tx_{tag}", type=mujoco.mjtTexture.mjTEXTURE_2D,
                               width=img.shape[1], height=img.shape[0], nchannel=3)
        tex.data = img.tobytes()
        mat = spec.add_material(name=f"mt_{tag}", specular=0.05, shininess=0.1)
        mat.textures[mujoco.mjtTextureRole.mjTEXROLE_RGB] = f"tx_{tag}"
        verts, faces, uv = _tile_mesh(world, int(r), int(c))
        spec.add_mesh(name=f"ms_{tag}", uservert=verts, userface=faces, usertexcoord=uv)
        spec.worldbody.add_geom(name=f"ground_{tag}", type=mujoco.mjtGeom.mjGEOM_MESH, meshname=f"ms_{tag}",
                                material=f"mt_{tag}", contype=0, conaffinity=0)
        names.append([f"ground_{tag}"])
    return names


def _palette(world: World, material: str, biome: int) -> tuple[list, list]:
    """A material's own colours in a biome, and the colours of the ground it can be mistaken for there."""
    b = world.biomes[biome]
    trail = list(b.trail.colors) + [b.trail.rut_color]
    return {"trunk": ([b.trees.trunk_color], trail), "crown": (b.trees.crown_colors, b.grass.tall_colors),
            "bushes": (b.bushes.colors, list(b.grass.short_colors) + list(b.grass.tall_colors)),
            "rocks": (b.rocks.colors, trail), "logs": (b.logs.colors, trail + [b.grass.dirt_color]),
            "tufts": (list(b.grass.tall_colors) + list(b.grass.short_colors), [])}[material]


def _add_objects(spec: mujoco.MjSpec, world: World, parts: list[ObjectPart], tile_names: list[list[str]],
                 rng: np.random.Generator) -> None:
    """One mesh per (tile, part, biome), textured from a per-(material, biome) atlas."""
    t = world.terrain
    tile_index = {(int(r), int(c)): i for i, (r, c) in enumerate(t.tiles)}
    made = set()
    for pi, part in enumerate(parts):
        key = part.tile[:, 0] * 100_000 + part.tile[:, 1]
        for b in np.unique(part.biome):
            mat = f"{part.material}_{b}"
            if mat not in made:
                own, lookalike = _palette(world, part.material, int(b))
                img = paint_atlas(own, rng, lookalike=lookalike,
                                  overlap=world.biomes[int(b)].texture.colour_overlap)
                tex = spec.add_texture(name=f"tx_{mat}", type=mujoco.mjtTexture.mjTEXTURE_2D,
                                       width=img.shape[1], height=img.shape[0], nchannel=3)
                tex.data = img.tobytes()
                m = spec.add_material(name=f"mt_{mat}", specular=0.05, shininess=0.1)
                m.textures[mujoco.mjtTextureRole.mjTEXROLE_RGB] = f"tx_{mat}"
                made.add(mat)
            for kv in np.unique(key[part.biome == b]):
                sel = (key == kv) & (part.biome == b)
                r, c = int(kv // 100_000), int(kv % 100_000)
                if (r, c) not in tile_index:
                    continue
                n = int(sel.sum())
                verts = part.vertices[sel].reshape(-1, 3)
                nv = part.vertices.shape[1]
                fpi = part.faces_per_instance
                faces = part.faces[: fpi].reshape(1, fpi, 3) + (np.arange(n) * nv)[:, None, None]
                name = f"obj{pi}_{b}_{r}_{c}"
                spec.add_mesh(name=name, uservert=verts.ravel().tolist(), userface=faces.ravel().tolist(),
                              usertexcoord=part.uv[sel].reshape(-1, 2).ravel().tolist())
                spec.worldbody.add_geom(name=name, type=mujoco.mjtGeom.mjGEOM_MESH, meshname=name,
                                        material=f"mt_{mat}", contype=0, conaffinity=0)
                tile_names[tile_index[(r, c)]].append(name)


def _release_freed_memory() -> None:
    """Hand the compiler's freed scratch memory back to the OS (glibc keeps it otherwise)."""
    try:
        ctypes.CDLL("libc.so.6").malloc_trim(0)
    except OSError:
        pass


def build_model(world: World, atv: AtvSpec, width: int = 1024, height: int = 768) -> tuple[mujoco.MjModel,
                                                                                           SceneIndex]:
    """Compile the MuJoCo model of world + vehicle; offscreen buffers sized for ``width`` x ``height``."""
    spec = mujoco.MjSpec.from_string(_base_xml(world, atv, width, height))
    rng = np.random.default_rng(world.texture_seed)
    painter = GroundPainter(world.terrain, world.biomes, rng, world.spec.texture_px)
    names = _add_tiles(spec, world, painter)
    _add_objects(spec, world, world.parts, names, rng)
    model = spec.compile()
    del spec, painter
    _release_freed_memory()
    ids = [np.array([mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, n) for n in tile]) for tile in names]
    t = world.terrain
    centres = t.origin + (t.tiles[:, ::-1] + 0.5) * t.tile_m
    return model, SceneIndex(centres, ids)
