"""Propagation models behind one interface (see :mod:`.base`); importing this registers them all."""

from mute_console.acoustics.propagation.adiabatic_modes import AdiabaticModesModel
from mute_console.acoustics.propagation.analytic import SphericalCylindricalModel
from mute_console.acoustics.propagation.base import (
    INTERFERENCE_MODES,
    CoherentBandModel,
    Interference,
    InvalidEnvironmentError,
    MultiBandPropagationModel,
    PropagationError,
    PropagationModel,
    RadialEnvironment,
    available_models,
    band_transmission_loss,
    get_model,
    lloyd_mirror_gain_db,
    radial_band_tl,
    register_function_model,
    register_model,
)
from mute_console.acoustics.propagation.bellhop import BeamTracerModel, BellhopModel
from mute_console.acoustics.propagation.bellhop_arrivals import BellhopMultiBandModel
from mute_console.acoustics.propagation.hybrid import ModesBellhopModel
from mute_console.acoustics.propagation.pelagic_model import PelagicKrakenModel, PelagicModel
from mute_console.acoustics.propagation.ram_pe import RamPEModel

__all__ = [
    "INTERFERENCE_MODES",
    "AdiabaticModesModel",
    "BeamTracerModel",
    "BellhopModel",
    "BellhopMultiBandModel",
    "CoherentBandModel",
    "Interference",
    "InvalidEnvironmentError",
    "ModesBellhopModel",
    "MultiBandPropagationModel",
    "PelagicKrakenModel",
    "PelagicModel",
    "PropagationError",
    "PropagationModel",
    "RadialEnvironment",
    "RamPEModel",
    "SphericalCylindricalModel",
    "available_models",
    "band_transmission_loss",
    "get_model",
    "lloyd_mirror_gain_db",
    "radial_band_tl",
    "register_function_model",
    "register_model",
]
