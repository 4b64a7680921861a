"""``mute source-level``: ship source spectra from JOMOPANS-ECHO and the comparison models."""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any

from mute_console.acoustics.bands import BandSet, decidecade_bands
from mute_console.acoustics.source_levels import (
    DEFAULT_MODEL,
    JE_CLASS_NAMES,
    M_PER_FT,
    MODELS,
    Ship,
    SourceSpectrum,
    get_model,
    je_class,
    je_class_for_ais_type,
)
from mute_console.cli._args import float_in, int_in, positive
from mute_console.cli._output import add_json_flag, print_json
from mute_console.errors import MuteError
from mute_console.outputs import FIGURE_SUFFIXES, atomic_path, check_output_file, save_figure

UNITS = {
    "speed_kn": "kn",
    "length_m": "m",
    "length_ft": "ft",
    "bands_hz": "Hz (ISO 266 nominal decidecade centres)",
    "band_centre_hz": "Hz (exact decidecade centres, where the density is evaluated)",
    "band_width_hz": "Hz",
    "density_db": "dB re 1 uPa^2 m^2/Hz",
    "band_level_db": "dB re 1 uPa m (decidecade band)",
    "broadband_db": "dB re 1 uPa m",
}

_FLAGS = {
    "ship_class": "--ship-class",
    "speed_kn": "--speed-kn",
    "length_m": "--length-m",
    "length_ft": "--length-ft",
    "displacement_t": "--displacement-t",
    "block_coefficient": "--block-coefficient",
    "cavitation_inception_speed_kn": "--cis-kn",
    "engine_mass_t": "--engine-mass-t",
    "engine_count": "--engine-count",
    "engine_mounting": "--engine-mounting",
}

_EPILOG = """\
examples:
  mute source-level --ship-class other --speed-kn 12.7 --length-ft 684.97 --json
  mute source-level --ais-type 70 --speed-kn 12 --length-m 200
  mute source-level --ship-class other --speed-kn 12.7 --length-ft 684.97 --compare --out cmp.png

JOMOPANS-ECHO needs only class, speed and length. Ross needs the displacement and
Wittekind the displacement, block coefficient, cavitation inception speed and engine
data; inputs not given are replaced by generic defaults, reported as assumed_inputs.
"""

SPEED_KN = positive(40, "kn")
"""Speeds through water (kn): > 0 and <= 40 (the scenario schema's range)."""


