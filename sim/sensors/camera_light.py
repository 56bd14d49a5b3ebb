"""The light a camera renders under: a sky (``SkySpec``: sun, ambient light, sky gradient, haze) written into
the compiled scene and its renderer between frames, so light and weather can change during a drive without
rebuilding the world. Physics never reads these fields."""

from __future__ import annotations

import mujoco
import numpy as np

from sim.mjscene import EXTENT_M, SUN_LIGHT, sky_gradient_weights, sun_direction
from sim.world.biome import SkySpec


class SceneLight:
    """Applies a sky to ``model`` (and ``data``'s sun direction) and to a renderer's GPU state."""

    def __init__(self, model: mujoco.MjModel, data: mujoco.MjData, renderer: mujoco.Renderer) -> None:
        self.model, self.data, self.renderer = model, data, renderer
        self.sun = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_LIGHT, SUN_LIGHT)
        self.sky_tex = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_TEXTURE, "sky")
        self._sky_colours: tuple | None = None
        """The (zenith, horizon) the sky texture holds when it was repainted here (None: as compiled)."""

    def apply(self, sky: SkySpec) -> None:
        """Render from now on under ``sky``."""
        m = self.model
        direction = sun_direction(sky.sun_azimuth_deg, sky.sun_elevation_deg)
        m.light_dir[self.sun] = direction
        self.data.light_xdir[self.sun] = direction  # world-fixed light: what mj_kinematics would compute
        m.light_diffuse[self.sun] = sky.sun_color
        m.vis.headlight.ambient = sky.ambient
        m.vis.rgba.fog = (*sky.haze_color, 1.0)
        m.vis.rgba.haze = (*sky.haze_color, 1.0)
        m.vis.map.fogstart = sky.haze_start_m / EXTENT_M
        m.vis.map.fogend = sky.haze_end_m / EXTENT_M
        self._set_fog(sky)
        if self._sky_colours != (sky.zenith, sky.horizon):
            self._paint_sky(sky.zenith, sky.horizon)

    def _set_fog(self, sky: SkySpec) -> None:
        """The renderer's fog, which MuJoCo sets in OpenGL once, when its context is made (metres)."""
        from OpenGL import GL  # after MuJoCo has chosen the GL platform (MUJOCO_GL)

        con = self.renderer._mjr_context
        con.fogStart, con.fogEnd = sky.haze_start_m, sky.haze_end_m
        con.fogRGBA = (*sky.haze_color, 1.0)
        self.renderer._gl_context.make_current()
        GL.glFogf(GL.GL_FOG_START, sky.haze_start_m)
        GL.glFogf(GL.GL_FOG_END, sky.haze_end_m)
        GL.glFogfv(GL.GL_FOG_COLOR, (*sky.haze_color, 1.0))

    def _paint_sky(self, zenith: tuple, horizon: tuple) -> None:
        """Repaint the sky's gradient texture and upload it to the renderer."""
        m = self.model
        w = sky_gradient_weights()
        texels = w * np.asarray(zenith, np.float32) + (1 - w) * np.asarray(horizon, np.float32)
        start = m.tex_adr[self.sky_tex]
        m.tex_data[start:start + texels.size] = np.clip(np.rint(texels * 255), 0, 255).astype(np.uint8).ravel()
        self.renderer._gl_context.make_current()
        mujoco.mjr_uploadTexture(m, self.renderer._mjr_context, self.sky_tex)
        self._sky_colours = (zenith, horizon)
