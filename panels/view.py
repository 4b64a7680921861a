"""View panel: camera presets (per tab), depth exaggeration, the noise overlay's depth and band, legends."""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import viser

from scene.camera import PRESETS
from scene.noise import legend_html
from scene.routes import speed_legend_html

if TYPE_CHECKING:
    from scene.app import ConsoleApp

RECEIVER_DEPTHS_M: tuple[str, ...] = ("1", "5", "10", "20", "50", "100")


@dataclass
class ViewPanel:
    camera: viser.GuiButtonGroupHandle
    exaggeration: viser.GuiSliderHandle[float]
    overlay: viser.GuiCheckboxHandle
    band: viser.GuiDropdownHandle[str]
    depth: viser.GuiDropdownHandle[str]
    noise_legend: viser.GuiHtmlHandle
    speed_legend: viser.GuiHtmlHandle


def install(server: viser.ViserServer, app: ConsoleApp) -> ViewPanel:
    layers = app.scene
    noise = layers.noise
    with server.gui.add_folder("View"):
        camera = server.gui.add_button_group("Camera", PRESETS)
        exaggeration = server.gui.add_slider(
            "Depth ×", 1.0, 100.0, 1.0, float(layers.bathymetry.exaggeration), hint="vertical exaggeration"
        )
        overlay = server.gui.add_checkbox("Noise overlay", True)
        band = server.gui.add_dropdown("Band", noise.noise_map.band_labels, initial_value="broadband")
        depth = server.gui.add_dropdown(
            "Receiver depth (m)", RECEIVER_DEPTHS_M, initial_value=f"{noise.depth_m:g}"
        )
        noise_legend = server.gui.add_html(legend_html(90.0, 150.0, "broadband", noise.depth_m))
        lo, hi = layers.speed_bounds_kn()
        speed_legend = server.gui.add_html(speed_legend_html(lo, hi))
    panel = ViewPanel(camera, exaggeration, overlay, band, depth, noise_legend, speed_legend)

    @camera.on_click
    def _(event: viser.GuiEvent) -> None:
        if event.client is not None:
            layers.camera.apply(event.client, camera.value)

    @exaggeration.on_update
    def _(_event: viser.GuiEvent) -> None:
        layers.set_exaggeration(float(exaggeration.value))

    @overlay.on_update
    def _(_event: viser.GuiEvent) -> None:
        noise.set_enabled(bool(overlay.value))

    @band.on_update
    def _(_event: viser.GuiEvent) -> None:
        noise.set_options(band=noise.noise_map.band_index(band.value))

    @depth.on_update
    def _(_event: viser.GuiEvent) -> None:
        noise.set_options(depth_m=float(depth.value))

    def show_range(vmin: float, vmax: float, label: str, depth_m: float) -> None:
        noise_legend.content = legend_html(vmin, vmax, label, depth_m)

    def show_speeds(_s: object) -> None:
        speed_legend.content = speed_legend_html(*layers.speed_bounds_kn())

    noise.on_range(show_range)
    app.session.on_voyage_changed(show_speeds)
    return panel