def register(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    parser = sub.add_parser(
        "source-level",
        help="ship source spectrum (JOMOPANS-ECHO and comparison models)",
        description=(
            "Monopole source level of one ship: spectral density (dB re 1 uPa^2 m^2/Hz) and\n"
            "decidecade band levels (dB re 1 uPa m) at 12.5 Hz - 10 kHz (--f-max up to 20 kHz),\n"
            "and their power sum (broadband, dB re 1 uPa m)."
        ),
        epilog=_EPILOG,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    parser.add_argument(
        "--model",
        default=DEFAULT_MODEL,
        metavar="NAME",
        help=f"source-level model: {', '.join(MODELS)} (default {DEFAULT_MODEL})",
    )
    who = parser.add_argument_group("ship (give exactly one of --ship-class / --ais-type)")
    who.add_argument(
        "--ship-class", metavar="CLASS", help=f"JOMOPANS-ECHO class: {', '.join(JE_CLASS_NAMES)}"
    )
    who.add_argument(
        "--ais-type",
        metavar="ID",
        help="AIS ship type 0-99, mapped to a class (60-69 split at 100 m length, 70-79 at 16 kn)",
    )
    who.add_argument("--speed-kn", type=SPEED_KN, metavar="KN", help="speed through water (kn)")
    who.add_argument("--length-ft", type=positive(1500, "ft"), metavar="FT", help="length overall (ft)")
    who.add_argument(
        "--length-m", type=positive(460, "m"), metavar="M", help="length overall (m), instead of --length-ft"
    )
    who.add_argument(
        "--service-speed-kn",
        type=SPEED_KN,
        metavar="KN",
        help="service speed for the AIS cargo split container/bulker (kn; default --speed-kn)",
    )
    extra = parser.add_argument_group("comparison-model inputs (Ross, Wittekind)")
    extra.add_argument("--displacement-t", type=positive(1e6, "t"), metavar="T", help="displacement (t)")
    extra.add_argument(
        "--block-coefficient", type=float_in(0, 1, lo_open=True), metavar="CB", help="block coefficient (-)"
    )
    extra.add_argument("--cis-kn", type=SPEED_KN, metavar="KN", help="cavitation inception speed (kn)")
    extra.add_argument(
        "--engine-mass-t", type=positive(5000, "t"), metavar="T", help="mass of one main engine (t)"
    )
    extra.add_argument("--engine-count", type=int_in(1, 16), metavar="N", help="engines running at once")
    extra.add_argument("--engine-mounting", choices=("resilient", "rigid"), help="engine mounting")
    out = parser.add_argument_group("output")
    out.add_argument(
        "--f-max",
        type=float_in(12.5, 20_000, "Hz"),
        default=10_000.0,
        metavar="HZ",
        help="highest band centre, up to 20000 (Hz)",
    )
    out.add_argument("--compare", action="store_true", help="evaluate every model for the ship")
    out.add_argument("--out", metavar="PNG", help="draw the band levels of the model(s) into this figure")
    add_json_flag(out)
    parser.set_defaults(func=_run)


def _flagged(flag: str, exc: MuteError) -> MuteError:
    """``exc`` with its message prefixed by the flag it is about."""
    return MuteError(f"invalid {flag}: {exc}")


def _check_presence(args: argparse.Namespace) -> None:
    if (args.ship_class is None) == (args.ais_type is None):
        raise MuteError("give exactly one of --ship-class or --ais-type")
    if args.speed_kn is None:
        raise MuteError("--speed-kn is required (speed through water, kn)")
    if (args.length_ft is None) == (args.length_m is None):
        raise MuteError("give exactly one of --length-ft or --length-m")


def _resolve_class(args: argparse.Namespace) -> tuple[str, int | None]:
    """JE class id and AIS type (or None) from --ship-class / --ais-type."""
    if args.ship_class is not None:
        try:
            return je_class(args.ship_class).name, None
        except MuteError as exc:
            raise _flagged("--ship-class", exc) from None
    length_m = args.length_m if args.length_m is not None else args.length_ft * M_PER_FT
    service = args.service_speed_kn if args.service_speed_kn is not None else args.speed_kn
    try:
        name = je_class_for_ais_type(args.ais_type, length_m=length_m, speed_kn=service)
    except MuteError as exc:
        raise _flagged("--ais-type", exc) from None
    return name, int(str(args.ais_type).strip())


def _ship(args: argparse.Namespace, ship_class: str) -> Ship:
    fields: dict[str, Any] = {"ship_class": ship_class, "speed_kn": args.speed_kn}
    if args.length_ft is not None:
        fields["length_ft"] = args.length_ft
    else:
        fields["length_m"] = args.length_m
    for name, value in (
        ("displacement_t", args.displacement_t),
        ("block_coefficient", args.block_coefficient),
        ("cavitation_inception_speed_kn", args.cis_kn),
        ("engine_mass_t", args.engine_mass_t),
        ("engine_count", args.engine_count),
        ("engine_mounting", args.engine_mounting),
    ):
        if value is not None:
            fields[name] = value
    return Ship.validated(labels=_FLAGS, **fields)


def _bands(f_max_hz: float) -> BandSet:
    if not 12.5 <= f_max_hz <= 20_000:
        raise MuteError(f"invalid --f-max: must be between 12.5 and 20000 Hz (got {f_max_hz:g})")
    return decidecade_bands(12.5, f_max_hz)


def _ship_json(ship: Ship, ais_type: int | None) -> dict[str, Any]:
    return {
        "ship_class": ship.ship_class,
        "ais_type": ais_type,
        "speed_kn": ship.speed_kn,
        "length_m": ship.length_m,
        "length_ft": ship.length_ft,
    }


def _run(args: argparse.Namespace) -> int:
    _check_presence(args)
    out = check_output_file(args.out, "--out", FIGURE_SUFFIXES) if args.out else None
    ship = _ship(args, "other")  # validates speed, length and the optional inputs first
    ship_class, ais_type = _resolve_class(args)
    ship = ship.model_copy(update={"ship_class": ship_class})
    bands = _bands(args.f_max)
    try:
        names = list(MODELS) if args.compare else [get_model(args.model).name]
    except MuteError as exc:
        raise _flagged("--model", exc) from None
    spectra = {name: get_model(name).spectrum(ship, bands) for name in names}
    figure = None
    if out is not None:
        with atomic_path(out) as tmp:
            _draw(spectra, ship, tmp)
        figure = str(out)
    if args.json:
        print_json(_result_json(spectra, ship, ais_type, args.compare, figure))
    else:
        _print_text(spectra, ship, ais_type, figure)
    return 0


def _result_json(
    spectra: dict[str, SourceSpectrum], ship: Ship, ais_type: int | None, compare: bool, figure: str | None
) -> dict[str, Any]:
    if not compare:
        ((name, spec),) = spectra.items()
        model = get_model(name)
        return {
            "model": name,
            "model_title": model.title,
            "reference": model.reference,
            **_ship_json(ship, ais_type),
            **spec.to_json(),
            "units": UNITS,
            "figure": figure,
        }
    first = next(iter(spectra.values()))
    return {
        **_ship_json(ship, ais_type),
        "bands_hz": first.bands.nominal_hz.tolist(),
        "band_centre_hz": first.bands.centre_hz.tolist(),
        "models": {
            name: {
                "model_title": get_model(name).title,
                "reference": get_model(name).reference,
                "band_level_db": spec.band_level_db.tolist(),
                "density_db": spec.density_db.tolist(),
                "broadband_db": spec.broadband_db,
                "assumed_inputs": spec.assumed_inputs,
            }
            for name, spec in spectra.items()
        },
        "units": UNITS,
        "figure": figure,
    }


def _print_text(
    spectra: dict[str, SourceSpectrum], ship: Ship, ais_type: int | None, figure: str | None
) -> None:
    via = f" (AIS type {ais_type})" if ais_type is not None else ""
    print(
        f"ship: class {ship.ship_class}{via}, {ship.length_m:.2f} m ({ship.length_ft:.2f} ft), "
        f"{ship.speed_kn:g} kn"
    )
    names = list(spectra)
    first = spectra[names[0]]
    header = "  band_hz " + "".join(f"{get_model(n).title:>18}" for n in names)
    print("decidecade band levels, dB re 1 uPa m")
    print(header)
    for i, f in enumerate(first.bands.nominal_hz):
        print(f"{f:>9g} " + "".join(f"{spectra[n].band_level_db[i]:>18.2f}" for n in names))
    print(" broadband" + "".join(f"{spectra[n].broadband_db:>18.2f}" for n in names))
    for n in names:
        if spectra[n].assumed_inputs:
            assumed = ", ".join(f"{k}={v}" for k, v in spectra[n].assumed_inputs.items())
            print(f"{get_model(n).title}: assumed {assumed}")
    if figure:
        print(f"figure: {figure}")


def _draw(spectra: dict[str, SourceSpectrum], ship: Ship, out: Path) -> Path:
    """Band levels of each model vs frequency (log axis) into ``out`` (PNG)."""
    from matplotlib.figure import Figure
    from matplotlib.ticker import FuncFormatter

    fig = Figure(figsize=(8.0, 5.0), dpi=150, layout="constrained")
    ax = fig.add_subplot()
    markers = {"jomopans-echo": "o", "ross": "s", "wittekind": "^", "randi": "D"}
    for name, spec in spectra.items():
        model = get_model(name)
        ax.semilogx(
            spec.bands.nominal_hz,
            spec.band_level_db,
            marker=markers.get(name, "."),
            markersize=4,
            linewidth=2.2 if name == "jomopans-echo" else 1.4,
            label=f"{model.title}: {spec.broadband_db:.1f} dB broadband",
        )
    ax.set_xlabel("Frequency (Hz, decidecade band centre)")
    ax.set_ylabel("Band source level (dB re 1 \u00b5Pa m, per decidecade band)")
    ax.set_title(
        f"Ship source level models: class {ship.ship_class}, {ship.length_ft:.2f} ft "
        f"({ship.length_m:.1f} m), {ship.speed_kn:g} kn"
    )
    ax.xaxis.set_major_formatter(FuncFormatter(lambda x, _pos: f"{x:g}"))
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(loc="lower left", fontsize=8)
    assumed: dict[str, Any] = {}
    for spec in spectra.values():
        assumed.update(spec.assumed_inputs)
    if assumed:
        note = "assumed inputs (not given):\n" + "\n".join(f"{k} = {v}" for k, v in assumed.items())
        ax.text(
            0.40,
            0.03,
            note,
            transform=ax.transAxes,
            fontsize=6.5,
            color="0.3",
            ha="left",
            va="bottom",
            bbox={"boxstyle": "round", "facecolor": "white", "edgecolor": "0.8", "alpha": 0.9},
        )
    return save_figure(fig, out)
